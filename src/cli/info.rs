//! `traco info`: every adapter wgpu can see, and which one `--backend gpu` would pick.

use super::Failure;
use crate::gpu::device;

pub fn run() -> Result<(), Failure> {
    let adapters = device::adapters();
    if adapters.is_empty() {
        println!("{}", device::NO_ADAPTER_HINT);
        return Ok(());
    }
    for a in &adapters {
        println!("{}", device::describe(a));
    }
    let best = device::select_adapter(None)?;
    println!("--backend gpu uses: {}", best.get_info().name);
    Ok(())
}
