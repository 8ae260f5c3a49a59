//! The GPU path: the scene packed into storage buffers and traced by the WGSL kernel in `shaders/`.

pub mod device;
pub mod kernel;
pub mod layout;
pub mod pack;
pub mod probe;
pub mod render;

pub use device::Gpu;
pub use render::render;
