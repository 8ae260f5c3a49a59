//! Runs the kernel: uploads the packed scene, dispatches tiles and sample batches, accumulates on
//! the GPU, and reads the image back once.

use super::device::Gpu;
use super::kernel::{self, KernelConfig, KernelFeatures};
use super::layout::Params;
use super::pack::{pack, PackedScene};
use crate::cpu::trace::stack_size;
use crate::cpu::RayCounts;
use crate::film::Film;
use crate::render::{RenderOptions, RenderOutput};
use crate::scene::Scene;
use anyhow::{bail, Context, Result};
use std::sync::Arc;
use std::time::Instant;
use wgpu::util::DeviceExt;

/// Tiles of at most 256×256 pixels: 16×16 blocks, under the kernel's scatter prime (1031).
const TILE: u32 = 256;
/// Pixels per side of a workgroup: `BLOCK` in shaders/render.wgsl.
pub const BLOCK: u32 = 16;
/// Camera rays per dispatch: small enough that no dispatch nears an OS watchdog (about 2 s).
const RAYS_PER_DISPATCH: u64 = 1 << 20;

/// One dispatch: a tile and a range of sample indices.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Dispatch {
    pub origin: [u32; 2],
    pub size: [u32; 2],
    pub samples: (u32, u32),
}

/// `rays_per_dispatch` bounds the camera rays of one dispatch (at least one sample of a tile).
pub fn plan(width: u32, height: u32, samples: u32, rays_per_dispatch: u64) -> Vec<Dispatch> {
    let mut out = Vec::new();
    for y in (0..height).step_by(TILE as usize) {
        for x in (0..width).step_by(TILE as usize) {
            let size = [TILE.min(width - x), TILE.min(height - y)];
            let batch = (rays_per_dispatch / (size[0] as u64 * size[1] as u64))
                .clamp(1, samples as u64) as u32;
            for s in (0..samples).step_by(batch as usize) {
                out.push(Dispatch {
                    origin: [x, y],
                    size,
                    samples: (s, (s + batch).min(samples)),
                });
            }
        }
    }
    out
}

/// The compiled kernel for a stack size and entry point, cached for the life of the process.
pub fn pipeline(
    gpu: &Gpu,
    config: KernelConfig,
    entry: &'static str,
    source: impl FnOnce() -> String,
) -> Result<Arc<wgpu::ComputePipeline>> {
    if let Some(p) = gpu.pipelines.lock().unwrap().get(&(config, entry)) {
        return Ok(p.clone());
    }
    let source = source();
    kernel::validate(&source)
        .map_err(|e| anyhow::anyhow!("the WGSL kernel does not validate: {e}"))?;
    let pipeline = gpu.scoped("compiling the kernel", || {
        let module = gpu
            .device
            .create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("traco kernel"),
                source: wgpu::ShaderSource::Wgsl(source.into()),
            });
        gpu.device
            .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(entry),
                layout: None,
                module: &module,
                entry_point: Some(entry),
                compilation_options: Default::default(),
                cache: None,
            })
    })?;
    let pipeline = Arc::new(pipeline);
    gpu.pipelines
        .lock()
        .unwrap()
        .insert((config, entry), pipeline.clone());
    Ok(pipeline)
}

/// A scene array as the kernel binds it: a uniform array (padded to a power of two, so that few
/// kernel variants exist) when it fits the uniform limit, else a storage array.
struct SceneArray {
    bytes: Vec<u8>,
    uniform_length: Option<u32>,
}

fn scene_array<T: bytemuck::Pod>(items: &[T], uniform_limit: u64) -> SceneArray {
    let mut bytes = bytemuck::cast_slice(items).to_vec();
    let length = items.len().next_power_of_two();
    let padded = length * std::mem::size_of::<T>();
    if padded as u64 <= uniform_limit {
        bytes.resize(padded, 0);
        SceneArray {
            bytes,
            uniform_length: Some(length as u32),
        }
    } else {
        SceneArray {
            bytes,
            uniform_length: None,
        }
    }
}

fn scene_arrays(packed: &PackedScene, uniform_limit: u64) -> [SceneArray; 6] {
    [
        scene_array(&packed.instances, uniform_limit),
        scene_array(&packed.geometry, uniform_limit),
        scene_array(&packed.meshes, uniform_limit),
        scene_array(&packed.triangles, uniform_limit),
        scene_array(&packed.materials, uniform_limit),
        scene_array(&packed.lights, uniform_limit),
    ]
}

