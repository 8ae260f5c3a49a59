//! The WGSL kernel, composed from `shaders/` (WGSL has no includes) and checked with naga.

use crate::scene::SamplerKind;

/// In dependency order; the kernel reads top to bottom like the CPU path.
const PARTS: [(&str, &str); 8] = [
    ("layout.wgsl", include_str!("../../shaders/layout.wgsl")),
    ("sampler.wgsl", include_str!("../../shaders/sampler.wgsl")),
    ("camera.wgsl", include_str!("../../shaders/camera.wgsl")),
    ("offset.wgsl", include_str!("../../shaders/offset.wgsl")),
    (
        "intersect.wgsl",
        include_str!("../../shaders/intersect.wgsl"),
    ),
    ("shade.wgsl", include_str!("../../shaders/shade.wgsl")),
    ("trace.wgsl", include_str!("../../shaders/trace.wgsl")),
    ("render.wgsl", include_str!("../../shaders/render.wgsl")),
];

/// How invocations add their ray counts, placed before render.wgsl: summed over the subgroup
/// first where the adapter has subgroup operations, else one atomic each.
const COUNTERS: [(&str, &str); 2] = [
    ("counters.wgsl", include_str!("../../shaders/counters.wgsl")),
    (
        "counters_subgroup.wgsl",
        include_str!("../../shaders/counters_subgroup.wgsl"),
    ),
];

/// Entry points that expose single kernel functions to the tests.
const PROBE: &str = include_str!("../../shaders/probe.wgsl");

pub const ENTRY_POINT: &str = "render";

/// The scene arrays bound at 1..=6: name, element type, and a note for the reader.
pub const SCENE_ARRAYS: [(&str, &str); 6] = [
    ("instances", "Instance"),
    // Mesh vertices, vertex normals and BVH nodes, one vec4 each.
    ("geometry", "vec4<f32>"),
    ("meshes", "Mesh"),
    // Vertex indices into `geometry` (xyz).
    ("triangles", "vec4<u32>"),
    ("materials", "Material"),
    ("lights", "Light"),
];

/// The scene arrays that grow with the triangle count and so may be bound in parts: index into
/// `SCENE_ARRAYS`, and the function the kernel reads an element through.
pub const SPLIT_ARRAYS: [(usize, &str); 2] = [(1, "geometry_at"), (3, "triangle_at")];

/// Most parts of one split array (each part takes one storage binding).
pub const MAX_PARTS: u32 = 15;

/// A storage array bound as `parts` bindings of `chunk` elements each (the last may hold fewer):
/// so that an array larger than the adapter's largest storage binding still fits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Split {
    pub chunk: u32,
    pub parts: u32,
}

/// The binding of part `part` ≥ 1 of scene array `array` (part 0 keeps the array's own).
pub fn part_binding(array: usize, part: u32) -> u32 {
    16 * (array as u32 + 1) + part
}

/// The code paths a kernel contains: `HAS_*` constants that the driver folds away when false.
/// lavapipe runs both sides of every branch under a mask, so absent code must not be compiled in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct KernelFeatures {
    pub spheres: bool,
    pub boxes: bool,
    pub planes: bool,
    pub meshes: bool,
    /// The top-level BVH over instances.
    pub tlas: bool,
    /// Meshes may be searched triangle by triangle (`bvh = false`).
    pub brute_force: bool,
    pub smooth_normals: bool,
    pub highlights: bool,
    pub lights: bool,
    pub shadows: bool,
    pub reflection: bool,
    pub transmission: bool,
}

impl KernelFeatures {
    /// The generic kernel: every path compiled in (`--no-specialize`).
    pub const ALL: KernelFeatures = KernelFeatures {
        spheres: true,
        boxes: true,
        planes: true,
        meshes: true,
        tlas: true,
        brute_force: true,
        smooth_normals: true,
        highlights: true,
        lights: true,
        shadows: true,
        reflection: true,
        transmission: true,
    };

    /// `tlas`: whether the kernel goes through the top-level BVH, which is the GPU's own
    /// choice (`pack::uses_tlas`), not the CPU's `f.tlas`.
    pub fn of(f: &crate::scene::Features, tlas: bool) -> KernelFeatures {
        use crate::scene::ShapeKind;
        KernelFeatures {
            spheres: f.shapes.contains(&ShapeKind::Sphere),
            boxes: f.shapes.contains(&ShapeKind::Box),
            planes: f.shapes.contains(&ShapeKind::Plane),
            meshes: f.shapes.contains(&ShapeKind::Mesh),
            tlas,
            brute_force: !f.bvh,
            smooth_normals: f.smooth_normals,
            highlights: f.highlight,
            lights: f.lights > 0,
            shadows: f.shadows,
            reflection: f.reflection,
            transmission: f.transmission,
        }
    }

