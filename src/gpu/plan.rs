//! What a GPU render will do, decided once and without a device: the packed scene, how each
//! scene array is bound, the kernel configuration, the tiles and how their samples are batched.
//! Every choice here is a pure function of the scene, the options and the adapter's facts.

use super::interface::{
    ArrayBinding, FIXED_COUNTS_LIMIT, FIXED_COUNTS_TRIANGLE_LIMIT, MAX_PARTS,
    SAMPLE_SLOTS_PER_PIXEL, SCENE_ARRAYS, SCENE_ARRAY_COUNT, TILE, TILE_COUNTER_BYTES,
};
use super::kernel::{FixedCounts, KernelConfig, KernelFeatures};
use super::pack::{pack, PackedScene};
use crate::geometry::Crop;
use crate::options::RenderOptions;
use crate::scene::{SamplerKind, Scene, Traversal};
use anyhow::Result;

/// What the plan needs to know of the adapter.
#[derive(Debug, Clone)]
pub struct AdapterFacts {
    pub name: String,
    pub limits: wgpu::Limits,
    /// lavapipe before Mesa 25 ends every loop of an invocation after 65,535 iterations in all:
    /// that budget then decides the batching. Measured with `traco-harness adapter-facts`: 22.3.6
    /// has it, 25.0.7 runs every loop to its end (docs/ARCHITECTURE.md, "lavapipe").
    pub loop_budget: bool,
    /// Opened with subgroup operations.
    pub subgroups: bool,
    /// Opened with ray queries.
    pub ray_query: bool,
    /// A CPU-based adapter (lavapipe), whose ray queries are software too: `--traversal auto`
    /// takes them there only on a CPU with AVX-512 and for scenes of several mesh instances
    /// (`AUTO_RAY_QUERY_MESHES`).
    pub cpu_based: bool,
    /// Whether the CPU this process runs on, which is a CPU-based adapter's device, has AVX-512
    /// (`avx512f`). Of the four machines measured, lavapipe's ray queries beat the kernel's
    /// walks on the three that have it (an Intel Xeon; AMD EPYCs of family 25, model 17 and of
    /// family 26) and lose on the AMD EPYC that has not: the feature is what tells them apart,
    /// not a measured cause.
    pub host_avx512: bool,
    /// The kernel goes through the scene's top-level BVH only above this many instances;
    /// below, its unrolled per-kind loops are faster (`tlas_threshold`).
    pub tlas_above: u32,
}

impl AdapterFacts {
    pub fn of(gpu: &super::Gpu) -> AdapterFacts {
        AdapterFacts {
            name: gpu.info.name.clone(),
            limits: gpu.limits.clone(),
            loop_budget: has_loop_budget(&gpu.info),
            tlas_above: tlas_threshold(&gpu.info),
            subgroups: gpu.subgroups,
            ray_query: gpu.ray_query,
            cpu_based: gpu.info.device_type == wgpu::DeviceType::Cpu,
            host_avx512: host_has_avx512(),
        }
    }
}

#[cfg(target_arch = "x86_64")]
fn host_has_avx512() -> bool {
    std::arch::is_x86_feature_detected!("avx512f")
}

#[cfg(not(target_arch = "x86_64"))]
fn host_has_avx512() -> bool {
    false
}

/// Whether the adapter is a lavapipe older than Mesa 25 (or of a version it does not say).
pub fn has_loop_budget(info: &wgpu::AdapterInfo) -> bool {
    lavapipe_mesa(info).is_some_and(|major| major < NO_LOOP_BUDGET_FROM)
}

/// The first Mesa whose lavapipe has no loop budget (measured: 22.3.6 has one, 25.0.7 not).
pub const NO_LOOP_BUDGET_FROM: u32 = 25;

/// lavapipe from the Mesa that has no loop budget on: it takes the top-level BVH sooner, and
/// `--backend auto` takes it for large renders.
pub fn is_recent_lavapipe(info: &wgpu::AdapterInfo) -> bool {
    lavapipe_mesa(info).is_some_and(|major| major >= NO_LOOP_BUDGET_FROM)
}

