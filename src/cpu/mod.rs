//! The CPU reference renderer: f64 throughout, the accuracy oracle for the GPU kernel and the
//! fallback where there is no GPU. Each file ports the WGSL file of the same name in `shaders/`.

pub mod adaptive;
pub mod camera;
pub mod intersect;
pub mod offset;
pub mod render;
pub mod sampler;
pub mod shade;
pub mod trace;

pub use render::{render, render_pixel};

use glam::DVec3;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ray {
    pub origin: DVec3,
    pub dir: DVec3,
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
