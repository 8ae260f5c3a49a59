//! One entry point for every backend: choose, render, count rays, time.

use crate::cpu::RayCounts;
use crate::film::Film;
use crate::scene::Scene;
use anyhow::Result;
use std::time::{Duration, Instant};

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Backend {
    Cpu,
    Gpu,
    /// A GPU when one exists, else the CPU path.
    Auto,
}

#[derive(Debug, Clone)]
pub struct RenderOptions {
    /// Worker threads of the CPU path (default: one per core).
    pub threads: Option<usize>,
    /// Substring of the adapter name to use on the GPU path.
    pub adapter: Option<String>,
    /// Compile a GPU kernel holding only the code paths the scene uses (else the generic one).
    pub specialize: bool,
    /// The most bytes of one part of the GPU's vertex and triangle arrays, which are bound in
    /// parts when larger (default and ceiling: the adapter's storage binding limit; lower it to
    /// test the split).
    pub part_limit: Option<u64>,
    /// Sum the GPU's ray counts over subgroups where the adapter can (off: one atomic per
    /// invocation, as on adapters without subgroup operations).
    pub subgroups: bool,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            threads: None,
            adapter: None,
            specialize: true,
            part_limit: None,
            subgroups: true,
        }
    }
}

pub struct RenderOutput {
    pub film: Film,
    pub counts: RayCounts,
    /// Which backend and device rendered, for the summary line.
    pub device: String,
    pub elapsed: Duration,
    /// Until the first rows (CPU) or the first tile (GPU) were done: on the GPU this includes
    /// opening the device and the driver's shader compile.
    pub first_pixel: Duration,
    /// GPU dispatches of pixels that ran close to lavapipe's per-invocation loop limit, where its
    /// driver may have cut them short (always 0 elsewhere).
    pub near_loop_limit: u64,
    /// Sample batches that lost camera rays to lavapipe's loop limit and were rendered again
    /// with smaller ones (time lost, not quality: 0 when the batches were sized right).
    pub rerendered_batches: u64,
}

/// Renders on the CPU path; `progress` is told each finished row.
pub fn render_cpu(
    scene: &Scene,
    options: &RenderOptions,
    progress: &(dyn Fn(u64) + Sync),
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
    progress: &indicatif::ProgressBar,
) -> Result<RenderOutput> {
    let r = &scene.render;
    let work = r.width as u64 * r.height as u64 * r.samples as u64;
    let cpu = || {
        progress.set_length(work);
        render_cpu(scene, options, &|n| progress.inc(n))
    };
    match backend {
        Backend::Cpu => cpu(),
        Backend::Gpu => crate::gpu::render(scene, options, progress),
        Backend::Auto if r.sampler == crate::scene::SamplerKind::Adaptive => {
            eprintln!("notice: the adaptive sampler runs on the CPU path only; rendering there");
            cpu()
        }
        Backend::Auto => {
            let choice = crate::gpu::device::select_adapter(options.adapter.as_deref());
            match choice {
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
                    cpu()
                }
                Err(e) => {
                    eprintln!("notice: no GPU ({e}); rendering on the CPU path");
                    cpu()
                }
            }
        }
    }
}