/// The Mesa major version of a lavapipe adapter, 0 where its driver string does not say; None
/// for any other adapter.
pub fn lavapipe_mesa(info: &wgpu::AdapterInfo) -> Option<u32> {
    lavapipe_of(info.device_type, &info.driver, &info.driver_info)
}

fn lavapipe_of(device_type: wgpu::DeviceType, driver: &str, driver_info: &str) -> Option<u32> {
    (device_type == wgpu::DeviceType::Cpu && driver == "llvmpipe")
        .then(|| mesa_major(driver_info).unwrap_or(0))
}

/// Instances above which the top-level BVH beats the kernel's unrolled per-kind loops, as
/// measured on lattices of spheres and on the shipped scenes (the figures are in
/// docs/ARCHITECTURE.md, "lavapipe"): on Mesa 22.3.6's lavapipe above 32, on 25.0.7 above 12.
/// Adapters not measured keep the older rule.
pub fn tlas_threshold(info: &wgpu::AdapterInfo) -> u32 {
    if is_recent_lavapipe(info) {
        12
    } else {
        FIXED_COUNTS_LIMIT
    }
}

/// The major version in a driver string such as `Mesa 25.0.7-2~bpo12+1 (LLVM 15.0.6)`.
pub fn mesa_major(driver_info: &str) -> Option<u32> {
    let version = driver_info.split("Mesa ").nth(1)?;
    version.split('.').next()?.parse().ok()
}

/// A scene array as the kernel binds it, with the bytes of each of its bindings.
#[derive(Debug, Clone)]
pub struct BoundArray {
    pub binding: ArrayBinding,
    /// One entry unless split; never empty (wgpu cannot bind an empty buffer).
    pub parts: Vec<Vec<u8>>,
}

/// A tile of the image: at most TILE×TILE pixels, accumulated on the GPU and read back whole.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Tile {
    pub origin: [u32; 2],
    pub size: [u32; 2],
}

impl Tile {
    /// The whole of `crop` as one tile: the region a refining pass's entries index.
    pub fn over(crop: &Crop) -> Tile {
        Tile {
            origin: [crop.x0, crop.y0],
            size: [crop.width(), crop.height()],
        }
    }

    pub fn pixels(&self) -> u64 {
        self.size[0] as u64 * self.size[1] as u64
    }
}

/// How a tile's samples are split into dispatches.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Batching {
    /// lavapipe before Mesa 25: one sample first, then as many as fit its loop budget
    /// (`tiles::LavapipeBatches`).
    Lavapipe,
    /// A CPU-based adapter without the budget (lavapipe from Mesa 25): a tile of more than one
    /// sample a pixel (`Plan::per_sample`), and every refining pass, an invocation per pixel and
    /// sample, in as few dispatches as the accumulator allows; other tiles as `Timed`. A CPU
    /// has no watchdog, and one pixel's samples side by side in a SIMD group take more alike
    /// paths than neighbouring pixels do (docs/BENCHMARKS.md, "Adaptive sampling" and "A SIMD
    /// group to a pixel's samples").
    Cpu,
    /// Every other adapter: as many samples per dispatch as keep it near `DISPATCH_SECONDS`, by
    /// the time the last dispatch took (`tiles::timed_batch`).
    Timed,
}

