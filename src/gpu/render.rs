//! Runs the kernel: uploads the packed scene, dispatches tiles and sample batches, accumulates
//! each tile on the GPU and reads it back when its samples are done.

use super::device::Gpu;
use super::kernel::{
    self, FixedCounts, KernelConfig, KernelFeatures, Split, FIXED_COUNTS_LIMIT,
    FIXED_COUNTS_TRIANGLE_LIMIT,
};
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
/// Counters per workgroup: camera, shadow and secondary rays, pixels near lavapipe's loop limit,
/// and the most loop iterations one sample took. One slot per workgroup, not per tile: atomics
/// that both lavapipe threads hit cost some 7 ms per 65,536 invocations.
const SLOT_WORDS: usize = 5;
/// Workgroups of a full tile: `BLOCKS_PER_TILE` in shaders/render.wgsl.
const BLOCKS_PER_TILE: usize = ((TILE / BLOCK) * (TILE / BLOCK)) as usize;
const TILE_WORDS: usize = BLOCKS_PER_TILE * SLOT_WORDS;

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

/// An eighth of 65535: lavapipe counts the loops of a whole SIMD group, which the kernel's
/// count falls short of (it misses unrolled loops and passes that no lane needs; the instancing
/// scene at 64 samples measured 5.5× its count). A batch that still loses samples is rendered
/// again with a smaller one (see `render`).
const LOOP_BUDGET: u32 = 8_000;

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
    kernel::validate(&source, config.subgroups)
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
/// kernel variants exist) when it fits the uniform limit, else a storage array, in parts of at
/// most `part_limit` bytes when it is one of `SPLIT_ARRAYS`.
struct SceneArray {
    /// The bytes of each binding: one unless split.
    parts: Vec<Vec<u8>>,
    uniform_length: Option<u32>,
    split: Option<Split>,
}

fn scene_array<T: bytemuck::Pod>(
    items: &[T],
    uniform_limit: u64,
    part_limit: Option<u64>,
) -> SceneArray {
    let size = std::mem::size_of::<T>();
    let length = items.len().next_power_of_two();
    if (length * size) as u64 <= uniform_limit {
        let mut bytes = bytemuck::cast_slice(items).to_vec();
        bytes.resize(length * size, 0);
        return SceneArray {
            parts: vec![bytes],
            uniform_length: Some(length as u32),
            split: None,
        };
    }
    let chunk = part_limit.map_or(usize::MAX, |l| (l as usize / size).max(1));
    let parts: Vec<Vec<u8>> = items
        .chunks(chunk)
        .map(|c| bytemuck::cast_slice(c).to_vec())
        .collect();
    SceneArray {
        split: (parts.len() > 1).then_some(Split {
            chunk: chunk as u32,
            parts: parts.len() as u32,
        }),
        parts,
        uniform_length: None,
    }
}

/// `part_limit`: the most bytes of one part of the arrays that may be split (`SPLIT_ARRAYS`),
/// which are uniform only when they fit it too.
fn scene_arrays(packed: &PackedScene, uniform_limit: u64, part_limit: u64) -> [SceneArray; 6] {
    let part = |index: usize| {
        kernel::SPLIT_ARRAYS
            .iter()
            .any(|(i, _)| *i == index)
            .then_some(part_limit)
    };
    let uniform = |index: usize| part(index).map_or(uniform_limit, |p| p.min(uniform_limit));
    [
        scene_array(&packed.instances, uniform(0), part(0)),
        scene_array(&packed.geometry, uniform(1), part(1)),
        scene_array(&packed.meshes, uniform(2), part(2)),
        scene_array(&packed.triangles, uniform(3), part(3)),
        scene_array(&packed.materials, uniform(4), part(4)),
        scene_array(&packed.lights, uniform(5), part(5)),
    ]
}

/// The most bytes one storage binding may hold on this adapter.
fn binding_limit(limits: &wgpu::Limits) -> u64 {
    limits
        .max_storage_buffer_binding_size
        .min(limits.max_buffer_size)
}

