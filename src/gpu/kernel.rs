//! The WGSL kernel, composed from `shaders/` (WGSL has no includes) and checked with naga.

use super::interface::{self, ArrayBinding, SCENE_ARRAY_COUNT};
use crate::scene::SamplerKind;

/// Which kernels hold a module.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum When {
    Always,
    /// Kernels for adapters with (true) or without (false) subgroup operations.
    Subgroups(bool),
    /// Only the test kernels (`probe_source`).
    Probe,
    /// Kernels that trace meshes with ray queries (true) or not (`KernelFeatures::ray_query`).
    RayQuery(bool),
}

pub(super) struct Module {
    pub(super) name: &'static str,
    pub(super) text: &'static str,
    when: When,
}

macro_rules! module {
    ($name:literal, $when:expr) => {
        Module {
            name: $name,
            text: include_str!(concat!("../../shaders/", $name)),
            when: $when,
        }
    };
}

/// Every kernel is the generated prelude (`prelude`), then these modules in order, each where
/// its `when` holds: the kernel reads top to bottom like the CPU path.
pub(super) const MODULES: [Module; 18] = [
    module!("layout.wgsl", When::Always),
    module!("sampler.wgsl", When::Always),
    module!("camera.wgsl", When::Always),
    module!("offset.wgsl", When::Always),
    module!("shapes.wgsl", When::Always),
    module!("traverse.wgsl", When::Always),
    module!("mesh_walks.wgsl", When::Always),
    // Meshes through the adapter's ray queries, where the kernel has them.
    module!("ray_query.wgsl", When::RayQuery(true)),
    module!("no_ray_query.wgsl", When::RayQuery(false)),
    module!("shadows.wgsl", When::Always),
    module!("surface.wgsl", When::Always),
    module!("texture.wgsl", When::Always),
    module!("shade.wgsl", When::Always),
    module!("trace.wgsl", When::Always),
    // How invocations add their ray counts: summed over the subgroup first where the adapter
    // has subgroup operations, else one atomic each.
    module!("counters.wgsl", When::Subgroups(false)),
    module!("counters_subgroup.wgsl", When::Subgroups(true)),
    module!("render.wgsl", When::Always),
    // Entry points that expose single kernel functions to the tests.
    module!("probe.wgsl", When::Probe),
];

pub const ENTRY_POINT: &str = "render";

