//! The CPU reference renderer: f64 throughout, the accuracy oracle for the GPU kernel and the
//! fallback where there is no GPU. Each file ports the WGSL file of the same name in `shaders/`.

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