/// A clear error, before any GPU allocation, for a scene that does not fit the adapter's limits.
fn check_limits(
    limits: &wgpu::Limits,
    device: &str,
    arrays: &[SceneArray; 6],
    tiles: usize,
    part_limit: u64,
) -> Result<()> {
    const NAMES: [&str; 6] = [
        "instances",
        "geometry (vertices, normals, BVH nodes)",
        "meshes",
        "triangles",
        "materials",
        "lights",
    ];
    let limit = binding_limit(limits);
    // The accumulator and the ray counters.
    let mut bindings = 2;
    for (array, what) in arrays.iter().zip(NAMES) {
        if array.uniform_length.is_some() {
            continue;
        }
        let size: u64 = array.parts.iter().map(|p| p.len() as u64).sum();
        if array.parts.len() as u32 > kernel::MAX_PARTS {
            bail!(
                "the {what} would take {}: more than {} storage buffers of {}",
                byte_size(size),
                kernel::MAX_PARTS,
                byte_size(part_limit)
            );
        }
        if array.parts.iter().any(|p| p.len() as u64 > limit) {
            bail!(
                "the {what} would take {}, but {device} allows {} per storage buffer",
                byte_size(size),
                byte_size(limit)
            );
        }
        bindings += array.parts.len() as u32;
    }
    let counters = (tiles * TILE_WORDS * 4) as u64;
    if counters > limit {
        bail!(
            "the ray counters would take {}, but {device} allows {} per storage buffer",
            byte_size(counters),
            byte_size(limit)
        );
    }
    if bindings > limits.max_storage_buffers_per_shader_stage {
        bail!(
            "the scene needs {bindings} storage buffers, but {device} allows {} per shader",
            limits.max_storage_buffers_per_shader_stage
        );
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
    // 64 KiB is the uniform binding size every Vulkan device offers.
    let uniform_limit = gpu.limits.max_uniform_buffer_binding_size.min(64 << 10);
    let limit = binding_limit(&gpu.limits);
    let part_limit = options.part_limit.map_or(limit, |l| l.min(limit));
    let arrays = scene_arrays(&packed, uniform_limit, part_limit);
    check_limits(
        &gpu.limits,
        &gpu.info.name,
        &arrays,
        tiles.len(),
        part_limit,
    )?;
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
        splits: kernel::SPLIT_ARRAYS.map(|(i, _)| arrays[i].split),
        features,
        sampler: r.sampler,
        fixed_counts: (options.specialize
            && scene.instances.len() as u32 <= FIXED_COUNTS_LIMIT
            && scene.lights.len() as u32 <= FIXED_COUNTS_LIMIT
            && scene
                .meshes
                .iter()
                .all(|m| (m.triangles.len() as u64) < FIXED_COUNTS_TRIANGLE_LIMIT as u64))
        .then_some(FixedCounts {
            kind_start: packed.params.kind_start,
            instances: scene.instances.len() as u32,
            lights: scene.lights.len() as u32,
        }),
        subgroups: options.subgroups && gpu.subgroups,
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
            size: (tiles.len() * TILE_WORDS * 4) as u64,
            usage: wgpu::BufferUsages::STORAGE
                | wgpu::BufferUsages::COPY_SRC
                | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        // (binding, buffer) for every part of every scene array.
        let mut scene_buffers = Vec::new();
        for (i, a) in arrays.iter().enumerate() {
            for (part, bytes) in a.parts.iter().enumerate() {
                let binding = match part {
                    0 => 1 + i as u32,
                    p => kernel::part_binding(i, p as u32),
                };
                let buffer = gpu
                    .device
                    .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                        label: Some("scene array"),
                        contents: bytes,
                        usage: match a.uniform_length {
                            Some(_) => wgpu::BufferUsages::UNIFORM,
                            None => wgpu::BufferUsages::STORAGE,
                        },
                    });
                scene_buffers.push((binding, buffer));
            }
        }
        let mut entries = vec![wgpu::BindGroupEntry {
            binding: 0,
            resource: params.as_entire_binding(),
        }];
        for (binding, b) in &scene_buffers {
            entries.push(wgpu::BindGroupEntry {
                binding: *binding,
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
    let mut rerendered = 0;
    for (slot, &(origin, size)) in tiles.iter().enumerate() {
        let blocks_x = size[0].div_ceil(BLOCK);
        let blocks = blocks_x * size[1].div_ceil(BLOCK);
        let tile_pixels = size[0] as u64 * size[1] as u64;
        let mut batch = if lavapipe {
            1
        } else {
            (RAYS_PER_DISPATCH / tile_pixels).clamp(1, r.samples as u64) as u32
        };
        let slot_offset = (slot * TILE_WORDS * 4) as u64;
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
                    read_back_range(&gpu, &counters, slot_offset, (TILE_WORDS * 4) as u64)?;
                let traced: u64 = words.chunks_exact(SLOT_WORDS).map(|c| c[0] as u64).sum();
                let expected = tile_pixels * end as u64;
                if traced < expected && batch > 1 {
                    rerendered += 1;
                    batch_cap = (batch / 4).max(1);
                    batch = 1;
                    begin = 0;
                    let mut encoder = gpu.device.create_command_encoder(&Default::default());
                    encoder.clear_buffer(&accum, 0, None);
                    encoder.clear_buffer(&counters, slot_offset, Some((TILE_WORDS * 4) as u64));
                    gpu.queue.submit([encoder.finish()]);
                    continue;
                }
                if begin == 0 {
                    let most = words.chunks_exact(SLOT_WORDS).map(|c| c[4]).max();
                    batch = lavapipe_batch(most.unwrap_or(0), r.samples).min(batch_cap);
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
        rerendered_batches: rerendered,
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
        let scene = crate::scene::load_file(std::path::Path::new("scenes/showcase.toml")).unwrap();
        let packed = pack(&scene);
        let limits = wgpu::Limits::default();
        let big = binding_limit(&limits);
        check_limits(
            &limits,
            "big",
            &scene_arrays(&packed, 64 << 10, big),
            4,
            big,
        )
        .unwrap();
        // Every array in storage, in bindings of at most 256 bytes: the instances cannot be split.
        let tiny = wgpu::Limits {
            max_storage_buffer_binding_size: 256,
            ..wgpu::Limits::default()
        };
        let arrays = scene_arrays(&packed, 0, 256);
        assert!(arrays[1].split.is_some_and(|s| s.parts > 1));
        let e = check_limits(&tiny, "tiny", &arrays, 4, 256)
            .unwrap_err()
            .to_string();
        let size = std::mem::size_of_val(packed.instances.as_slice());
        assert_eq!(
            e,
            format!(
                "the instances would take {}, but tiny allows 256 bytes per storage buffer",
                byte_size(size as u64)
            )
        );
        // Vertices split into more parts than the kernel binds.
        let arrays = scene_arrays(&packed, 64 << 10, 256);
        let e = check_limits(&limits, "big", &arrays, 4, 256)
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("the geometry (vertices, normals, BVH nodes) would take"),
            "{e}"
        );
        assert!(
            e.ends_with("more than 15 storage buffers of 256 bytes"),
            "{e}"
        );
        // More storage bindings than the adapter has.
        let few = wgpu::Limits {
            max_storage_buffers_per_shader_stage: 4,
            ..wgpu::Limits::default()
        };
        let arrays = scene_arrays(&packed, 0, 4096);
        let e = check_limits(&few, "few", &arrays, 4, 4096)
            .unwrap_err()
            .to_string();
        assert!(
            e.ends_with("storage buffers, but few allows 4 per shader"),
            "{e}"
        );
    }

    #[test]
    fn split_arrays_keep_every_element_in_order() {
        let items: Vec<[f32; 4]> = (0..1000).map(|i| [i as f32; 4]).collect();
        let a = scene_array(&items, 0, Some(16 * 300));
        assert_eq!(
            a.split,
            Some(Split {
                chunk: 300,
                parts: 4
            })
        );
        let joined: Vec<u8> = a.parts.concat();
        assert_eq!(joined, bytemuck::cast_slice::<_, u8>(&items));
        let whole = scene_array(&items, 0, Some(16 * 1000));
        assert_eq!((whole.split, whole.parts.len()), (None, 1));
    }

    #[test]
    fn the_kernel_uses_the_hosts_block_sizes() {
        let wgsl = include_str!("../../shaders/render.wgsl");
        for want in [
            format!("const BLOCK: u32 = {BLOCK}u;"),
            format!("const BLOCKS_PER_TILE: u32 = {BLOCKS_PER_TILE}u;"),
        ] {
            assert!(wgsl.contains(&want), "render.wgsl must declare {want}");
        }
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
        assert_eq!(lavapipe_batch(4000, 16), 2);
        assert_eq!(lavapipe_batch(0, 9), 9);
        assert!(lavapipe_batch(4000, 16) * 4000 * 8 < 65_535);
    }
}