    fn constants(&self) -> String {
        [
            ("HAS_SPHERES", self.spheres),
            ("HAS_BOXES", self.boxes),
            ("HAS_PLANES", self.planes),
            ("HAS_MESHES", self.meshes),
            ("HAS_TLAS", self.tlas),
            ("BRUTE_FORCE", self.brute_force),
            ("SMOOTH_NORMALS", self.smooth_normals),
            ("HAS_HIGHLIGHTS", self.highlights),
            ("HAS_LIGHTS", self.lights),
            ("HAS_SHADOWS", self.shadows),
            ("HAS_REFLECTION", self.reflection),
            ("HAS_TRANSMISSION", self.transmission),
            ("HAS_SECONDARY", self.reflection || self.transmission),
        ]
        .iter()
        .map(|(name, on)| format!("const {name}: bool = {on};\n"))
        .collect()
    }
}

/// What varies between compiled kernels; each distinct value is one pipeline.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct KernelConfig {
    /// Entries of the ray stack: one more than the deepest secondary ray that can matter.
    pub stack_size: u32,
    /// For each of `SCENE_ARRAYS`: Some(n) binds it as a uniform array of n elements, None as storage.
    pub uniform_lengths: [Option<u32>; 6],
    /// For each of `SPLIT_ARRAYS`: Some when it is bound in parts.
    pub splits: [Option<Split>; 2],
    pub features: KernelFeatures,
    /// The sample pattern, fixed at compile time so that only its code is in the kernel.
    pub sampler: SamplerKind,
    /// For small scenes: the first instance of each kind, the instance count and the light
    /// count as constants (lavapipe then unrolls the loops over them).
    pub fixed_counts: Option<FixedCounts>,
    /// Ray counts summed over each subgroup before the atomics (needs `Features::SUBGROUP`).
    pub subgroups: bool,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct FixedCounts {
    pub kind_start: [u32; 4],
    pub instances: u32,
    pub lights: u32,
}

/// Scenes with at most this many instances and lights get `FixedCounts`. Their mesh walks keep
/// an instance and a node's triangle count in one word: `OWNER_BITS` in shaders/intersect.wgsl.
pub const FIXED_COUNTS_LIMIT: u32 = 32;
/// And none of their meshes may reach this many triangles (the count's share of that word).
pub const FIXED_COUNTS_TRIANGLE_LIMIT: u32 = 1 << 27;

impl KernelConfig {
    /// The generic kernel for `sampler`, with every array in storage.
    pub fn generic(stack_size: u32, sampler: SamplerKind) -> Self {
        KernelConfig {
            stack_size,
            uniform_lengths: [None; 6],
            splits: [None; 2],
            features: KernelFeatures::ALL,
            sampler,
            fixed_counts: None,
            subgroups: false,
        }
    }
}

pub fn source(config: &KernelConfig) -> String {
    let f = config.fixed_counts.unwrap_or(FixedCounts {
        kind_start: [0; 4],
        instances: 0,
        lights: 0,
    });
    let mut s = format!(
        "// traco kernel, composed by src/gpu/kernel.rs\nconst STACK_SIZE: u32 = {}u;\nconst SAMPLER: u32 = {}u;\n{}\
         const FIXED_COUNTS: bool = {};\nconst FIXED_KIND_START: vec4<u32> = vec4<u32>({}u, {}u, {}u, {}u);\n\
         const FIXED_INSTANCE_COUNT: u32 = {}u;\nconst FIXED_LIGHT_COUNT: u32 = {}u;\n",
        config.stack_size,
        config.sampler as u32,
        config.features.constants(),
        config.fixed_counts.is_some(),
        f.kind_start[0],
        f.kind_start[1],
        f.kind_start[2],
        f.kind_start[3],
        f.instances,
        f.lights
    );
    for (name, text) in PARTS {
        if name == "render.wgsl" {
            let (counters, text) = COUNTERS[config.subgroups as usize];
            s.push_str(&format!("\n// ---- {counters} ----\n{text}"));
        }
        s.push_str(&format!("\n// ---- {name} ----\n"));
        s.push_str(text);
        if name == "layout.wgsl" {
            for (i, ((array, ty), len)) in
                SCENE_ARRAYS.iter().zip(config.uniform_lengths).enumerate()
            {
                let binding = i + 1;
                s.push_str(&match len {
                    Some(n) => format!(
                        "@group(0) @binding({binding}) var<uniform> {array}: array<{ty}, {n}>;\n"
                    ),
                    None => format!(
                        "@group(0) @binding({binding}) var<storage, read> {array}: array<{ty}>;\n"
                    ),
                });
            }
            for ((index, accessor), split) in SPLIT_ARRAYS.iter().zip(config.splits) {
                s.push_str(&split_accessor(*index, accessor, split));
            }
        }
    }
    s
}