/// A clear error, before any allocation, for a scene that does not fit the adapter's limits.
fn check_limits(gpu: &Gpu, packed: &PackedScene, pixels: u64, dispatches: usize) -> Result<()> {
    let sizes = [
        (
            "instances",
            std::mem::size_of_val(packed.instances.as_slice()) as u64,
        ),
        (
            "geometry (shapes, vertices, normals)",
            std::mem::size_of_val(packed.geometry.as_slice()) as u64,
        ),
        (
            "meshes",
            std::mem::size_of_val(packed.meshes.as_slice()) as u64,
        ),
        (
            "triangles",
            std::mem::size_of_val(packed.triangles.as_slice()) as u64,
        ),
        (
            "materials",
            std::mem::size_of_val(packed.materials.as_slice()) as u64,
        ),
        (
            "lights",
            std::mem::size_of_val(packed.lights.as_slice()) as u64,
        ),
        ("image accumulator", pixels * 16),
        ("ray counters", dispatches as u64 * 16),
    ];
    let binding = gpu.limits.max_storage_buffer_binding_size;
    let buffer = gpu.limits.max_buffer_size;
    for (what, size) in sizes {
        let limit = binding.min(buffer);
        if size > limit {
            bail!(
                "the scene's {what} need {} MiB but {} allows {} MiB per storage buffer",
                size >> 20,
                gpu.info.name,
                limit >> 20
            );
        }
    }
    Ok(())
}

pub fn render(
    scene: &Scene,
    options: &RenderOptions,
    progress: &indicatif::ProgressBar,
) -> Result<RenderOutput> {
    let start = Instant::now();
    let gpu = Gpu::get(options.adapter.as_deref())?;
    let r = &scene.render;
    let packed = pack(scene);
    // lavapipe's loop limit counts every iteration of an invocation: one sample each keeps a
    // pixel's work far below it. Real GPUs take batches of samples.
    let rays_per_dispatch = if gpu.info.device_type == wgpu::DeviceType::Cpu {
        1
    } else {
        RAYS_PER_DISPATCH
    };
    let dispatches = plan(r.width, r.height, r.samples, rays_per_dispatch);
    let pixels = r.width as u64 * r.height as u64;
    check_limits(&gpu, &packed, pixels, dispatches.len())?;
    // 64 KiB is the uniform binding size every Vulkan device offers.
    let uniform_limit = gpu.limits.max_uniform_buffer_binding_size.min(64 << 10);
    let arrays = scene_arrays(&packed, uniform_limit);
    let features = if options.specialize {
        KernelFeatures::of(&scene.features())
    } else {
        KernelFeatures::ALL
    };
    let depth = if options.specialize {
        scene.features().depth
    } else {
        r.max_depth
    };
    let config = KernelConfig {
        stack_size: stack_size(depth) as u32,
        uniform_lengths: arrays.each_ref().map(|a| a.uniform_length),
        features,
    };
    let pipeline = pipeline(&gpu, config, kernel::ENTRY_POINT, || {
        kernel::source(&config)
    })?;

    let (bind_group, params, accum, counters) = gpu.scoped("uploading the scene", || {
        let params = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("params"),
            size: std::mem::size_of::<Params>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let accum = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("accum"),
            size: pixels * 16,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let counters = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("counters"),
            size: dispatches.len() as u64 * 16,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let scene_buffers = arrays.each_ref().map(|a| {
            gpu.device
                .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("scene array"),
                    contents: &a.bytes,
                    usage: match a.uniform_length {
                        Some(_) => wgpu::BufferUsages::UNIFORM,
                        None => wgpu::BufferUsages::STORAGE,
                    },
                })
        });
        let mut entries = vec![wgpu::BindGroupEntry {
            binding: 0,
            resource: params.as_entire_binding(),
        }];
        for (i, b) in scene_buffers.iter().enumerate() {
            entries.push(wgpu::BindGroupEntry {
                binding: 1 + i as u32,
                resource: b.as_entire_binding(),
            });
        }
        entries.push(wgpu::BindGroupEntry {
            binding: 7,
            resource: accum.as_entire_binding(),
        });
        entries.push(wgpu::BindGroupEntry {
            binding: 8,
            resource: counters.as_entire_binding(),
        });
        let bind_group = gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("scene"),
            layout: &pipeline.get_bind_group_layout(0),
            entries: &entries,
        });
        (bind_group, params, accum, counters)
    })?;

    progress.set_length(pixels * r.samples as u64);
    let mut first_pixel = None;
    for (slot, d) in dispatches.iter().enumerate() {
        let blocks_x = d.size[0].div_ceil(BLOCK);
        let blocks = blocks_x * d.size[1].div_ceil(BLOCK);
        let p = Params {
            block_count: blocks,
            tile_origin: d.origin,
            tile_size: d.size,
            sample_begin: d.samples.0,
            sample_end: d.samples.1,
            counter_slot: slot as u32,
            blocks_x,
            ..packed.params
        };
        gpu.queue.write_buffer(&params, 0, bytemuck::bytes_of(&p));
        let mut encoder = gpu.device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_compute_pass(&Default::default());
            pass.set_pipeline(&pipeline);
            pass.set_bind_group(0, &bind_group, &[]);
            pass.dispatch_workgroups(blocks, 1, 1);
        }
        gpu.queue.submit([encoder.finish()]);
        // One dispatch in flight: the progress bar advances per tile and a fault surfaces at once.
        gpu.wait()
            .with_context(|| format!("dispatch {slot} of {}", dispatches.len()))?;
        first_pixel.get_or_insert_with(|| start.elapsed());
        progress.inc(d.size[0] as u64 * d.size[1] as u64 * (d.samples.1 - d.samples.0) as u64);
    }

    let sums: Vec<[f32; 4]> = read_back(&gpu, &accum)?;
    let slots: Vec<u32> = read_back(&gpu, &counters)?;
    let inv = 1.0 / r.samples as f32;
    let film = Film {
        width: r.width,
        height: r.height,
        pixels: sums
            .iter()
            .map(|s| [s[0] * inv, s[1] * inv, s[2] * inv])
            .collect(),
    };
    let mut counts = RayCounts::default();
    let mut near_loop_limit = 0u64;
    for c in slots.chunks_exact(4) {
        counts.add(&RayCounts {
            camera: c[0] as u64,
            shadow: c[1] as u64,
            secondary: c[2] as u64,
        });
        near_loop_limit += c[3] as u64;
    }
    // Only lavapipe cuts loops short; elsewhere the count means nothing.
    if gpu.info.device_type != wgpu::DeviceType::Cpu {
        near_loop_limit = 0;
    }
    Ok(RenderOutput {
        film,
        counts,
        device: format!("gpu ({})", gpu.info.name),
        elapsed: start.elapsed(),
        first_pixel: first_pixel.unwrap_or_default(),
        near_loop_limit,
    })
}

