//! `traco info`: every adapter wgpu can see, and which one `--backend gpu` would pick.

use super::Failure;
use traco::gpu::device;

pub fn run() -> Result<(), Failure> {
    let adapters = device::adapters();
    if adapters.is_empty() {
        super::print_out(device::NO_ADAPTER_HINT);
        return Ok(());
    }
    for a in &adapters {
        super::print_out(&device::describe(a));
    }
    let best = device::select_adapter(None)?;
    super::print_out(&format!("--backend gpu uses: {}", best.name));
    Ok(())
}