pub struct Plan {
    pub packed: PackedScene,
    pub arrays: [BoundArray; SCENE_ARRAY_COUNT],
    pub config: KernelConfig,
    pub tiles: Vec<Tile>,
    pub batching: Batching,
    pub samples: u32,
    /// The pixels rendered, in full-image coordinates: the film is this big.
    pub crop: Crop,
    /// The adaptive sampler's first pass covers the crop and a two-pixel halo, in these tiles
    /// (none for the other samplers), and its second the crop and a one-pixel halo (`inner`):
    /// each decides by the neighbours of the next one's pixels.
    pub halo: Crop,
    pub halo_tiles: Vec<Tile>,
    pub inner: Crop,
    /// The adaptive sampler's levels (`cpu::sampler::levels`); each after the first is a pass
    /// over the pixels that go on (of `inner`, then of the crop), in chunks of a tile's pixels
    /// with counter slots of their own (`refine_slot`). Empty for the other samplers.
    pub levels: Vec<u32>,
    /// What the adaptive sampler decides by (`[render] adaptive_threshold`, `exposure`).
    pub adaptive_threshold: f32,
    pub exposure: f64,
}

/// 64 KiB is the uniform binding size every Vulkan device offers.
const UNIFORM_LIMIT: u64 = 64 << 10;

impl Plan {
    pub fn new(scene: &Scene, options: &RenderOptions, adapter: &AdapterFacts) -> Result<Plan> {
        let r = &scene.render;
        let hardware = hardware_traversal(scene, adapter)?;
        // The kernel's own top-level BVH holds meshes too: with ray queries the analytic shapes
        // go through the per-kind loops.
        let tlas = uses_tlas(scene, adapter) && !hardware;
        let packed = pack(scene, tlas);
        packed.check_f32_range().map_err(|message| BeyondAdapter {
            message,
            beyond_f32: true,
        })?;
        let crop = options.crop.unwrap_or(Crop::whole(r.width, r.height));
        let tiles = tiles(&crop);
        let adaptive = r.sampler == SamplerKind::Adaptive;
        let halo = crop.grown(2, r.width, r.height);
        let inner = crop.grown(1, r.width, r.height);
        let (halo_tiles, levels) = if adaptive {
            let k = crate::scene::grid_side(r.samples).unwrap_or(2);
            (self::tiles(&halo), crate::cpu::sampler::levels(k))
        } else {
            (Vec::new(), Vec::new())
        };
        let uniform_limit = adapter
            .limits
            .max_uniform_buffer_binding_size
            .min(UNIFORM_LIMIT);
        let limit = binding_limit(&adapter.limits);
        let part_limit = options.part_limit.map_or(limit, |l| l.min(limit));
        let arrays = bind_arrays(&packed, uniform_limit, part_limit);
        check_limits(
            &adapter.limits,
            &adapter.name,
            &arrays,
            counter_slots(tiles.len(), halo_tiles.len(), levels.len()),
            part_limit,
        )?;
        let (features, depth) = if options.specialize {
            let f = scene.features();
            (KernelFeatures::of(&f, tlas, hardware), f.depth)
        } else {
            let all = KernelFeatures {
                ray_query: hardware,
                ..KernelFeatures::GENERIC
            };
            (all, r.max_depth)
        };
        let fixed = options.specialize
            && scene.instances.len() as u32 <= FIXED_COUNTS_LIMIT
            && scene.lights.len() as u32 <= FIXED_COUNTS_LIMIT
            && scene
                .meshes
                .iter()
                .all(|m| (m.triangles().len() as u64) < FIXED_COUNTS_TRIANGLE_LIMIT as u64);
        let batching = match (adapter.loop_budget, adapter.cpu_based) {
            (true, _) => Batching::Lavapipe,
            (false, true) => Batching::Cpu,
            (false, false) => Batching::Timed,
        };
        let config = KernelConfig {
            stack_size: crate::cpu::trace::stack_size(depth) as u32,
            arrays: arrays.each_ref().map(|a| a.binding),
            features,
            sampler: r.sampler,
            fixed_counts: fixed.then_some(FixedCounts {
                kind_start: packed.params.kind_start,
                instances: scene.instances.len() as u32,
                lights: scene.lights.len() as u32,
            }),
            subgroups: options.subgroups && adapter.subgroups,
            // The count is what lavapipe's batches are sized from, and nothing else reads it.
            count_loops: batching == Batching::Lavapipe,
        };
        Ok(Plan {
            packed,
            arrays,
            config,
            tiles,
            batching,
            samples: r.samples,
            crop,
            halo,
            halo_tiles,
            inner,
            levels,
            adaptive_threshold: r.adaptive_threshold as f32,
            exposure: r.exposure,
        })
    }

