//! The GPU path (being assembled).
use crate::render::RenderOutput;
use crate::scene::Scene;
use anyhow::{bail, Result};

#[derive(Debug, Clone, Default)]
pub struct KernelOptions {}

pub fn render(_scene: &Scene, _options: &crate::render::RenderOptions, _progress: &indicatif::ProgressBar) -> Result<RenderOutput> {
    bail!("the GPU backend is not built yet")
}
