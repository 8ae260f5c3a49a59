//! Geometry that the model and both renderers share: rays, boxes, axis and scale helpers, and
//! the ray counts every render reports.

use glam::{DMat3, DVec3};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ray {
    pub origin: DVec3,
    pub dir: DVec3,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    pub min: DVec3,
    pub max: DVec3,
}

impl Aabb {
    pub fn of_points(points: impl IntoIterator<Item = DVec3>) -> Aabb {
        points.into_iter().fold(
            Aabb {
                min: DVec3::INFINITY,
                max: DVec3::NEG_INFINITY,
            },
            |b, p| Aabb {
                min: b.min.min(p),
                max: b.max.max(p),
            },
        )
    }

    /// Each triangle's bounds: what a mesh's BVH is built over.
    pub fn of_triangles(positions: &[DVec3], triangles: &[[u32; 3]]) -> Vec<Aabb> {
        triangles
            .iter()
            .map(|t| Aabb::of_points(t.map(|i| positions[i as usize])))
            .collect()
    }

    pub fn union(&self, other: &Aabb) -> Aabb {
        Aabb {
            min: self.min.min(other.min),
            max: self.max.max(other.max),
        }
    }

    pub fn corners(&self) -> [DVec3; 8] {
        std::array::from_fn(|i| {
            DVec3::new(
                if i & 1 == 0 { self.min.x } else { self.max.x },
                if i & 2 == 0 { self.min.y } else { self.max.y },
                if i & 4 == 0 { self.min.z } else { self.max.z },
            )
        })
    }
}

/// Whether a squared length neither overflowed nor underflowed f64 (normal and finite).
pub fn square_holds(squared: f64) -> bool {
    squared.is_normal() && squared.is_finite()
}

/// The largest entry of `m` in magnitude; NaN for one that has a NaN.
pub fn largest_entry(m: &DMat3) -> f64 {
    let entries = [m.x_axis, m.y_axis, m.z_axis].map(|c| c.abs());
    match entries.iter().any(|c| c.is_nan()) {
        true => f64::NAN,
        false => entries
            .map(|c| c.max_element())
            .into_iter()
            .fold(0.0, f64::max),
    }
}

/// `v` divided by its largest component's magnitude, and that magnitude: a size at which its
/// square holds. None for a zero or non-finite `v`.
fn by_largest(v: DVec3) -> Option<(DVec3, f64)> {
    let big = v.abs().max_element();
    (v.is_finite() && big != 0.0).then(|| (v / big, big))
}

/// `v` at unit length, or None for a zero or non-finite `v`. Where its squared length overflows
/// or underflows (`[0, 1e300, 1e300]`, `[0, 1e-200, 0]`) it is scaled by its largest component
/// first; other vectors are not, so that their bits are `normalize`'s.
pub fn unit(v: DVec3) -> Option<DVec3> {
    if square_holds(v.length_squared()) {
        return Some(v.normalize());
    }
    by_largest(v).map(|(v, _)| v.normalize())
}

/// The length of `v`, scaled by its largest component first where its square overflows or
/// underflows (a transform's row of 1e-200); other vectors' bits are `length`'s.
pub fn length(v: DVec3) -> f64 {
    let squared = v.length_squared();
    match by_largest(v) {
        Some((v, big)) if !square_holds(squared) => big * v.length(),
        _ => squared.sqrt(),
    }
}

/// `a × b`, or where its square does not hold (edges 1e-160 long: a subnormal product that
/// has lost its digits), the cross product of the two scaled by their largest components: the
/// same direction, at a size where it holds. Other products' bits are `cross`'s.
pub fn cross_direction(a: DVec3, b: DVec3) -> DVec3 {
    let n = a.cross(b);
    if square_holds(n.length_squared()) {
        return n;
    }
    match (by_largest(a), by_largest(b)) {
        (Some((a, ma)), Some((b, mb))) if (ma * mb).is_finite() => a.cross(b),
        _ => n,
    }
}

/// Index of the largest component; ties go to the lower index (the kernel's `max_axis` breaks
/// them the same way).
pub fn max_axis(v: DVec3) -> usize {
    if v.x >= v.y && v.x >= v.z {
        0
    } else if v.y >= v.z {
        1
    } else {
        2
    }
}