    /// Bytes of the counters buffer: one slot per workgroup of every tile of every pass (a
    /// refining pass's workgroups share a chunk's).
    pub fn counter_bytes(&self) -> u64 {
        counter_bytes(counter_slots(
            self.tiles.len(),
            self.halo_tiles.len(),
            self.levels.len(),
        ))
    }

    /// The counter slot of chunk `chunk` (a tile's worth of the pixels that go on) in the
    /// adaptive sampler's pass `pass` (1 for the second level): the first pass has a slot per
    /// halo tile, and each later pass as many (it has no more pixels than the halo).
    pub fn refine_slot(&self, pass: usize, chunk: usize) -> usize {
        self.halo_tiles.len() * pass + chunk
    }

    /// Whether a tile's samples are traced an invocation per pixel and sample, the host adding
    /// each pixel's colours in sample order (the adaptive sampler's refining passes always are):
    /// on CPU-based adapters, where a pixel has more than one sample (at one, a SIMD group holds
    /// eight pixels either way, and the host's work is the difference: docs/BENCHMARKS.md, "A
    /// SIMD group to a pixel's samples").
    pub fn per_sample(&self) -> bool {
        self.batching == Batching::Cpu && self.samples > 1
    }

    /// Bytes of the accumulator: a sum per pixel of a tile, or the slots of passes of an
    /// invocation per sample (`SAMPLE_SLOTS_PER_PIXEL`).
    pub fn accum_bytes(&self) -> u64 {
        let slots = if self.halo_tiles.is_empty() && !self.per_sample() {
            1
        } else {
            SAMPLE_SLOTS_PER_PIXEL
        };
        TILE as u64 * TILE as u64 * 16 * slots as u64
    }
}

/// Counter slots: the crop's tiles, or the halo's once per level of the adaptive sampler.
fn counter_slots(tiles: usize, halo_tiles: usize, levels: usize) -> usize {
    if halo_tiles == 0 {
        tiles
    } else {
        halo_tiles * levels
    }
}

fn counter_bytes(tiles: usize) -> u64 {
    tiles as u64 * TILE_COUNTER_BYTES
}

/// Whether the kernel goes through the top-level BVH: where the scene has one (the CPU's rule),
/// but not for scenes of up to the adapter's `tlas_above` instances, whose unrolled per-kind
/// loops beat a tree whose leaves branch on the shape kind.
pub fn uses_tlas(scene: &Scene, adapter: &AdapterFacts) -> bool {
    scene.uses_tlas() && scene.instances.len() as u32 > adapter.tlas_above.min(FIXED_COUNTS_LIMIT)
}

/// Mesh instances from which `--traversal auto` takes lavapipe's ray queries, on a CPU with
/// AVX-512 (`AdapterFacts::host_avx512`). Measured on Mesa 25.0.7 on four hosts, whose figures
/// are in docs/BENCHMARKS.md, "Hardware traversal": on the three with AVX-512 (an Intel Xeon,
/// AMD EPYCs of families 25 and 26) they win from two mesh instances on, and with one they lose
/// twice in three (their acceleration structure is built anew each render); on the one without
/// (an AMD EPYC) they never win.
pub const AUTO_RAY_QUERY_MESHES: usize = 2;

