//! `traco info`: the adapters wgpu can see.
use super::Failure;

pub fn run() -> Result<(), Failure> {
    Err(Failure::Other(anyhow::anyhow!("not built yet")))
}
