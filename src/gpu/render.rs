//! Runs the kernel: uploads the packed scene, dispatches tiles and sample batches, accumulates
//! each tile on the GPU and reads it back when its samples are done.

use super::device::Gpu;
use super::kernel::{self, FixedCounts, KernelConfig, KernelFeatures, FIXED_COUNTS_LIMIT};
use super::layout::Params;
use super::pack::{pack, PackedScene};
use crate::cpu::trace::stack_size;
use crate::cpu::RayCounts;
use crate::film::Film;
use crate::render::{RenderOptions, RenderOutput};
use crate::scene::{SamplerKind, Scene};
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
/// Counters per tile: camera, shadow and secondary rays, pixels near lavapipe's loop limit,
/// and the most loop iterations one sample of the tile took.
const SLOT_WORDS: usize = 5;

/// The tiles of at most TILE×TILE pixels covering the image: (origin, size).
pub fn tiles(width: u32, height: u32) -> Vec<([u32; 2], [u32; 2])> {
    let mut out = Vec::new();
    for y in (0..height).step_by(TILE as usize) {
        for x in (0..width).step_by(TILE as usize) {
            out.push(([x, y], [TILE.min(width - x), TILE.min(height - y)]));
        }
    }
    out
}

/// lavapipe ends every loop of an invocation after 65535 iterations in all. Knowing what one
/// sample of a tile took (by the kernel's own count), batch as many samples as fit LOOP_BUDGET.
pub fn lavapipe_batch(iterations_per_sample: u32, samples: u32) -> u32 {
    (LOOP_BUDGET / iterations_per_sample.max(1)).clamp(1, samples.max(1))
}

/// Well under 65535: the kernel's count misses the loops the compiler unrolls. A batch that still
/// loses samples is rendered again with a smaller one (see `render`).
const LOOP_BUDGET: u32 = 12_000;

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
    let uniform = padded as u64 <= uniform_limit;
    if uniform {
        bytes.resize(padded, 0);
    }
    SceneArray {
        bytes,
        uniform_length: uniform.then_some(length as u32),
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
fn check_limits(
    limits: &wgpu::Limits,
    device: &str,
    packed: &PackedScene,
    tiles: usize,
) -> Result<()> {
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
        ("ray counters", (tiles * SLOT_WORDS * 4) as u64),
    ];
    let binding = limits.max_storage_buffer_binding_size;
    let buffer = limits.max_buffer_size;
    for (what, size) in sizes {
        let limit = binding.min(buffer);
        if size > limit {
            bail!(
                "the {what} would take {}, but {device} allows {} per storage buffer",
                byte_size(size),
                byte_size(limit)
            );
        }
    }
    Ok(())
}

fn byte_size(bytes: u64) -> String {
    match bytes {
        b if b >= 1 << 20 => format!("{:.1} MiB", b as f64 / (1u64 << 20) as f64),
        b if b >= 1 << 10 => format!("{:.1} KiB", b as f64 / 1024.0),
        b => format!("{b} bytes"),
    }
}

