//! Secondary-ray origins that cannot re-hit their own surface, at any scene scale: the CPU port of
//! `shaders/offset.wgsl`.
//!
//! Wächter & Binder, "A Fast and Robust Method for Avoiding Self-Intersection" (Ray Tracing Gems,
//! ch. 6): move the point a fixed number of ULPs along the geometric normal, except near the origin
//! where ULPs get too small and a tiny absolute step is used instead.

use glam::DVec3;

/// The published f32 constants. Every ULP of the step lifts the GPU's shadow rays and so moves its
/// shadow edges off the CPU's, but a smaller one lets acne through under anisotropic transforms
/// (docs/ROBUSTNESS.md, "The f32 offset's ULP step").
pub const ORIGIN: f32 = 1.0 / 32.0;
pub const FLOAT_SCALE: f32 = 1.0 / 65536.0;
pub const INT_SCALE: f32 = 256.0;

/// f64 has 29 more mantissa bits than f32, so its absolute step near the origin shrinks by 2^29;
/// the ULP step (256) carries over unchanged because an f64 ULP is already 2^29 times finer.
pub const ORIGIN_F64: f64 = 1.0 / 32.0;
pub const FLOAT_SCALE_F64: f64 = 1.0 / 65536.0 / 536_870_912.0;
pub const INT_SCALE_F64: f64 = 256.0;

/// `p` moved off its surface to the side `n` (unit geometric normal) points to.
pub fn offset_ray_origin(p: DVec3, n: DVec3) -> DVec3 {
    offset_near_origin(p, n, 1.0)
}

/// `offset_ray_origin` for a scene whose size is the power of two `size` (at most 1): near the
/// origin, where the step is absolute, region and step shrink with the scene, so that a scene
/// 1e-13 across, below the unscaled step (2⁻⁴⁵), is offset as at unit size; farther out the
/// step is ULPs either way. At size 1 the bits are `offset_ray_origin`'s.
pub fn offset_near_origin(p: DVec3, n: DVec3, size: f64) -> DVec3 {
    DVec3::new(
        offset_f64(p.x, n.x, size),
        offset_f64(p.y, n.y, size),
        offset_f64(p.z, n.z, size),
    )
}

fn offset_f64(p: f64, n: f64, size: f64) -> f64 {
    if p.abs() < ORIGIN_F64 * size {
        return p + FLOAT_SCALE_F64 * size * n;
    }
    let of_i = step_ulps((INT_SCALE_F64 * n) as i64, n);
    f64::from_bits((p.to_bits() as i64 + if p < 0.0 { -of_i } else { of_i }) as u64)
}

/// The least ULPs a coordinate moves by where its normal component is not 0. Truncated, `256 n`
/// gave none below 1/256, yet that coordinate's rounding still erred along the normal by its
/// share, which the other axes' steps, in the ULPs of far smaller coordinates, did not cover (a
/// sphere of radius 4e-4 at y = -8e4 and x = -0.06; docs/ROBUSTNESS.md).
pub const MIN_ULPS: u32 = 4;

/// How many times a coordinate's terms must exceed it before it steps by their ULPs.
pub const TERMS_RATIO: f32 = 16.0;

/// `ulps`, at least `MIN_ULPS` to the side of a component `n` that is not 0. A NaN normal takes
/// none here; on the GPU it is outside the contract (WGSL's `i32(NaN)` is undefined).
fn step_ulps(ulps: i64, n: f64) -> i64 {
    let least = MIN_ULPS as i64;
    if ulps.abs() < least && n.abs() > 0.0 {
        if n > 0.0 {
            least
        } else {
            -least
        }
    } else {
        ulps
    }
}

/// `p` offset as `plain` (`offset_near_origin(p, n, size)`, which the caller has), but each
/// coordinate off the absolute step's region whose `terms` (the
/// magnitudes it was summed from, `surface::transform_terms`) exceed it more than `TERMS_RATIO`-fold
/// steps by their ULPs: it rounds by them, not by its own (a face of a box 4e5 long seen from 500,
/// its origin 2.5e5 away; docs/ROBUSTNESS.md).
pub fn offset_from_terms(p: DVec3, n: DVec3, terms: DVec3, plain: DVec3, size: f64) -> DVec3 {
    DVec3::from_array(std::array::from_fn(|i| {
        if p[i].abs() >= ORIGIN_F64 * size && terms[i] > TERMS_RATIO as f64 * p[i].abs() {
            let ulp = f64::from_bits(terms[i].to_bits() & 0x7ff0_0000_0000_0000) * f64::EPSILON;
            p[i] + step_ulps((INT_SCALE_F64 * n[i]) as i64, n[i]) as f64 * ulp
        } else {
            plain[i]
        }
    }))
}