/// Copies a storage buffer to the host.
pub fn read_back<T: bytemuck::Pod>(gpu: &Gpu, buffer: &wgpu::Buffer) -> Result<Vec<T>> {
    let staging = gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback"),
        size: buffer.size(),
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut encoder = gpu.device.create_command_encoder(&Default::default());
    encoder.copy_buffer_to_buffer(buffer, 0, &staging, 0, buffer.size());
    gpu.queue.submit([encoder.finish()]);
    let (tx, rx) = std::sync::mpsc::channel();
    staging.map_async(wgpu::MapMode::Read, .., move |r| {
        let _ = tx.send(r);
    });
    gpu.wait()?;
    rx.recv()
        .context("readback was never mapped")?
        .context("cannot map the readback buffer")?;
    let view = staging
        .get_mapped_range(..)
        .map_err(|e| anyhow::anyhow!("cannot read the readback buffer: {e:?}"))?;
    let data = bytemuck::cast_slice(&view).to_vec();
    drop(view);
    staging.unmap();
    Ok(data)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plan_covers_every_pixel_sample_once() {
        let (w, h, s) = (600, 300, 37);
        let mut seen = vec![0u32; (w * h) as usize];
        for d in plan(w, h, s, RAYS_PER_DISPATCH) {
            assert!(d.size[0].div_ceil(BLOCK) * d.size[1].div_ceil(BLOCK) < 1031);
            assert!(
                d.size[0] as u64 * d.size[1] as u64 * (d.samples.1 - d.samples.0) as u64
                    <= RAYS_PER_DISPATCH.max(TILE as u64 * TILE as u64)
            );
            for y in d.origin[1]..d.origin[1] + d.size[1] {
                for x in d.origin[0]..d.origin[0] + d.size[0] {
                    seen[(y * w + x) as usize] += d.samples.1 - d.samples.0;
                }
            }
        }
        assert!(seen.iter().all(|&n| n == s));
    }
}