pub fn render(
    scene: &Scene,
    options: &RenderOptions,
    progress: &indicatif::ProgressBar,
) -> Result<RenderOutput> {
    if scene.render.sampler == SamplerKind::Adaptive {
        bail!("the adaptive sampler runs on the CPU path only: use --backend cpu");
    }
    let start = Instant::now();
    let gpu = Gpu::get(options.adapter.as_deref())?;
    let r = &scene.render;
    let packed = pack(scene);
    packed.check_f32_range().map_err(anyhow::Error::msg)?;
    // lavapipe's loop limit counts every iteration of an invocation: each tile starts with one
    // sample per invocation and batches the rest by what that one took. Real GPUs batch at once.
    let lavapipe = gpu.info.device_type == wgpu::DeviceType::Cpu;
    let tiles = tiles(r.width, r.height);
    let pixels = r.width as u64 * r.height as u64;
    check_limits(&gpu.limits, &gpu.info.name, &packed, tiles.len())?;
    // 64 KiB is the uniform binding size every Vulkan device offers.
    let uniform_limit = gpu.limits.max_uniform_buffer_binding_size.min(64 << 10);
    let arrays = scene_arrays(&packed, uniform_limit);
    let (features, depth) = if options.specialize {
        let f = scene.features();
        (
            KernelFeatures::of(&f, super::pack::uses_tlas(scene)),
            f.depth,
        )
    } else {
        (KernelFeatures::ALL, r.max_depth)
    };
    let config = KernelConfig {
        stack_size: stack_size(depth) as u32,
        uniform_lengths: arrays.each_ref().map(|a| a.uniform_length),
        features,
        sampler: r.sampler,
        fixed_counts: (options.specialize
            && scene.instances.len() as u32 <= FIXED_COUNTS_LIMIT
            && scene.lights.len() as u32 <= FIXED_COUNTS_LIMIT)
            .then_some(FixedCounts {
                kind_start: packed.params.kind_start,
                instances: scene.instances.len() as u32,
                lights: scene.lights.len() as u32,
            }),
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
            size: TILE as u64 * TILE as u64 * 16,
            usage: wgpu::BufferUsages::STORAGE
                | wgpu::BufferUsages::COPY_SRC
                | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let counters = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("counters"),
            size: (tiles.len() * SLOT_WORDS * 4) as u64,
            usage: wgpu::BufferUsages::STORAGE
                | wgpu::BufferUsages::COPY_SRC
                | wgpu::BufferUsages::COPY_DST,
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
    let mut film = Film::new(r.width, r.height);
    let inv = 1.0 / r.samples as f32;
    let mut first_pixel = None;
    let mut dispatched = 0;
    for (slot, &(origin, size)) in tiles.iter().enumerate() {
        let blocks_x = size[0].div_ceil(BLOCK);
        let blocks = blocks_x * size[1].div_ceil(BLOCK);
        let tile_pixels = size[0] as u64 * size[1] as u64;
        let mut batch = if lavapipe {
            1
        } else {
            (RAYS_PER_DISPATCH / tile_pixels).clamp(1, r.samples as u64) as u32
        };
        let slot_offset = (slot * SLOT_WORDS * 4) as u64;
        // On lavapipe, the largest batch the tile may use: lowered when a batch lost samples.
        let mut batch_cap = r.samples;
        let mut encoder = gpu.device.create_command_encoder(&Default::default());
        encoder.clear_buffer(&accum, 0, None);
        gpu.queue.submit([encoder.finish()]);
        let mut begin = 0;
        while begin < r.samples {
            let end = (begin + batch).min(r.samples);
            let p = Params {
                block_count: blocks,
                tile_origin: origin,
                tile_size: size,
                sample_begin: begin,
                sample_end: end,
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
            // One dispatch in flight: the progress bar advances per dispatch and a fault surfaces at once.
            gpu.wait().with_context(|| {
                format!("dispatch {dispatched} (tile {slot}, samples {begin}..{end})")
            })?;
            dispatched += 1;
            first_pixel.get_or_insert_with(|| start.elapsed());
            progress.inc(tile_pixels * (end - begin) as u64);
            if lavapipe {
                // lavapipe's loop budget is only estimated from the kernel's own count, which
                // misses the loops the compiler unrolls: a batch that lost camera rays is
                // rendered again, from the tile's start, with a quarter of the batch.
                let words: Vec<u32> =
                    read_back_range(&gpu, &counters, slot_offset, (SLOT_WORDS * 4) as u64)?;
                let expected = tile_pixels * end as u64;
                if (words[0] as u64) < expected && batch > 1 {
                    batch_cap = (batch / 4).max(1);
                    batch = 1;
                    begin = 0;
                    let mut encoder = gpu.device.create_command_encoder(&Default::default());
                    encoder.clear_buffer(&accum, 0, None);
                    encoder.clear_buffer(&counters, slot_offset, Some((SLOT_WORDS * 4) as u64));
                    gpu.queue.submit([encoder.finish()]);
                    continue;
                }
                if begin == 0 {
                    batch = lavapipe_batch(words[4], r.samples).min(batch_cap);
                }
            }
            begin = end;
        }
        let sums: Vec<[f32; 4]> = read_back_range(&gpu, &accum, 0, tile_pixels * 16)?;
        for (row, line) in sums.chunks_exact(size[0] as usize).enumerate() {
            let start = ((origin[1] as usize + row) * r.width as usize) + origin[0] as usize;
            for (p, s) in film.pixels[start..start + line.len()].iter_mut().zip(line) {
                *p = [s[0] * inv, s[1] * inv, s[2] * inv];
            }
        }
    }

    let slots: Vec<u32> = read_back(&gpu, &counters)?;
    let mut counts = RayCounts::default();
    let mut near_loop_limit = 0u64;
    for c in slots.chunks_exact(SLOT_WORDS) {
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
    read_back_range(gpu, buffer, 0, buffer.size())
}

/// Copies `size` bytes from `offset` (both multiples of 4) of a buffer to the host.
pub fn read_back_range<T: bytemuck::Pod>(
    gpu: &Gpu,
    buffer: &wgpu::Buffer,
    offset: u64,
    size: u64,
) -> Result<Vec<T>> {
    let staging = gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback"),
        size,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut encoder = gpu.device.create_command_encoder(&Default::default());
    encoder.copy_buffer_to_buffer(buffer, offset, &staging, 0, size);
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
    fn a_scene_beyond_the_adapter_limits_is_a_clear_error() {
        let text = "[camera]\nposition = [0.0, 0.0, 3.0]\nlook_at = [0.0, 0.0, 0.0]\n[meshes.m]\n\
                    positions = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]\ntriangles = [[0, 1, 2]]\n\
                    [[objects]]\ntype = \"mesh\"\nmesh = \"m\"\n";
        let scene = crate::scene::load_str(
            text,
            std::path::Path::new("t.toml"),
            std::path::Path::new("."),
        )
        .unwrap();
        let packed = pack(&scene);
        check_limits(&wgpu::Limits::default(), "big", &packed, 4).unwrap();
        let tiny = wgpu::Limits {
            max_storage_buffer_binding_size: 32,
            ..wgpu::Limits::default()
        };
        let e = check_limits(&tiny, "tiny", &packed, 4)
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "the instances would take 112 bytes, but tiny allows 32 bytes per storage buffer"
        );
    }

    #[test]
    fn tiles_cover_every_pixel_once_in_few_enough_blocks() {
        let (w, h) = (600, 300);
        let mut seen = vec![0u32; (w * h) as usize];
        for (origin, size) in tiles(w, h) {
            assert!(size[0].div_ceil(BLOCK) * size[1].div_ceil(BLOCK) < 1031);
            for y in origin[1]..origin[1] + size[1] {
                for x in origin[0]..origin[0] + size[0] {
                    seen[(y * w + x) as usize] += 1;
                }
            }
        }
        assert!(seen.iter().all(|&n| n == 1));
    }

    #[test]
    fn lavapipe_batches_stay_within_the_loop_budget() {
        assert_eq!(lavapipe_batch(100_000, 16), 1);
        assert_eq!(lavapipe_batch(500, 16), 16);
        assert_eq!(lavapipe_batch(4000, 16), 3);
        assert_eq!(lavapipe_batch(0, 9), 9);
        assert!(lavapipe_batch(4000, 16) * 4000 * 5 < 65_535);
    }
}
