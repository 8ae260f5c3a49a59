//! Geometry that the model and both renderers share: rays, boxes, axis and scale helpers, and
//! the ray counts every render reports.

use glam::DVec3;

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

    /// `X0,Y0,X1,Y1` inside a `width` × `height` image, not empty.
    pub fn parse(text: &str, width: u32, height: u32) -> Result<Crop, String> {
        let numbers: Vec<u32> = text
            .split(',')
            .map(|v| v.trim().parse::<u32>())
            .collect::<Result<_, _>>()
            .map_err(|_| format!("--crop {text}: expected X0,Y0,X1,Y1 (four pixel bounds)"))?;
        let [x0, y0, x1, y1] = numbers[..] else {
            return Err(format!(
                "--crop {text}: expected X0,Y0,X1,Y1 (four pixel bounds)"
            ));
        };
        if x0 >= x1 || y0 >= y1 || x1 > width || y1 > height {
            return Err(format!(
                "--crop {text}: needs X0 < X1 <= {width} and Y0 < Y1 <= {height} (the image is {width}x{height})"
            ));
        }
        Ok(Crop { x0, y0, x1, y1 })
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