/// Whether the kernel traces meshes with the adapter's ray queries: `traversal = "hardware"`
/// (an error where the adapter has none), or `"auto"` where they are measured to pay (on a
/// hardware GPU, fixed-function units: wherever it has them); never for a scene without meshes.
pub fn hardware_traversal(scene: &Scene, adapter: &AdapterFacts) -> Result<bool> {
    let mesh_instances = scene
        .instances
        .iter()
        .filter(|i| matches!(i.shape, crate::scene::Shape::Mesh { .. }))
        .count();
    let meshes = mesh_instances > 0;
    Ok(match scene.render.traversal {
        Traversal::Software => false,
        Traversal::Auto => {
            meshes
                && adapter.ray_query
                && (!adapter.cpu_based
                    || (adapter.host_avx512 && mesh_instances >= AUTO_RAY_QUERY_MESHES))
        }
        Traversal::Hardware if !adapter.ray_query => {
            return Err(BeyondAdapter::limit(format!(
                "traversal \"hardware\" needs ray queries, which {} does not offer (`traco info` says which adapters do)",
                adapter.name
            ))
            .into())
        }
        Traversal::Hardware => meshes,
    })
}

/// The tiles of at most TILE×TILE pixels covering the image.
pub fn tiles(crop: &Crop) -> Vec<Tile> {
    let mut out = Vec::new();
    for y in (crop.y0..crop.y1).step_by(TILE as usize) {
        for x in (crop.x0..crop.x1).step_by(TILE as usize) {
            out.push(Tile {
                origin: [x, y],
                size: [TILE.min(crop.x1 - x), TILE.min(crop.y1 - y)],
            });
        }
    }
    out
}

/// A scene array as the kernel binds it: a uniform array (padded to a power of two, so that few
/// kernel variants exist) when it fits the uniform limit, else a storage array, in parts of at
/// most `part_limit` bytes when it is splittable.
fn bind_array(
    bytes: &[u8],
    element: usize,
    uniform_limit: u64,
    part_limit: Option<u64>,
) -> BoundArray {
    // An empty array is bound as one zeroed element.
    let zero = vec![0u8; element];
    let bytes = if bytes.is_empty() { &zero[..] } else { bytes };
    let length = (bytes.len() / element).next_power_of_two();
    if (length * element) as u64 <= uniform_limit {
        let mut padded = bytes.to_vec();
        padded.resize(length * element, 0);
        return BoundArray {
            binding: ArrayBinding::Uniform(length as u32),
            parts: vec![padded],
        };
    }
    // One copy of the bytes, however many parts: ten million triangles are hundreds of MiB.
    let chunk = part_limit.map_or(usize::MAX, |l| (l as usize / element).max(1));
    let parts: Vec<Vec<u8>> = bytes
        .chunks(chunk.saturating_mul(element))
        .map(<[u8]>::to_vec)
        .collect();
    BoundArray {
        binding: match parts.len() {
            1 => ArrayBinding::Storage,
            n => ArrayBinding::Split {
                chunk: chunk as u32,
                parts: n as u32,
            },
        },
        parts,
    }
}

/// Every scene array bound. `part_limit`: the most bytes of one part of a splittable array,
/// which is uniform only when it fits that too.
fn bind_arrays(
    packed: &PackedScene,
    uniform_limit: u64,
    part_limit: u64,
) -> [BoundArray; SCENE_ARRAY_COUNT] {
    let bytes = packed.arrays.bytes();
    std::array::from_fn(|i| {
        let a = &SCENE_ARRAYS[i];
        let part = a.split_accessor.map(|_| part_limit);
        let uniform = part.map_or(uniform_limit, |p| p.min(uniform_limit));
        bind_array(bytes[i], a.element_size, uniform, part)
    })
}

/// The most bytes one storage binding may hold on this adapter.
fn binding_limit(limits: &wgpu::Limits) -> u64 {
    limits
        .max_storage_buffer_binding_size
        .min(limits.max_buffer_size)
}

/// A scene or setting beyond what the adapter offers (its limits, f32, ray queries): bad input
/// (exit status 2), not a failure of traco's.
#[derive(Debug, thiserror::Error)]
#[error("{message}{}", if *.beyond_f32 { "; use --backend cpu" } else { "" })]
pub struct BeyondAdapter {
    pub message: String,
    /// Beyond the GPU path's f32, which the scene alone decides (not the adapter, not the
    /// piece): `auto` may then take the CPU path, every piece of a frame alike.
    pub beyond_f32: bool,
}

