//! The GPU path: the scene packed into storage buffers and traced by the WGSL kernel in `shaders/`.
//!
//! A render is a `plan` (pure: what to bind and compile, how to tile and batch), an uploaded
//! scene (`upload`, with `accel` for ray queries), the tile and batch loop (`tiles`, or
//! `adaptive` for the adaptive sampler's passes) and the readback into the film.

pub mod accel;
pub mod adapter;
pub mod adaptive;
pub mod batching;
pub mod binding;
pub mod device;
pub mod fold;
pub mod interface;
pub mod kernel;
pub mod layout;
pub mod pack;
pub mod pipeline;
pub mod plan;
#[cfg(any(test, feature = "probe"))]
pub mod probe;
pub mod readback;
pub mod tiles;
#[cfg(test)]
mod twins;
pub mod upload;
pub mod zorder;

pub use device::Gpu;

use crate::options::{Progress, RenderOptions, RenderOutput};
use crate::scene::Scene;
use anyhow::Result;
use std::time::Instant;

/// Renders `scene` with the WGSL kernel.
pub fn render(scene: &Scene, options: &RenderOptions, progress: Progress) -> Result<RenderOutput> {
    render_planned(scene, options, progress, &|| {})
}

/// `render`, calling `planned` once the scene is known to fit the adapter (`binding::BeyondAdapter`
/// is the error before it), before any work.
pub(crate) fn render_planned(
    scene: &Scene,
    options: &RenderOptions,
    progress: Progress,
    planned: &dyn Fn(),
) -> Result<RenderOutput> {
    let start = Instant::now();
    options.checked_crop(scene)?;
    let gpu = Gpu::get(options.adapter.as_deref())?;
    let plan = plan::Plan::new(scene, options, &adapter::AdapterFacts::of(&gpu))?;
    planned();
    // The render's every GPU call inside error scopes of its own (wgpu keeps them per thread):
    // an error is this render's, even while another thread renders on the shared device.
    let mut out = gpu.scoped("rendering", || {
        let uploaded = upload::UploadedScene::new(&gpu, &plan)?;
        if plan.config.sampler == crate::scene::SamplerKind::Adaptive {
            adaptive::render(tiles::Batches::new(&gpu, &uploaded, &plan, start, progress))
        } else {
            tiles::render(&gpu, &uploaded, &plan, start, progress)
        }
    })??;
    out.film.expose(scene.render.exposure);
    let ray_queries = plan.config.features.ray_query;
    Ok(RenderOutput {
        film: out.film,
        crop: plan.crop,
        counts: out.counts,
        device: format!("gpu ({})", gpu.info.name),
        // Ray queries and the kernel's walks agree with the CPU path, not with each other bit for
        // bit, and `--traversal auto` may choose differently on another host's lavapipe.
        renderer: format!(
            "gpu {} ({} {}), meshes by {}",
            gpu.info.name,
            gpu.info.driver,
            gpu.info.driver_info,
            if ray_queries {
                "ray queries"
            } else {
                "the kernel's walks"
            }
        ),
        ray_queries,
        elapsed: start.elapsed(),
        first_pixel: out.first_pixel,
        near_loop_limit: out.near_loop_limit,
        rerendered_batches: out.rerendered_batches,
    })
}
