//! traco: a Whitted-style ray tracer with a WGSL compute kernel on wgpu and an f64 CPU reference.
//!
//! Pipeline: scene file → [`scene::Scene`] (validated) → [`cpu`] tracer or [`gpu`] packer + kernel →
//! [`film::Film`] → PNG/EXR.

pub mod bvh;
pub mod cli;
pub mod compare;
pub mod cpu;
pub mod film;
pub mod gpu;
pub mod render;
pub mod scene;