impl BeyondAdapter {
    fn limit(message: String) -> Self {
        BeyondAdapter {
            message,
            beyond_f32: false,
        }
    }
}

macro_rules! beyond {
    ($($arg:tt)*) => {
        return Err(BeyondAdapter::limit(format!($($arg)*)).into())
    };
}

/// A clear error, before any GPU allocation, for a scene that does not fit the adapter's limits.
fn check_limits(
    limits: &wgpu::Limits,
    device: &str,
    arrays: &[BoundArray; SCENE_ARRAY_COUNT],
    tiles: usize,
    part_limit: u64,
) -> Result<()> {
    let limit = binding_limit(limits);
    // The accumulator and the ray counters.
    let mut bindings = 2;
    for (array, decl) in arrays.iter().zip(&SCENE_ARRAYS) {
        if let ArrayBinding::Uniform(_) = array.binding {
            continue;
        }
        let what = decl.what;
        let size: u64 = array.parts.iter().map(|p| p.len() as u64).sum();
        if array.parts.len() as u32 > MAX_PARTS {
            beyond!(
                "the {what} would take {}: more than {MAX_PARTS} storage buffers of {}",
                byte_size(size),
                byte_size(part_limit)
            );
        }
        if array.parts.iter().any(|p| p.len() as u64 > limit) {
            beyond!(
                "the {what} would take {}, but {device} allows {} per storage buffer",
                byte_size(size),
                byte_size(limit)
            );
        }
        bindings += array.parts.len() as u32;
    }
    let counters = counter_bytes(tiles);
    if counters > limit {
        beyond!(
            "the ray counters would take {}, but {device} allows {} per storage buffer",
            byte_size(counters),
            byte_size(limit)
        );
    }
    if bindings > limits.max_storage_buffers_per_shader_stage {
        beyond!(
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gpu::interface::{BLOCK, BLOCKS_PER_TILE};

    fn showcase() -> Scene {
        crate::scene::load_file(std::path::Path::new("scenes/showcase.toml")).unwrap()
    }

    fn facts(limits: wgpu::Limits, loop_budget: bool) -> AdapterFacts {
        AdapterFacts {
            name: "test".into(),
            limits,
            loop_budget,
            subgroups: true,
            tlas_above: FIXED_COUNTS_LIMIT,
            ray_query: false,
            cpu_based: true,
            host_avx512: false,
        }
    }

    /// The loop budget is lavapipe's before Mesa 25, read from the adapter's driver string.
    #[test]
    fn the_loop_budget_follows_the_mesa_version() {
        let loop_budget_of = |device_type, driver, driver_info| {
            lavapipe_of(device_type, driver, driver_info)
                .is_some_and(|major| major < NO_LOOP_BUDGET_FROM)
        };
        let cpu = wgpu::DeviceType::Cpu;
        assert!(loop_budget_of(cpu, "llvmpipe", "Mesa 22.3.6 (LLVM 15.0.6)"));
        assert!(loop_budget_of(
            cpu,
            "llvmpipe",
            "Mesa 24.2.8-1 (LLVM 17.0.6)"
        ));
        assert!(loop_budget_of(cpu, "llvmpipe", "unknown"));
        assert!(!loop_budget_of(
            cpu,
            "llvmpipe",
            "Mesa 25.0.7-2~bpo12+1 (LLVM 15.0.6)"
        ));
        assert!(!loop_budget_of(
            cpu,
            "llvmpipe",
            "Mesa 26.1.0 (LLVM 19.1.7)"
        ));
        assert!(!loop_budget_of(
            wgpu::DeviceType::DiscreteGpu,
            "NVIDIA",
            "580.95.05"
        ));
        assert_eq!(mesa_major("Mesa 25.0.7-2~bpo12+1 (LLVM 15.0.6)"), Some(25));
        assert_eq!(mesa_major("580.95.05"), None);
    }

    #[test]
    fn a_scene_beyond_the_adapter_limits_is_a_clear_error() {
        let packed = pack(&showcase(), false);
        let limits = wgpu::Limits::default();
        let big = binding_limit(&limits);
        check_limits(&limits, "big", &bind_arrays(&packed, 64 << 10, big), 4, big).unwrap();
        // Every array in storage, in bindings of at most 256 bytes: the instances cannot be split.
        let tiny = wgpu::Limits {
            max_storage_buffer_binding_size: 256,
            ..wgpu::Limits::default()
        };
        let arrays = bind_arrays(&packed, 0, 256);
        assert!(matches!(arrays[1].binding, ArrayBinding::Split { parts, .. } if parts > 1));
        let e = check_limits(&tiny, "tiny", &arrays, 4, 256)
            .unwrap_err()
            .to_string();
        let size = std::mem::size_of_val(packed.arrays.instances.as_slice());
        assert_eq!(
            e,
            format!(
                "the instances would take {}, but tiny allows 256 bytes per storage buffer",
                byte_size(size as u64)
            )
        );
        // Vertices split into more parts than the kernel binds.
        let arrays = bind_arrays(&packed, 64 << 10, 256);
        let e = check_limits(&limits, "big", &arrays, 4, 256)
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("the geometry (vertices, normals, uvs, BVH nodes) would take"),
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
        let arrays = bind_arrays(&packed, 0, 4096);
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
        let bytes: &[u8] = bytemuck::cast_slice(&items);
        let a = bind_array(bytes, 16, 0, Some(16 * 300));
        assert_eq!(
            a.binding,
            ArrayBinding::Split {
                chunk: 300,
                parts: 4
            }
        );
        assert_eq!(a.parts.concat(), bytes);
        let whole = bind_array(bytes, 16, 0, Some(16 * 1000));
        assert_eq!(
            (whole.binding, whole.parts.len()),
            (ArrayBinding::Storage, 1)
        );
    }

    #[test]
    fn empty_arrays_are_bound_as_one_zeroed_element() {
        let uniform = bind_array(&[], 48, 1 << 16, None);
        assert_eq!(uniform.binding, ArrayBinding::Uniform(1));
        assert_eq!(uniform.parts, vec![vec![0u8; 48]]);
        let storage = bind_array(&[], 48, 0, None);
        assert_eq!(storage.binding, ArrayBinding::Storage);
        assert_eq!(storage.parts, vec![vec![0u8; 48]]);
    }

    #[test]
    fn tiles_cover_every_pixel_of_the_crop_once_in_few_enough_blocks() {
        let (w, h) = (600, 300);
        let crop = Crop {
            x0: 37,
            y0: 5,
            x1: 600,
            y1: 299,
        };
        for crop in [Crop::whole(w, h), crop] {
            let mut seen = vec![0u32; (w * h) as usize];
            for t in tiles(&crop) {
                assert!(t.size[0].div_ceil(BLOCK) * t.size[1].div_ceil(BLOCK) <= BLOCKS_PER_TILE);
                for y in t.origin[1]..t.origin[1] + t.size[1] {
                    for x in t.origin[0]..t.origin[0] + t.size[0] {
                        seen[(y * w + x) as usize] += 1;
                    }
                }
            }
            for y in 0..h {
                for x in 0..w {
                    let inside = (crop.x0..crop.x1).contains(&x) && (crop.y0..crop.y1).contains(&y);
                    assert_eq!(seen[(y * w + x) as usize], inside as u32, "({x}, {y})");
                }
            }
        }
    }

    #[test]
    fn the_plan_follows_the_scene_and_the_adapter() {
        let scene = showcase();
        let options = RenderOptions::default();
        let plan = Plan::new(&scene, &options, &facts(wgpu::Limits::default(), true)).unwrap();
        assert_eq!(plan.batching, Batching::Lavapipe);
        assert!(plan.config.count_loops);
        assert!(plan.config.subgroups);
        assert!(plan.config.fixed_counts.is_some());
        assert_eq!(plan.tiles.len(), 5 * 3);
        let recent = Plan::new(&scene, &options, &facts(wgpu::Limits::default(), false)).unwrap();
        assert_eq!(recent.batching, Batching::Cpu);
        // A CPU-based adapter traces a sample per invocation, with slots for several a pixel; not
        // at one sample, nor elsewhere.
        assert!(recent.per_sample() && !plan.per_sample());
        assert_eq!(
            recent.accum_bytes(),
            SAMPLE_SLOTS_PER_PIXEL as u64 * plan.accum_bytes()
        );
        let mut one = scene.clone();
        one.render.samples = 1;
        let one = Plan::new(&one, &options, &facts(wgpu::Limits::default(), false)).unwrap();
        assert!(!one.per_sample());
        let hardware = AdapterFacts {
            cpu_based: false,
            ..facts(wgpu::Limits::default(), false)
        };
        let real = Plan::new(&scene, &options, &hardware).unwrap();
        assert_eq!(real.batching, Batching::Timed);
        assert!(!real.per_sample());
        // No loop budget: the kernel counts no iterations.
        assert!(!real.config.count_loops);
        let generic = RenderOptions {
            specialize: false,
            subgroups: false,
            ..Default::default()
        };
        let plan = Plan::new(&scene, &generic, &facts(wgpu::Limits::default(), true)).unwrap();
        // Every path but ray queries, which the adapter has not.
        assert_eq!(
            plan.config.features,
            KernelFeatures {
                ray_query: false,
                ..KernelFeatures::ALL
            }
        );
        assert!(!plan.config.subgroups && plan.config.fixed_counts.is_none());
        // The adaptive sampler: its first pass covers a two-pixel halo, in tiles of their own
        // with counter slots of their own, and its second a one-pixel halo.
        let mut adaptive = scene.clone();
        adaptive.render.sampler = SamplerKind::Adaptive;
        adaptive.render.samples = 16;
        let crop = Crop {
            x0: 10,
            y0: 20,
            x1: 300,
            y1: 40,
        };
        let cropped = RenderOptions {
            crop: Some(crop),
            ..options.clone()
        };
        let a = Plan::new(&adaptive, &cropped, &facts(wgpu::Limits::default(), true)).unwrap();
        assert_eq!(a.config.sampler, SamplerKind::Adaptive);
        let (w, h) = (scene.render.width, scene.render.height);
        assert_eq!(a.halo, crop.grown(2, w, h));
        assert_eq!(a.inner, crop.grown(1, w, h));
        assert_eq!(a.halo_tiles, tiles(&a.halo));
        assert_eq!(a.levels, [1, 4, 16]);
        assert_eq!(a.counter_bytes(), counter_bytes(3 * a.halo_tiles.len()));
        // At 64 samples, passes to 4, 16 and 64, each with the halo's number of slots.
        adaptive.render.samples = 64;
        let a = Plan::new(&adaptive, &cropped, &facts(wgpu::Limits::default(), true)).unwrap();
        assert_eq!(a.levels, [1, 4, 16, 64]);
        let h = a.halo_tiles.len();
        assert_eq!(a.counter_bytes(), counter_bytes(4 * h));
        let slots: Vec<usize> = (1..4)
            .flat_map(|pass| (0..h).map(move |i| (pass, i)))
            .map(|(pass, i)| a.refine_slot(pass, i))
            .chain(0..h)
            .collect();
        let mut sorted = slots.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, (0..4 * h).collect::<Vec<_>>(), "each slot once");
        assert_eq!(
            a.accum_bytes(),
            SAMPLE_SLOTS_PER_PIXEL as u64 * plan.accum_bytes()
        );
    }
}