/// The function the kernel reads a split array through, and the bindings of its parts 1.. (lavapipe
/// runs every branch, so an unsplit array is read directly).
fn split_accessor(index: usize, accessor: &str, split: Option<Split>) -> String {
    let (array, ty) = SCENE_ARRAYS[index];
    let Some(Split { chunk, parts }) = split else {
        return format!("fn {accessor}(i: u32) -> {ty} {{\n    return {array}[i];\n}}\n");
    };
    let mut s = String::new();
    for part in 1..parts {
        let binding = part_binding(index, part);
        s.push_str(&format!(
            "@group(0) @binding({binding}) var<storage, read> {array}_{part}: array<{ty}>;\n"
        ));
    }
    s.push_str(&format!(
        "fn {accessor}(i: u32) -> {ty} {{\n    let part = i / {chunk}u;\n    let j = i - part * {chunk}u;\n"
    ));
    for part in 1..parts {
        s.push_str(&format!(
            "    if part == {part}u {{\n        return {array}_{part}[j];\n    }}\n"
        ));
    }
    s.push_str(&format!("    return {array}[j];\n}}\n"));
    s
}

pub fn probe_source(config: &KernelConfig) -> String {
    source(config) + "\n// ---- probe.wgsl ----\n" + PROBE
}

pub fn parse_module(source: &str) -> Result<naga::Module, String> {
    naga::front::wgsl::parse_str(source).map_err(|e| e.emit_to_string(source))
}

/// Parses and validates, as wgpu would, but without a device: a broken kernel is caught early and
/// reported with its WGSL line. `subgroups`: whether the device offers subgroup operations.
pub fn validate(source: &str, subgroups: bool) -> Result<(), String> {
    let module = parse_module(source)?;
    let (capabilities, operations) = if subgroups {
        (
            naga::valid::Capabilities::SUBGROUP,
            naga::valid::SubgroupOperationSet::ARITHMETIC,
        )
    } else {
        Default::default()
    };
    naga::valid::Validator::new(naga::valid::ValidationFlags::all(), capabilities)
        .subgroup_stages(naga::valid::ShaderStages::COMPUTE)
        .subgroup_operations(operations)
        .validate(&module)
        .map(|_| ())
        .map_err(|e| e.emit_to_string(source))
}

#[cfg(test)]
mod tests {
    use super::*;

    impl KernelConfig {
        fn generic_test(stack: u32) -> Self {
            KernelConfig::generic(stack, SamplerKind::Stratified)
        }
    }

    fn valid(config: &KernelConfig) -> Result<(), String> {
        validate(&source(config), config.subgroups)
    }