macro_rules! kernel_features {
    ($( $(#[$doc:meta])* $field:ident => $wgsl:literal, )*) => {
        /// The code paths a kernel contains: `HAS_*` constants that the driver folds away when
        /// false. lavapipe runs both sides of every branch under a mask, so absent code must not
        /// be compiled in.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        pub struct KernelFeatures {
            $( $(#[$doc])* pub $field: bool, )*
        }

        impl KernelFeatures {
            /// Every path compiled in; the generic kernel (`--no-specialize`) takes ray queries
            /// only where the plan traces with them.
            pub const ALL: KernelFeatures = KernelFeatures { $( $field: true, )* };

            /// The generic kernel's: every path but ray queries, which only adapters that
            /// have them take (`plan` adds them where it traces with them).
            pub const GENERIC: KernelFeatures = KernelFeatures { ray_query: false, ..Self::ALL };

            /// Each switch under its WGSL name.
            pub fn switches(&self) -> Vec<(&'static str, bool)> {
                vec![ $( ($wgsl, self.$field), )* ]
            }

            /// These features with the switch `name` off.
            #[cfg(test)]
            fn with_off(mut self, name: &str) -> KernelFeatures {
                $( if $wgsl == name { self.$field = false; } )*
                self
            }
        }
    };
}

kernel_features! {
    spheres => "HAS_SPHERES",
    boxes => "HAS_BOXES",
    planes => "HAS_PLANES",
    meshes => "HAS_MESHES",
    /// The top-level BVH over instances.
    tlas => "HAS_TLAS",
    /// Meshes may be searched triangle by triangle (`bvh = false`).
    brute_force => "BRUTE_FORCE",
    smooth_normals => "SMOOTH_NORMALS",
    highlights => "HAS_HIGHLIGHTS",
    lights => "HAS_LIGHTS",
    shadows => "HAS_SHADOWS",
    reflection => "HAS_REFLECTION",
    transmission => "HAS_TRANSMISSION",
    /// Materials with a colour texture.
    textures => "HAS_TEXTURES",
    /// Among them image textures (else checkers only).
    image_textures => "HAS_IMAGE_TEXTURES",
    /// Meshes traced through ray queries (`--traversal hardware`), not the kernel's BVH walks.
    ray_query => "HAS_RAY_QUERY",
}

impl KernelFeatures {
    /// `tlas`: whether the kernel goes through the top-level BVH, which is the GPU's own
    /// choice (`plan::uses_tlas`), not the CPU's `f.tlas`.
    pub fn of(f: &crate::scene::Features, tlas: bool, ray_query: bool) -> KernelFeatures {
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
            textures: f.textures,
            image_textures: f.image_textures,
            ray_query,
        }
    }

    fn constants(&self) -> String {
        let mut switches = self.switches();
        switches.push(("HAS_SECONDARY", self.reflection || self.transmission));
        switches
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
    /// How each of `interface::SCENE_ARRAYS` is bound.
    pub arrays: [ArrayBinding; SCENE_ARRAY_COUNT],
    pub features: KernelFeatures,
    /// The sample pattern, fixed at compile time so that only its code is in the kernel.
    pub sampler: SamplerKind,
    /// For small scenes: the first instance of each kind, the instance count and the light
    /// count as constants (lavapipe then unrolls the loops over them).
    pub fixed_counts: Option<FixedCounts>,
    /// Ray counts summed over each subgroup before the atomics (needs `Features::SUBGROUP`).
    pub subgroups: bool,
    /// The kernel counts its loop iterations (`COUNT_LOOPS`): only for an adapter with
    /// lavapipe's loop budget (`Batching::Lavapipe`), which its batches are sized from.
    pub count_loops: bool,
}

/// Compile-time counts, for scenes of at most `interface::FIXED_COUNTS_LIMIT` instances and lights.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct FixedCounts {
    pub kind_start: [u32; 4],
    pub instances: u32,
    pub lights: u32,
}

impl KernelConfig {
    /// The generic kernel for `sampler`, with every array in storage: the tests' and probes'
    /// (a render's generic kernel keeps its plan's bindings).
    #[cfg(any(test, feature = "probe"))]
    pub fn generic(stack_size: u32, sampler: SamplerKind) -> Self {
        KernelConfig {
            stack_size,
            arrays: [ArrayBinding::Storage; SCENE_ARRAY_COUNT],
            features: KernelFeatures::GENERIC,
            sampler,
            fixed_counts: None,
            subgroups: false,
            count_loops: true,
        }
    }

    /// What `source` makes of this configuration: its own constants, then the interface's.
    fn prelude(&self) -> String {
        let f = self.fixed_counts.unwrap_or_default();
        let k = f.kind_start;
        format!(
            "// traco kernel, composed by src/gpu/kernel.rs\n\
             const STACK_SIZE: u32 = {}u;\nconst SAMPLER: u32 = {}u;\n{}\
             const FIXED_COUNTS: bool = {};\nconst COUNT_LOOPS: bool = {};\n\
             const FIXED_KIND_START: vec4<u32> = vec4<u32>({}u, {}u, {}u, {}u);\n\
             const FIXED_INSTANCE_COUNT: u32 = {}u;\nconst FIXED_LIGHT_COUNT: u32 = {}u;\n{}",
            self.stack_size,
            self.sampler as u32,
            self.features.constants(),
            self.fixed_counts.is_some(),
            self.count_loops,
            k[0],
            k[1],
            k[2],
            k[3],
            f.instances,
            f.lights,
            interface::prelude(&self.arrays, self.features.ray_query),
        )
    }
}

/// The render kernel of a configuration.
pub fn source(config: &KernelConfig) -> String {
    compose(config, false)
}

/// The render kernel with the test entry points of probe.wgsl.
#[cfg(any(test, feature = "probe"))]
pub fn probe_source(config: &KernelConfig) -> String {
    compose(config, true)
}

fn compose(config: &KernelConfig, probe: bool) -> String {
    // An enable directive must come before any declaration.
    let mut s = if config.features.ray_query {
        "enable wgpu_ray_query;\n".to_string()
    } else {
        String::new()
    };
    s += &config.prelude();
    for m in &MODULES {
        let included = match m.when {
            When::Always => true,
            When::Subgroups(on) => on == config.subgroups,
            When::Probe => probe,
            When::RayQuery(on) => on == config.features.ray_query,
        };
        if included {
            s += &format!("\n// ---- {} ----\n{}", m.name, m.text);
        }
    }
    s
}

pub fn parse_module(source: &str) -> Result<naga::Module, String> {
    naga::front::wgsl::parse_str(source).map_err(|e| e.emit_to_string(source))
}

/// Parses and validates, as wgpu would, but without a device: a broken kernel is caught early and
/// reported with its WGSL line. `subgroups`, `ray_query`: whether the device offers subgroup
/// operations and ray queries.
pub fn validate(source: &str, subgroups: bool, ray_query: bool) -> Result<(), String> {
    let module = parse_module(source)?;
    let (mut capabilities, operations) = if subgroups {
        (
            naga::valid::Capabilities::SUBGROUP,
            naga::valid::SubgroupOperationSet::ARITHMETIC,
        )
    } else {
        Default::default()
    };
    if ray_query {
        capabilities |= naga::valid::Capabilities::RAY_QUERY;
    }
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

    fn valid(config: &KernelConfig) -> Result<(), String> {
        validate(&source(config), config.subgroups, config.features.ray_query)
    }

    #[test]
    fn every_stack_size_and_the_probe_validate() {
        for stack in [1, 2, 3, 6, 17, 65] {
            let config = KernelConfig::generic(stack, SamplerKind::Stratified);
            valid(&config).unwrap_or_else(|e| panic!("stack {stack}: {e}"));
            for i in 0..SCENE_ARRAY_COUNT {
                let mut uniform = config;
                uniform.arrays[i] = ArrayBinding::Uniform(4);
                valid(&uniform).unwrap_or_else(|e| panic!("stack {stack}, uniform {i}: {e}"));
            }
            let all = KernelConfig {
                arrays: [ArrayBinding::Uniform(8); SCENE_ARRAY_COUNT],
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
                validate(&source(&subgroups), false, false).is_err(),
                "the subgroup counters must need the subgroup capability"
            );
        }
        // Every feature switched off on its own, and all of them at once.
        let names: Vec<&str> = KernelFeatures::ALL.switches().iter().map(|s| s.0).collect();
        let mut none = KernelFeatures::ALL;
        for name in &names {
            let f = KernelFeatures::ALL.with_off(name);
            assert_ne!(f, KernelFeatures::ALL, "{name} switches nothing");
            let config = KernelConfig {
                features: f,
                ..KernelConfig::generic(3, SamplerKind::Stratified)
            };
            valid(&config).unwrap_or_else(|e| panic!("features {f:?}: {e}"));
            none = none.with_off(name);
        }
        assert!(none.switches().iter().all(|s| !s.1));
        let config = KernelConfig {
            features: none,
            ..KernelConfig::generic(3, SamplerKind::Stratified)
        };
        valid(&config).unwrap_or_else(|e| panic!("no features: {e}"));
        for sampler in SamplerKind::ALL {
            validate(
                &probe_source(&KernelConfig::generic(1, sampler)),
                false,
                false,
            )
            .unwrap();
        }
    }

    #[test]
    fn a_broken_kernel_is_rejected() {
        let broken = source(&KernelConfig::generic(2, SamplerKind::Stratified))
            .replace("fn trace_task(", "fn trace_task_renamed(");
        assert!(validate(&broken, false, false).is_err());
    }

    #[test]
    fn each_module_is_in_the_kernels_it_is_declared_for() {
        let plain = KernelConfig::generic(2, SamplerKind::Grid);
        let subgroups = KernelConfig {
            subgroups: true,
            ..plain
        };
        let has = |text: &str, name: &str| text.contains(&format!("// ---- {name} ----"));
        assert!(
            has(&source(&plain), "counters.wgsl")
                && !has(&source(&plain), "counters_subgroup.wgsl")
        );
        assert!(
            has(&source(&subgroups), "counters_subgroup.wgsl")
                && !has(&source(&subgroups), "counters.wgsl")
        );
        assert!(!has(&source(&plain), "probe.wgsl") && has(&probe_source(&plain), "probe.wgsl"));
    }
}