/// The power of two nearest to `x` in log scale; 1 for zero or non-finite `x`. Scaling by one
/// is exact, which is why the GPU's view frame and the ray offsets' shape frames use them.
pub fn power_of_two_near(x: f64) -> f64 {
    // log2's rounding goes up exactly where the significand reaches √2: read off the bits, it
    // costs no libm calls (they were 2 % of the CPU path's profile). Near √2, and for subnormal
    // or huge `x`, libm decides, so the result is `x.log2().round().exp2()` to the bit.
    const MANTISSA: u64 = (1 << 52) - 1;
    const SQRT2: u64 = std::f64::consts::SQRT_2.to_bits() & MANTISSA;
    const NEAR: u64 = 1 << 20;
    let bits = x.to_bits();
    let exponent = bits >> 52;
    let mantissa = bits & MANTISSA;
    if (2..2046).contains(&exponent) && mantissa.abs_diff(SQRT2) > NEAR {
        f64::from_bits((exponent + u64::from(mantissa > SQRT2)) << 52)
    } else {
        power_of_two_near_by_log(x)
    }
}

fn power_of_two_near_by_log(x: f64) -> f64 {
    if x > 0.0 && x.is_finite() {
        x.log2().round().exp2()
    } else {
        1.0
    }
}

/// Rays traced, by kind, for the summary line and rays/s.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RayCounts {
    pub camera: u64,
    pub shadow: u64,
    pub secondary: u64,
}

impl RayCounts {
    pub fn total(&self) -> u64 {
        self.camera + self.shadow + self.secondary
    }

    pub fn add(&mut self, other: &RayCounts) {
        self.camera += other.camera;
        self.shadow += other.shadow;
        self.secondary += other.secondary;
    }
}

/// A rectangle of the full image, half-open: columns `x0..x1`, rows `y0..y1`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Crop {
    pub x0: u32,
    pub y0: u32,
    pub x1: u32,
    pub y1: u32,
}

impl Crop {
    pub fn whole(width: u32, height: u32) -> Crop {
        Crop {
            x0: 0,
            y0: 0,
            x1: width,
            y1: height,
        }
    }

    pub fn width(&self) -> u32 {
        self.x1 - self.x0
    }

    pub fn height(&self) -> u32 {
        self.y1 - self.y0
    }

    pub fn pixels(&self) -> u64 {
        self.width() as u64 * self.height() as u64
    }

    pub fn is_whole(&self, width: u32, height: u32) -> bool {
        *self == Crop::whole(width, height)
    }

    /// Whether the crop is not empty and lies inside a `width` × `height` image.
    pub fn fits(&self, width: u32, height: u32) -> bool {
        self.x0 < self.x1 && self.y0 < self.y1 && self.x1 <= width && self.y1 <= height
    }

    /// `X0,Y0,X1,Y1` inside a `width` × `height` image, not empty.
    pub fn parse(text: &str, width: u32, height: u32) -> Result<Crop, String> {
        let shape = || format!("--crop {text}: expected X0,Y0,X1,Y1 (four pixel bounds)");
        let outside = || {
            format!(
                "--crop {text}: needs X0 < X1 <= {width} and Y0 < Y1 <= {height} (the image is {width}x{height})"
            )
        };
        // A whole number with or without its sign, negative or too large for any image
        // included, is a bound (out of range), not text of the wrong shape.
        let whole = |v: &str| {
            let digits = v.strip_prefix(['-', '+']).unwrap_or(v);
            !digits.is_empty() && digits.bytes().all(|b| b.is_ascii_digit())
        };
        let parts: Vec<&str> = text.split(',').map(str::trim).collect();
        let Ok::<[&str; 4], _>(parts) = parts.try_into() else {
            return Err(shape());
        };
        if !parts.iter().all(|v| whole(v)) {
            return Err(shape());
        }
        // Past i128, digits are out of range all the same.
        let bound = |v: &str| v.parse::<i128>().ok().and_then(|n| u32::try_from(n).ok());
        let [Some(x0), Some(y0), Some(x1), Some(y1)] = parts.map(bound) else {
            return Err(outside());
        };
        let crop = Crop { x0, y0, x1, y1 };
        if !crop.fits(width, height) {
            return Err(outside());
        }
        Ok(crop)
    }

    /// The crop grown by `margin` pixels on every side, within the image.
    pub fn grown(&self, margin: u32, width: u32, height: u32) -> Crop {
        Crop {
            x0: self.x0.saturating_sub(margin),
            y0: self.y0.saturating_sub(margin),
            x1: (self.x1 + margin).min(width),
            y1: (self.y1 + margin).min(height),
        }
    }

    /// The row-major place in the crop of the image's pixel (x, y), which lies in it.
    pub fn index(&self, x: u32, y: u32) -> usize {
        ((y - self.y0) * self.width() + (x - self.x0)) as usize
    }