/// `offset_from_terms` as the kernel runs it, its plain offset `offset_ray_origin_f32`'s, bit for
/// bit (checked on the GPU by a test).
pub fn offset_from_terms_f32(p: [f32; 3], n: [f32; 3], terms: [f32; 3]) -> [f32; 3] {
    let plain = offset_ray_origin_f32(p, n);
    std::array::from_fn(|i| {
        if p[i].abs() >= ORIGIN && terms[i] > TERMS_RATIO * p[i].abs() {
            // Flushed only for step_ulps' test of 0: 256 times a subnormal truncates to 0 anyway.
            let n = flushed(n[i]);
            let ulp = f32::from_bits(terms[i].to_bits() & 0x7f80_0000) * f32::EPSILON;
            p[i] + step_ulps((INT_SCALE * n) as i64, n as f64) as f32 * ulp
        } else {
            plain[i]
        }
    })
}

/// A subnormal component as 0, as on a device that flushes it (lavapipe does).
fn flushed(n: f32) -> f32 {
    if n.abs() < f32::MIN_POSITIVE {
        0.0
    } else {
        n
    }
}

/// `offset_ray_origin` in a frame centred on `anchor` and scaled by the power of two `scale`
/// (both exact): for a point whose error follows the size and centre of its shape rather than its
/// own coordinates, like a point of a sphere of radius 1e6 seen near the origin.
pub fn offset_in_frame(p: DVec3, n: DVec3, anchor: DVec3, scale: f64) -> DVec3 {
    anchor + scale * offset_ray_origin((p - anchor) / scale, n)
}

/// The f32 version the WGSL kernel runs, bit for bit (checked on the GPU by a test).
pub fn offset_ray_origin_f32(p: [f32; 3], n: [f32; 3]) -> [f32; 3] {
    [
        offset_f32(p[0], n[0]),
        offset_f32(p[1], n[1]),
        offset_f32(p[2], n[2]),
    ]
}

fn offset_f32(p: f32, n: f32) -> f32 {
    if p.abs() < ORIGIN {
        return p + FLOAT_SCALE * n;
    }
    let n = flushed(n);
    let of_i = step_ulps((INT_SCALE * n) as i64, n as f64) as i32;
    f32::from_bits((p.to_bits() as i32).wrapping_add(if p < 0.0 { -of_i } else { of_i }) as u32)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moves_to_the_side_of_the_normal_at_every_scale() {
        for scale in [1e-6, 1e-2, 1.0, 1e3, 1e8] {
            for sign in [-1.0, 1.0] {
                let p = DVec3::new(sign * scale, 0.5 * scale, -scale);
                let q = offset_ray_origin(p, DVec3::X);
                assert!(q.x > p.x, "scale {scale}");
                assert_eq!((q.y, q.z), (p.y, p.z));
                let r = offset_ray_origin_f32([p.x as f32, 0.0, 0.0], [-1.0, 0.0, 0.0]);
                assert!(r[0] < p.x as f32, "scale {scale}");
            }
        }
    }

    #[test]
    fn a_component_below_1_256_moves_its_coordinate_by_the_least_ulps() {
        let p = DVec3::new(0.06, -83480.1, 1.67);
        let n = DVec3::new(1.0, -1e-3, 0.0).normalize();
        let q = offset_ray_origin(p, n);
        let ulps = |a: f64, b: f64| b.to_bits() as i64 - a.to_bits() as i64;
        // y is negative, so moving down (n.y < 0) is up in its bits.
        assert_eq!(ulps(p.y, q.y), MIN_ULPS as i64);
        assert_eq!(ulps(p.x, q.x), 255);
        assert_eq!(q.z, p.z, "a zero component moves nothing");
        let r = offset_ray_origin_f32([1000.0, -1000.0, 5.0], [-1e-3, 1e-3, 0.0]);
        assert_eq!(1000f32.to_bits() - r[0].to_bits(), MIN_ULPS);
        assert_eq!(1000f32.to_bits() - (-r[1]).to_bits(), MIN_ULPS);
        assert_eq!(r[2], 5.0);
    }

    #[test]
    fn step_is_a_fixed_number_of_ulps_away_from_the_origin() {
        let p = 1000.0f32;
        let q = offset_f32(p, 1.0);
        assert_eq!(q.to_bits() - p.to_bits(), INT_SCALE as u32);
    }
}