    #[test]
    fn every_stack_size_and_the_probe_validate() {
        for stack in [1, 2, 3, 6, 17, 65] {
            let config = KernelConfig::generic_test(stack);
            valid(&config).unwrap_or_else(|e| panic!("stack {stack}: {e}"));
            for i in 0..6 {
                let mut uniform = config;
                uniform.uniform_lengths[i] = Some(4);
                valid(&uniform).unwrap_or_else(|e| panic!("stack {stack}, uniform {i}: {e}"));
            }
            let all = KernelConfig {
                uniform_lengths: [Some(8); 6],
                ..config
            };
            valid(&all).unwrap_or_else(|e| panic!("stack {stack}, all uniform: {e}"));
            let fixed = KernelConfig {
                fixed_counts: Some(FixedCounts {
                    kind_start: [0, 2, 3, 3],
                    instances: 5,
                    lights: 2,
                }),
                ..all
            };
            valid(&fixed).unwrap_or_else(|e| panic!("stack {stack}, fixed counts: {e}"));
            let subgroups = KernelConfig {
                subgroups: true,
                ..fixed
            };
            valid(&subgroups).unwrap_or_else(|e| panic!("stack {stack}, subgroups: {e}"));
            assert!(
                validate(&source(&subgroups), false).is_err(),
                "the subgroup counters must need the subgroup capability"
            );
        }
        // Every feature switched off on its own, and all of them at once.
        for k in 0..=12 {
            let mut f = KernelFeatures::ALL;
            let flags = [
                &mut f.spheres,
                &mut f.boxes,
                &mut f.planes,
                &mut f.meshes,
                &mut f.tlas,
                &mut f.brute_force,
                &mut f.smooth_normals,
                &mut f.highlights,
                &mut f.lights,
                &mut f.shadows,
                &mut f.reflection,
                &mut f.transmission,
            ];
            for (i, flag) in flags.into_iter().enumerate() {
                if i == k || k == 12 {
                    *flag = false;
                }
            }
            let config = KernelConfig {
                features: f,
                ..KernelConfig::generic_test(3)
            };
            valid(&config).unwrap_or_else(|e| panic!("features {f:?}: {e}"));
        }
        for sampler in [
            SamplerKind::Uniform,
            SamplerKind::Stratified,
            SamplerKind::Grid,
        ] {
            validate(&probe_source(&KernelConfig::generic(1, sampler)), false).unwrap();
        }
    }

    #[test]
    fn the_bvh_stack_matches_the_cpu_one() {
        let wgsl = PARTS
            .iter()
            .find(|(n, _)| *n == "intersect.wgsl")
            .unwrap()
            .1;
        let want = format!("const BVH_STACK_SIZE: u32 = {}u;", crate::bvh::STACK_SIZE);
        assert!(wgsl.contains(&want), "intersect.wgsl must declare {want}");
    }

    #[test]
    fn a_mesh_stack_word_holds_every_fixed_instance_and_triangle_count() {
        let wgsl = PARTS
            .iter()
            .find(|(n, _)| *n == "intersect.wgsl")
            .unwrap()
            .1;
        let bits: u32 = wgsl
            .lines()
            .find_map(|l| l.strip_prefix("const OWNER_BITS: u32 = "))
            .and_then(|v| v.strip_suffix("u;"))
            .expect("intersect.wgsl declares OWNER_BITS")
            .parse()
            .unwrap();
        assert!(FIXED_COUNTS_LIMIT <= 1 << bits);
        assert_eq!(FIXED_COUNTS_TRIANGLE_LIMIT as u64, 1u64 << (32 - bits));
    }

    #[test]
    fn a_broken_kernel_is_rejected() {
        let broken = source(&KernelConfig::generic_test(2))
            .replace("fn trace_task(", "fn trace_task_renamed(");
        assert!(validate(&broken, false).is_err());
    }

    #[test]
    fn kernel_functions_appear_in_the_cpu_order() {
        // The WGSL and the CPU port declare the same steps in the same order (see each file's header).
        let pairs = [
            ("sampler.wgsl", include_str!("../cpu/sampler.rs")),
            ("camera.wgsl", include_str!("../cpu/camera.rs")),
            ("offset.wgsl", include_str!("../cpu/offset.rs")),
            ("intersect.wgsl", include_str!("../cpu/intersect.rs")),
            ("shade.wgsl", include_str!("../cpu/shade.rs")),
            ("trace.wgsl", include_str!("../cpu/trace.rs")),
        ];
        for (wgsl_name, rust) in pairs {
            let wgsl = PARTS.iter().find(|(n, _)| *n == wgsl_name).unwrap().1;
            let names = |text: &str, prefix: &str| -> Vec<String> {
                text.lines()
                    .filter_map(|l| l.trim_start().strip_prefix(prefix))
                    .filter_map(|l| l.split(['(', '<']).next())
                    .map(str::to_string)
                    .collect()
            };
            let rust_fns = names(rust, "pub fn ");
            let wgsl_fns: Vec<String> = names(wgsl, "fn ")
                .into_iter()
                .filter(|f| rust_fns.contains(f))
                .collect();
            let rust_shared: Vec<String> = rust_fns
                .iter()
                .filter(|f| wgsl_fns.contains(f))
                .cloned()
                .collect();
            assert!(
                !wgsl_fns.is_empty(),
                "{wgsl_name} shares no function with its CPU port"
            );
            assert_eq!(
                wgsl_fns, rust_shared,
                "order of the functions in {wgsl_name} and its CPU port"
            );
        }
    }
}
