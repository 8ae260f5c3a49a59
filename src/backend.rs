//! One entry point for every backend: choose, render, time.

use crate::options::{Backend, Progress, RenderOptions, RenderOutput};
use crate::scene::{SamplerKind, Scene};
use anyhow::Result;
use std::time::Instant;

/// Renders on the CPU path.
pub fn render_cpu(
    scene: &Scene,
    options: &RenderOptions,
    progress: Progress,
) -> Result<RenderOutput> {
    let start = Instant::now();
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = options.threads {
        builder = builder.num_threads(n);
    }
    let pool = builder.build()?;
    let threads = pool.current_num_threads();
    let first = std::sync::OnceLock::new();
    let report = |n: u64| {
        first.get_or_init(|| start.elapsed());
        progress(n)
    };
    let (film, counts) = pool.install(|| crate::cpu::render(scene, &report));
    Ok(RenderOutput {
        film,
        counts,
        device: format!("cpu ({threads} threads)"),
        elapsed: start.elapsed(),
        first_pixel: first.get().copied().unwrap_or_default(),
        near_loop_limit: 0,
        rerendered_batches: 0,
    })
}

/// Renders with the chosen backend. `auto` takes a hardware GPU when there is one and otherwise
/// the CPU path, which beats a CPU-based Vulkan device such as lavapipe on the same cores; it
/// says on stderr which one it used.
pub fn render(
    scene: &Scene,
    backend: Backend,
    options: &RenderOptions,
    progress: Progress,
) -> Result<RenderOutput> {
    match backend {
        Backend::Cpu => render_cpu(scene, options, progress),
        Backend::Gpu => crate::gpu::render(scene, options, progress),
        Backend::Auto if scene.render.sampler == SamplerKind::Adaptive => {
            eprintln!("notice: the adaptive sampler runs on the CPU path only; rendering there");
            render_cpu(scene, options, progress)
        }
        Backend::Auto => match crate::gpu::device::select_adapter(options.adapter.as_deref()) {
            Ok(a)
                if a.get_info().device_type != wgpu::DeviceType::Cpu
                    || options.adapter.is_some() =>
            {
                eprintln!("notice: rendering on the GPU ({})", a.get_info().name);
                drop(a);
                crate::gpu::render(scene, options, progress)
            }
            Ok(a) => {
                eprintln!(
                    "notice: no hardware GPU (only {}, which runs on the CPU); rendering on the CPU path",
                    a.get_info().name
                );
                render_cpu(scene, options, progress)
            }
            Err(e) => {
                eprintln!("notice: no GPU ({e}); rendering on the CPU path");
                render_cpu(scene, options, progress)
            }
        },
    }
}
