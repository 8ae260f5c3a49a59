//! The CPU reference renderer: f64 throughout, the accuracy oracle for the GPU kernel and the
//! fallback where there is no GPU. A file named like a WGSL file in `shaders/` ports it; the
//! others (`rows.rs`, `adaptive.rs`, `cost.rs`, …) are the CPU path's own.

pub mod adaptive;
pub mod camera;
pub mod cost;
pub mod offset;
pub mod render;
pub mod rows;
pub mod sampler;
pub mod shade;
pub mod shadows;
pub mod shapes;
pub mod surface;
pub mod texture;
pub mod trace;
pub mod traverse;

pub use render::{render, render_pixel};

/// Test inputs drawn from a few values (ties, zeros, slab planes, overflow) by a fixed linear
/// congruential sequence, so that a failure repeats.
#[cfg(test)]
pub(crate) fn drawn_from(values: &[f64], mut seed: u64) -> impl FnMut() -> f64 + '_ {
    move || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        values[(seed >> 33) as usize % values.len()]
    }
}
