//! What a GPU render will do, decided once and without a device: the packed scene, how each
//! scene array is bound, the kernel configuration, the tiles and how their samples are batched.
//! Every choice here is a pure function of the scene, the options and the adapter's facts.

use super::accel;
use super::adapter::AdapterFacts;
use super::binding::{
    bind_arrays, binding_limit, check_limits, counter_bytes, BeyondAdapter, BoundArray,
};
use super::interface::{
    ACCUM_ELEMENT, FIXED_COUNTS_LIMIT, FIXED_COUNTS_TRIANGLE_LIMIT, SAMPLE_SLOTS_PER_PIXEL,
    SCENE_ARRAY_COUNT, TILE,
};
use super::kernel::{FixedCounts, KernelConfig, KernelFeatures};
use super::pack::{pack, PackedScene};
use crate::geometry::Crop;
use crate::options::RenderOptions;
use crate::scene::{SamplerKind, Scene, Traversal};
use anyhow::Result;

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
    /// (`batching::LavapipeBatches`).
    Lavapipe,
    /// A CPU-based adapter without the budget (lavapipe from Mesa 25): a tile of more than one
    /// sample a pixel (`Plan::per_sample`), and every refining pass, an invocation per pixel and
    /// sample, in as few dispatches as the accumulator allows; other tiles as `Timed`. A CPU
    /// has no watchdog, and one pixel's samples side by side in a SIMD group take more alike
    /// paths than neighbouring pixels do (docs/BENCHMARKS.md, "Adaptive sampling" and "A SIMD
    /// group to a pixel's samples").
    Cpu,
    /// Every other adapter: as many samples per dispatch as keep it near `DISPATCH_SECONDS`, by
    /// the time the last dispatch took (`batching::timed_batch`).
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
        let mut hardware = hardware_traversal(scene, adapter)?;
        // The kernel's own top-level BVH holds meshes too: with ray queries the analytic shapes
        // go through the per-kind loops.
        let mut tlas = uses_tlas(scene, adapter) && !hardware;
        // Asked of the allocator first, as the buffers they go into are (`upload`).
        let large = super::pack::LargeArrays::of(scene).bytes();
        if !crate::files::can_allocate(large) {
            return Err(crate::files::Unaffordable(format!(
                "the scene's meshes and textures need about {} packed for the GPU, which this \
                 machine cannot allocate",
                crate::files::gib(large)
            ))
            .into());
        }
        let mut packed = pack(scene, tlas);
        if hardware {
            // Packed in the scene's order, so a mesh's index names it.
            let mesh_name = |i: usize| format!("mesh {:?}", scene.meshes[i].name);
            let fits = accel::fits(&packed.arrays, &adapter.limits, &adapter.name, &mesh_name);
            if let Err(unfit) = fits {
                if r.traversal == Traversal::Hardware {
                    return Err(BeyondAdapter {
                        place: unfit.mesh.and_then(|i| scene.meshes[i].place),
                        ..BeyondAdapter::limit(unfit.message)
                    }
                    .into());
                }
                // `auto` takes the kernel's own walks where the ray queries cannot hold the scene.
                hardware = false;
                tlas = uses_tlas(scene, adapter);
                // Let go of the first packing before the second: the ask above was for one.
                drop(packed);
                packed = pack(scene, tlas);
            }
        }
        packed.check_f32_range().map_err(|message| BeyondAdapter {
            message,
            beyond_f32: true,
            place: None,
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
        TILE as u64 * TILE as u64 * ACCUM_ELEMENT * slots as u64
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

    /// Ray queries that cannot hold the scene: `auto` takes the kernel's walks, `hardware` is
    /// refused as beyond the adapter, naming the limit.
    #[test]
    fn ray_queries_the_adapter_cannot_hold_are_left_or_refused() {
        let mut scene = showcase();
        let options = RenderOptions::default();
        // The kernel's own tree for any number of instances, so that leaving the ray queries
        // must also re-pack the scene with it (the ray-query kernel has it not).
        let with = |limits: wgpu::Limits| AdapterFacts {
            ray_query: true,
            cpu_based: false,
            tlas_above: 0,
            ..facts(limits, false)
        };
        let roomy = wgpu::Limits {
            max_blas_primitive_count: 1 << 24,
            max_blas_geometry_count: 1 << 24,
            max_tlas_instance_count: 1 << 24,
            ..wgpu::Limits::default()
        };
        // Negative control: where they hold it, `auto` takes them.
        let plan = Plan::new(&scene, &options, &with(roomy.clone())).unwrap();
        assert!(plan.config.features.ray_query);
        let tight = wgpu::Limits {
            max_blas_primitive_count: 100,
            ..roomy.clone()
        };
        let plan = Plan::new(&scene, &options, &with(tight.clone())).unwrap();
        assert!(!plan.config.features.ray_query);
        // The same kernel as asked for the walks.
        let mut walks = scene.clone();
        walks.render.traversal = Traversal::Software;
        let walks = Plan::new(&walks, &options, &with(roomy.clone())).unwrap();
        assert!(walks.config.features.tlas);
        assert_eq!(plan.config.features, walks.config.features);
        assert_eq!(plan.packed.params.use_bvh, walks.packed.params.use_bvh);
        scene.render.traversal = Traversal::Hardware;
        let e = Plan::new(&scene, &options, &with(tight)).err().unwrap();
        let beyond = e
            .downcast_ref::<BeyondAdapter>()
            .expect("beyond the adapter");
        // The mesh is named as the scene names it: the showcase's only one beyond 100.
        assert_eq!(
            beyond.message,
            "mesh \"smooth_ball\" has 320 triangles, but test's ray queries take at most 100 in one BLAS",
        );
        // At its table in the scene file, `[meshes.smooth_ball]`.
        let table = std::fs::read_to_string("scenes/showcase.toml").unwrap();
        let line = table
            .lines()
            .position(|l| l == "[meshes.smooth_ball]")
            .unwrap()
            + 1;
        assert_eq!(beyond.place, Some((line, 9)));
        let file = std::path::Path::new("showcase.toml");
        assert_eq!(
            beyond.in_file(file, "--backend cpu"),
            format!("showcase.toml:{line}:9: {}", beyond.message)
        );
        // A limit of no one place is said after the file's name alone.
        let whole = BeyondAdapter::limit("too many".to_string());
        assert_eq!(
            whole.in_file(file, "--backend cpu"),
            "showcase.toml: too many"
        );
        // Beyond f32, the CPU path renders it: said in the command's words.
        let f32 = BeyondAdapter {
            beyond_f32: true,
            ..BeyondAdapter::limit("too far".to_string())
        };
        assert_eq!(
            f32.in_file(file, "--backends cpu"),
            "showcase.toml: too far; use --backends cpu"
        );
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