    /// The image's pixel at row-major place `i` of the crop.
    pub fn pixel(&self, i: u32) -> (u32, u32) {
        (self.x0 + i % self.width(), self.y0 + i / self.width())
    }

    pub fn overlaps(&self, other: &Crop) -> bool {
        self.x0 < other.x1 && other.x0 < self.x1 && self.y0 < other.y1 && other.y0 < self.y1
    }

    /// The pixels both crops hold; None when they share none.
    pub fn intersection(&self, other: &Crop) -> Option<Crop> {
        self.overlaps(other).then(|| Crop {
            x0: self.x0.max(other.x0),
            y0: self.y0.max(other.y0),
            x1: self.x1.min(other.x1),
            y1: self.y1.min(other.y1),
        })
    }
}

impl std::fmt::Display for Crop {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        write!(f, "{},{},{},{}", self.x0, self.y0, self.x1, self.y1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_reaches_vectors_whose_squared_length_overflows_or_underflows() {
        let diagonal = DVec3::new(0.0, 1.0, 1.0).normalize();
        assert_eq!(unit(DVec3::new(0.0, 1e300, 1e300)), Some(diagonal));
        assert_eq!(unit(DVec3::new(0.0, 1e-200, 0.0)), Some(DVec3::Y));
        // Ordinary vectors are normalize's to the bit; zero and non-finite ones are none.
        let v = DVec3::new(0.3, 0.5, 0.2);
        assert_eq!(unit(v), Some(v.normalize()));
        assert_eq!(unit(DVec3::ZERO), None);
        assert_eq!(unit(DVec3::new(f64::INFINITY, 0.0, 0.0)), None);
        // Negative control: plain normalize loses both.
        assert_ne!(DVec3::new(0.0, 1e300, 1e300).normalize(), diagonal);
        assert_ne!(DVec3::new(0.0, 1e-200, 0.0).normalize(), DVec3::Y);
    }

    /// Positive, negative, zero, subnormal, huge and non-finite values; powers of two; and, at
    /// every exponent, the significands at and around √2 and a spread of others.
    fn cases() -> Vec<f64> {
        let mut xs = vec![0.0, -0.0, -1.0, f64::INFINITY, f64::NEG_INFINITY, f64::NAN];
        xs.extend([
            f64::MIN_POSITIVE,
            f64::MAX,
            5e-324,
            1e-310,
            2.0f64.powi(-1022) * 1.5,
        ]);
        let sqrt2 = std::f64::consts::SQRT_2.to_bits() & ((1 << 52) - 1);
        let mut seed = 0x9e37_79b9_7f4a_7c15u64;
        for exponent in 0..2047u64 {
            for d in [
                0i64,
                1,
                -1,
                2,
                -2,
                1 << 19,
                -(1 << 19),
                (1 << 20) + 1,
                -(1 << 20) - 1,
            ] {
                let mantissa = (sqrt2 as i64 + d) as u64;
                xs.push(f64::from_bits((exponent << 52) | mantissa));
            }
            xs.push(f64::from_bits(exponent << 52));
            for _ in 0..40 {
                seed ^= seed << 13;
                seed ^= seed >> 7;
                seed ^= seed << 17;
                xs.push(f64::from_bits((exponent << 52) | (seed >> 12)));
            }
        }
        xs
    }

    fn mismatches(f: impl Fn(f64) -> f64) -> usize {
        cases()
            .into_iter()
            .filter(|&x| f(x).to_bits() != power_of_two_near_by_log(x).to_bits())
            .count()
    }

    #[test]
    fn power_of_two_near_is_the_rounded_log_to_the_bit() {
        assert_eq!(mismatches(power_of_two_near), 0);
        assert_eq!(power_of_two_near(1.4), 1.0);
        assert_eq!(power_of_two_near(1.5), 2.0);
        assert_eq!(power_of_two_near(0.3), 0.25);
        assert_eq!(power_of_two_near(0.0), 1.0);
    }

    #[test]
    fn the_bit_comparison_sees_a_wrong_threshold() {
        // Negative control: the same bit reading with the threshold at 1.5 instead of √2.
        let off = |x: f64| {
            let bits = x.to_bits();
            let (exponent, mantissa) = (bits >> 52, bits & ((1 << 52) - 1));
            if (2..2046).contains(&exponent) {
                f64::from_bits((exponent + u64::from(mantissa >= 1 << 51)) << 52)
            } else {
                power_of_two_near_by_log(x)
            }
        };
        assert!(mismatches(off) > 1000);
    }
}
