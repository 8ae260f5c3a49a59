//! The kernel interface, declared once: every binding, counter slot, id, flag bit and constant
//! that the host and the WGSL kernel share.
//!
//! The kernel's WGSL prelude (`prelude`), the bind-group layout (`layout_entries`) and the bind
//! group (`gpu::upload`) are generated from these declarations, and the host reads the counters
//! through `Counter`. `tests` asks naga for the bindings and constants that the composed kernel
//! really has and compares them with what is declared here; `layout.rs` does the same for the
//! shared structs.

use super::layout;
use crate::scene::{SamplerKind, ShapeKind};

/// How a binding is bound.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Space {
    Uniform,
    Storage {
        read_write: bool,
    },
    /// A top-level acceleration structure for ray queries.
    AccelerationStructure,
}

/// A binding of the kernel's one bind group: the WGSL variable, its number, space and type.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BindingDecl {
    pub name: String,
    pub binding: u32,
    pub space: Space,
    pub wgsl_type: String,
}

impl BindingDecl {
    fn wgsl(&self) -> String {
        let space = match self.space {
            Space::Uniform => "<uniform>",
            Space::Storage { read_write: false } => "<storage, read>",
            Space::Storage { read_write: true } => "<storage, read_write>",
            Space::AccelerationStructure => "",
        };
        format!(
            "@group(0) @binding({}) var{space} {}: {};\n",
            self.binding, self.name, self.wgsl_type
        )
    }

    pub fn layout_entry(&self) -> wgpu::BindGroupLayoutEntry {
        let buffer = |ty| wgpu::BindingType::Buffer {
            ty,
            has_dynamic_offset: false,
            min_binding_size: None,
        };
        wgpu::BindGroupLayoutEntry {
            binding: self.binding,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: match self.space {
                Space::Uniform => buffer(wgpu::BufferBindingType::Uniform),
                Space::Storage { read_write } => buffer(wgpu::BufferBindingType::Storage {
                    read_only: !read_write,
                }),
                Space::AccelerationStructure => wgpu::BindingType::AccelerationStructure {
                    vertex_return: false,
                },
            },
            count: None,
        }
    }
}

/// A scene array: what the host packs and the kernel reads, one element type on each side.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ArrayDecl {
    /// The WGSL variable (part 0) and the field of `SceneArrays`.
    pub name: &'static str,
    pub wgsl_type: &'static str,
    /// `size_of` the Rust element type: the stride the WGSL array must have.
    pub element_size: usize,
    /// For messages: what the array holds.
    pub what: &'static str,
    /// Arrays that grow with the triangle count may be bound in parts, and are then read through
    /// this function; the others are read directly by name.
    pub split_accessor: Option<&'static str>,
}

macro_rules! scene_arrays {
    ($( $(#[$doc:meta])* $field:ident: $rust:ty => $wgsl:literal, $what:literal, $split:expr; )*) => {
        /// The scene as the kernel reads it: one vector per entry of `SCENE_ARRAYS`, in its order.
        #[derive(Debug, Clone, Default)]
        pub struct SceneArrays {
            $( $(#[$doc])* pub $field: Vec<$rust>, )*
        }

        /// The scene arrays, bound at `array_binding(index)` in this order.
        pub const SCENE_ARRAYS: [ArrayDecl; SCENE_ARRAY_COUNT] = [
            $( ArrayDecl {
                name: stringify!($field),
                wgsl_type: $wgsl,
                element_size: std::mem::size_of::<$rust>(),
                what: $what,
                split_accessor: $split,
            }, )*
        ];

        impl SceneArrays {
            /// Each array's bytes, in the order of `SCENE_ARRAYS`.
            pub fn bytes(&self) -> [&[u8]; SCENE_ARRAY_COUNT] {
                [ $( bytemuck::cast_slice(&self.$field), )* ]
            }
        }
    };
}

pub const SCENE_ARRAY_COUNT: usize = 8;

scene_arrays! {
    /// Sorted by shape kind, or in the top-level BVH's leaf order (`gpu::plan`).
    instances: layout::Instance => "Instance", "instances", None;
    /// Mesh vertices, vertex normals, texture coordinates and BVH nodes (the top level's too),
    /// one vec4 each.
    geometry: [f32; 4] => "vec4<f32>", "geometry (vertices, normals, uvs, BVH nodes)", Some("geometry_at");
    meshes: layout::Mesh => "Mesh", "meshes", None;
    /// Vertex indices into `geometry` (xyz).
    triangles: [u32; 4] => "vec4<u32>", "triangles", Some("triangle_at");
    materials: layout::Material => "Material", "materials", None;
    lights: layout::Light => "Light", "lights", None;
    textures: layout::Texture => "Texture", "textures", None;
    /// Every image's texels, linear RGB, one after another.
    texels: [f32; 4] => "vec4<f32>", "texture texels", Some("texel_at");
}

/// Most parts of one split array (each part takes one storage binding).
pub const MAX_PARTS: u32 = 15;

/// The uniform block: camera, settings, and the dispatch's tile and samples.
pub const PARAMS_BINDING: u32 = 0;

/// Part 0 of scene array `index` (the whole array, unless it is split).
pub const fn array_binding(index: usize) -> u32 {
    1 + index as u32
}

/// The sums of the samples traced so far, per pixel of the tile being rendered.
pub const ACCUM_BINDING: u32 = array_binding(SCENE_ARRAY_COUNT);
/// Bytes of one accumulator element, a `vec4<f32>` (checked against the kernel's stride).
pub const ACCUM_ELEMENT: u64 = 16;
/// The ray counters, `COUNTER_WORDS` per workgroup of a tile.
pub const COUNTERS_BINDING: u32 = ACCUM_BINDING + 1;
/// The mesh instances' top-level acceleration structure, in kernels that trace meshes with ray
/// queries (`KernelFeatures::ray_query`).
pub const MESH_TLAS_BINDING: u32 = COUNTERS_BINDING + 1;

/// Part `part` ≥ 1 of scene array `index`: each array has its own range of 16 numbers above
/// the fixed bindings.
pub const fn part_binding(index: usize, part: u32) -> u32 {
    16 * (index as u32 + 1) + part
}

const _: () = assert!(MAX_PARTS < 16 && MESH_TLAS_BINDING < part_binding(0, 1));

/// How a kernel binds one scene array.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ArrayBinding {
    /// A uniform array of this many elements (lavapipe loads them far faster than storage).
    Uniform(u32),
    /// One storage array.
    Storage,
    /// Storage arrays of `chunk` elements each (the last may hold fewer), for an array larger
    /// than the adapter's largest storage binding.
    Split { chunk: u32, parts: u32 },
}

/// Every binding of a kernel whose scene arrays are bound as `arrays` says; `ray_query`: with
/// the mesh instances' acceleration structure.
pub fn bindings(arrays: &[ArrayBinding; SCENE_ARRAY_COUNT], ray_query: bool) -> Vec<BindingDecl> {
    let decl = |name: &str, binding, space, ty: &str| BindingDecl {
        name: name.to_string(),
        binding,
        space,
        wgsl_type: ty.to_string(),
    };
    let read = Space::Storage { read_write: false };
    let mut out = vec![decl("params", PARAMS_BINDING, Space::Uniform, "Params")];
    for (i, (a, how)) in SCENE_ARRAYS.iter().zip(arrays).enumerate() {
        let storage = format!("array<{}>", a.wgsl_type);
        match *how {
            ArrayBinding::Uniform(n) => out.push(decl(
                a.name,
                array_binding(i),
                Space::Uniform,
                &format!("array<{}, {n}>", a.wgsl_type),
            )),
            ArrayBinding::Storage => out.push(decl(a.name, array_binding(i), read, &storage)),
            ArrayBinding::Split { parts, .. } => {
                out.push(decl(a.name, array_binding(i), read, &storage));
                for p in 1..parts {
                    let name = format!("{}_{p}", a.name);
                    out.push(decl(&name, part_binding(i, p), read, &storage));
                }
            }
        }
    }
    let rw = Space::Storage { read_write: true };
    out.push(decl("accum", ACCUM_BINDING, rw, "array<vec4<f32>>"));
    out.push(decl("counters", COUNTERS_BINDING, rw, "array<atomic<u32>>"));
    if ray_query {
        out.push(decl(
            "mesh_tlas",
            MESH_TLAS_BINDING,
            Space::AccelerationStructure,
            "acceleration_structure",
        ));
    }
    out
}

/// The bind-group layout of a kernel: one entry per binding, as `bindings` declares them.
pub fn layout_entries(
    arrays: &[ArrayBinding; SCENE_ARRAY_COUNT],
    ray_query: bool,
) -> Vec<wgpu::BindGroupLayoutEntry> {
    bindings(arrays, ray_query)
        .iter()
        .map(BindingDecl::layout_entry)
        .collect()
}

/// A workgroup's counters in `counters`: `COUNTER_WORDS` words from its slot's start.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Counter {
    /// Camera rays traced (samples whose ray stack emptied).
    Camera,
    Shadow,
    Secondary,
    /// Pixels that came near lavapipe's loop limit (`LOOP_GUARD`). This and the next stay 0
    /// where the kernel counts no loops (`KernelConfig::count_loops`).
    NearLoopLimit,
    /// The most loop iterations one sample took (an atomic maximum).
    MostIterations,
    /// How many times each ray count passed 2³², in its own word (`add_carried`): a block's
    /// count over a tile's samples can (256 pixels × up to 65,536 samples × the rays of each).
    /// An invocation's own count in one dispatch, and a subgroup's sum of them, stay 32-bit.
    CameraCarry,
    ShadowCarry,
    SecondaryCarry,
}

impl Counter {
    pub const ALL: [Counter; 8] = [
        Counter::Camera,
        Counter::Shadow,
        Counter::Secondary,
        Counter::NearLoopLimit,
        Counter::MostIterations,
        Counter::CameraCarry,
        Counter::ShadowCarry,
        Counter::SecondaryCarry,
    ];

    fn wgsl_name(self) -> &'static str {
        match self {
            Counter::Camera => "COUNTER_CAMERA",
            Counter::Shadow => "COUNTER_SHADOW",
            Counter::Secondary => "COUNTER_SECONDARY",
            Counter::NearLoopLimit => "COUNTER_NEAR_LOOP_LIMIT",
            Counter::MostIterations => "COUNTER_MOST_ITERATIONS",
            Counter::CameraCarry => "COUNTER_CAMERA_CARRY",
            Counter::ShadowCarry => "COUNTER_SHADOW_CARRY",
            Counter::SecondaryCarry => "COUNTER_SECONDARY_CARRY",
        }
    }

    /// This counter in one workgroup's slot of counter words.
    pub fn of(self, slot: &[u32]) -> u32 {
        slot[self as usize]
    }

    /// A ray count with its carries, in one workgroup's slot.
    pub fn wide(self, slot: &[u32]) -> u64 {
        let carry = match self {
            Counter::Camera => Counter::CameraCarry,
            Counter::Shadow => Counter::ShadowCarry,
            Counter::Secondary => Counter::SecondaryCarry,
            _ => return self.of(slot) as u64,
        };
        (carry.of(slot) as u64) << 32 | self.of(slot) as u64
    }
}

pub const COUNTER_WORDS: usize = Counter::ALL.len();
// A counter added fails to compile in `wgsl_name`; it must also be in `ALL`, which gives its
// word and its `COUNTER_*`.
const _: () = assert!(COUNTER_WORDS == Counter::SecondaryCarry as usize + 1);
/// Bytes of one tile's counters: a slot per workgroup (refining passes wrap theirs around).
pub const TILE_COUNTER_BYTES: u64 = (BLOCKS_PER_TILE as usize * COUNTER_WORDS * 4) as u64;

/// Pixels per side of a workgroup. Large, since lavapipe pays a fixed cost per workgroup.
pub const BLOCK: u32 = 16;
// render.wgsl lays a block's pixels out as 8 × 4 groups of 2 × 4 lanes: 16 a side.
const _: () = assert!(
    BLOCK == 16,
    "render.wgsl's block layout covers 16 × 16 pixels"
);
/// Invocations per workgroup of the probes (shaders/probe.wgsl), one a case.
pub const PROBE_GROUP: u32 = 64;
/// Tiles of at most TILE×TILE pixels.
pub const TILE: u32 = 256;
/// Workgroups of a full tile.
pub const BLOCKS_PER_TILE: u32 = (TILE / BLOCK) * (TILE / BLOCK);
/// The accumulator's slots per tile pixel in passes of an invocation per pixel and sample (the
/// adaptive sampler's refining passes, and every tile on CPU-based adapters). A dispatch fills
/// them with entries (at most a tile's pixels) × samples, so it has at most this many
/// workgroups per block of a tile; more slots, more samples of a pixel side by side in a SIMD
/// group.
pub const SAMPLE_SLOTS_PER_PIXEL: u32 = 8;
/// A prime above the most workgroups a dispatch has, so that the scatter of workgroups over a
/// dispatch (each lavapipe thread takes a contiguous run of them) is a permutation.
pub const BLOCK_SCATTER: u32 = 2053;
const _: () = assert!(SAMPLE_SLOTS_PER_PIXEL * BLOCKS_PER_TILE < BLOCK_SCATTER);

/// Loop iterations past which a pixel may have been cut short by lavapipe's limit of 65535,
/// with a margin for loops that the kernel does not count (those the compiler unrolls).
pub const LOOP_GUARD: u32 = 60_000;

/// Scenes with at most this many instances and lights get compile-time counts (`FixedCounts`).
/// Their mesh walks keep an instance and a node's triangle count in one word: the instance in
/// the low `OWNER_BITS`.
pub const FIXED_COUNTS_LIMIT: u32 = 32;
pub const OWNER_BITS: u32 = 5;
/// And none of their meshes may reach this many triangles (the count's share of that word).
pub const FIXED_COUNTS_TRIANGLE_LIMIT: u32 = 1 << (32 - OWNER_BITS);
const _: () = assert!(FIXED_COUNTS_LIMIT <= 1 << OWNER_BITS);
// intersect_meshes keeps a bit per instance in one u32 (mesh_walks.wgsl, `earlier`).
const _: () = assert!(FIXED_COUNTS_LIMIT <= 32);

/// Bits of `Params::use_bvh`.
pub const USE_MESH_BVH: u32 = 1;
pub const USE_TLAS: u32 = 2;

/// `Light::falloff`.
pub const FALLOFF_NONE: u32 = 0;
pub const FALLOFF_INVERSE_SQUARE: u32 = 1;

/// `Texture::kind`.
pub const TEXTURE_CHECKER: u32 = 0;
pub const TEXTURE_IMAGE: u32 = 1;
/// `Texture::mapping`.
pub const MAPPING_PLANAR: u32 = 0;
pub const MAPPING_SPHERICAL: u32 = 1;
pub const MAPPING_UV: u32 = 2;
/// The largest magnitude the kernel is given: its square stays inside f32's range (3.4e38).
pub const F32_SAFE: f32 = 1e18;

/// Bits of `Texture::sampling`.
pub const SAMPLING_BILINEAR: u32 = 1;
pub const SAMPLING_CLAMP: u32 = 2;

/// A constant of the prelude.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value {
    U32(u32),
    F32(f32),
}

impl Value {
    fn wgsl(self) -> String {
        match self {
            Value::U32(v) => format!("u32 = {v}u"),
            // Rust's shortest round-trip form, read back as f32 by the `f` suffix: the same bits.
            Value::F32(v) => format!("f32 = {v:?}f"),
        }
    }
}

/// Every constant that both sides use, under its WGSL name.
pub fn constants() -> Vec<(String, Value)> {
    use Value::{F32, U32};
    let mut out: Vec<(String, Value)> = [
        ("BLOCK", U32(BLOCK)),
        ("BLOCKS_PER_TILE", U32(BLOCKS_PER_TILE)),
        ("BLOCK_SCATTER", U32(BLOCK_SCATTER)),
        ("PROBE_GROUP", U32(PROBE_GROUP)),
        ("LOOP_GUARD", U32(LOOP_GUARD)),
        ("BVH_STACK_SIZE", U32(crate::bvh::STACK_SIZE as u32)),
        ("OWNER_BITS", U32(OWNER_BITS)),
        ("USE_MESH_BVH", U32(USE_MESH_BVH)),
        ("USE_TLAS", U32(USE_TLAS)),
        ("FALLOFF_NONE", U32(FALLOFF_NONE)),
        ("FALLOFF_INVERSE_SQUARE", U32(FALLOFF_INVERSE_SQUARE)),
        ("OFFSET_ORIGIN", F32(crate::cpu::offset::ORIGIN)),
        (
            "FAR_FACTOR",
            F32(crate::cpu::traverse::far_factor(f32::EPSILON as f64) as f32),
        ),
        ("OFFSET_FLOAT_SCALE", F32(crate::cpu::offset::FLOAT_SCALE)),
        ("OFFSET_INT_SCALE", F32(crate::cpu::offset::INT_SCALE)),
        ("OFFSET_MIN_ULPS", U32(crate::cpu::offset::MIN_ULPS)),
        ("OFFSET_TERMS_RATIO", F32(crate::cpu::offset::TERMS_RATIO)),
        ("F32_EPSILON", F32(f32::EPSILON)),
        (
            "PLANE_FRAME_FLOOR",
            F32(crate::cpu::surface::PLANE_FRAME_FLOOR as f32),
        ),
        ("F32_MIN_NORMAL", F32(f32::MIN_POSITIVE)),
        ("COUNTER_WORDS", U32(COUNTER_WORDS as u32)),
        ("TEXTURE_CHECKER", U32(TEXTURE_CHECKER)),
        ("TEXTURE_IMAGE", U32(TEXTURE_IMAGE)),
        ("MAPPING_PLANAR", U32(MAPPING_PLANAR)),
        ("MAPPING_SPHERICAL", U32(MAPPING_SPHERICAL)),
        ("MAPPING_UV", U32(MAPPING_UV)),
        ("SAMPLING_BILINEAR", U32(SAMPLING_BILINEAR)),
        ("SAMPLING_CLAMP", U32(SAMPLING_CLAMP)),
        (
            "CHECKER_NUDGE",
            F32(crate::cpu::texture::CHECKER_NUDGE as f32),
        ),
    ]
    .map(|(name, v)| (name.to_string(), v))
    .into();
    for c in Counter::ALL {
        out.push((c.wgsl_name().to_string(), U32(c as u32)));
    }
    for k in ShapeKind::ALL {
        out.push((format!("KIND_{}", k.name().to_uppercase()), U32(k as u32)));
    }
    // `SAMPLER` picks one of them at compile time.
    for s in SamplerKind::ALL {
        out.push((
            format!("SAMPLER_{}", s.name().to_uppercase()),
            U32(s as u32),
        ));
    }
    out
}

/// The shared part of every kernel's prelude: the constants and the bindings, with the
/// functions that read split arrays.
pub fn prelude(arrays: &[ArrayBinding; SCENE_ARRAY_COUNT], ray_query: bool) -> String {
    let mut s = String::new();
    for (name, value) in constants() {
        s += &format!("const {name}: {};\n", value.wgsl());
    }
    for b in bindings(arrays, ray_query) {
        s += &b.wgsl();
    }
    for (a, how) in SCENE_ARRAYS.iter().zip(arrays) {
        if let Some(accessor) = a.split_accessor {
            s += &split_accessor(a, accessor, *how);
        }
    }
    s
}

/// The function the kernel reads a splittable array through. lavapipe runs both sides of every
/// branch, so an unsplit array is read directly.
fn split_accessor(a: &ArrayDecl, accessor: &str, how: ArrayBinding) -> String {
    let (array, ty) = (a.name, a.wgsl_type);
    let ArrayBinding::Split { chunk, parts } = how else {
        return format!("fn {accessor}(i: u32) -> {ty} {{\n    return {array}[i];\n}}\n");
    };
    let mut s = format!(
        "fn {accessor}(i: u32) -> {ty} {{\n    let part = i / {chunk}u;\n    let j = i - part * {chunk}u;\n"
    );
    for part in 1..parts {
        s += &format!("    if part == {part}u {{\n        return {array}_{part}[j];\n    }}\n");
    }
    s + &format!("    return {array}[j];\n}}\n")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gpu::kernel::{parse_module, source, KernelConfig};

    /// The bindings of a composed kernel as naga reads them.
    fn naga_bindings(module: &naga::Module) -> Vec<BindingDecl> {
        let mut out: Vec<BindingDecl> = module
            .global_variables
            .iter()
            .filter_map(|(_, v)| {
                let b = v.binding.as_ref()?;
                assert_eq!(b.group, 0, "{:?} is outside group 0", v.name);
                let space = match v.space {
                    naga::AddressSpace::Uniform => Space::Uniform,
                    naga::AddressSpace::Storage { access } => Space::Storage {
                        read_write: access.contains(naga::StorageAccess::STORE),
                    },
                    naga::AddressSpace::Handle => Space::AccelerationStructure,
                    other => panic!("{:?}: unexpected space {other:?}", v.name),
                };
                Some(BindingDecl {
                    name: v.name.clone().unwrap_or_default(),
                    binding: b.binding,
                    space,
                    wgsl_type: type_name(module, v.ty),
                })
            })
            .collect();
        out.sort_by_key(|b| b.binding);
        out
    }

    /// A WGSL spelling of a naga type, for the types that bindings use.
    fn type_name(module: &naga::Module, ty: naga::Handle<naga::Type>) -> String {
        let t = &module.types[ty];
        if let Some(name) = &t.name {
            return name.clone();
        }
        match &t.inner {
            naga::TypeInner::Scalar(s) => scalar(*s),
            naga::TypeInner::Atomic(s) => format!("atomic<{}>", scalar(*s)),
            naga::TypeInner::AccelerationStructure { .. } => "acceleration_structure".into(),
            naga::TypeInner::Vector { size, scalar: s } => {
                format!("vec{}<{}>", *size as u32, scalar(*s))
            }
            naga::TypeInner::Array { base, size, .. } => match size {
                naga::ArraySize::Constant(n) => format!("array<{}, {n}>", type_name(module, *base)),
                _ => format!("array<{}>", type_name(module, *base)),
            },
            other => panic!("no name for {other:?}"),
        }
    }

    fn scalar(s: naga::Scalar) -> String {
        match (s.kind, s.width) {
            (naga::ScalarKind::Float, 4) => "f32".into(),
            (naga::ScalarKind::Uint, 4) => "u32".into(),
            (naga::ScalarKind::Sint, 4) => "i32".into(),
            other => panic!("unexpected scalar {other:?}"),
        }
    }

    fn configs() -> Vec<KernelConfig> {
        let generic = KernelConfig::generic(3, SamplerKind::Stratified);
        let mut uniform = generic;
        uniform.arrays = [ArrayBinding::Uniform(8); SCENE_ARRAY_COUNT];
        let mut split = generic;
        split.arrays[1] = ArrayBinding::Split {
            chunk: 100,
            parts: 3,
        };
        split.arrays[3] = ArrayBinding::Split {
            chunk: 7,
            parts: 15,
        };
        let mut hardware = generic;
        hardware.features.ray_query = true;
        vec![generic, uniform, split, hardware]
    }

    #[test]
    fn the_composed_kernel_has_exactly_the_declared_bindings() {
        for config in configs() {
            let module = parse_module(&source(&config)).unwrap();
            let mut want = bindings(&config.arrays, config.features.ray_query);
            want.sort_by_key(|b| b.binding);
            assert_eq!(naga_bindings(&module), want, "{:?}", config.arrays);
        }
    }

    #[test]
    fn scene_array_strides_are_the_rust_element_sizes() {
        let config = configs()[0];
        let module = parse_module(&source(&config)).unwrap();
        let mut layouter = naga::proc::Layouter::default();
        layouter.update(module.to_ctx()).unwrap();
        let accum = ("accum", ACCUM_ELEMENT as usize);
        for (name, element_size) in SCENE_ARRAYS
            .iter()
            .map(|a| (a.name, a.element_size))
            .chain([accum])
        {
            let (_, var) = module
                .global_variables
                .iter()
                .find(|(_, v)| v.name.as_deref() == Some(name))
                .unwrap_or_else(|| panic!("{name} is not bound"));
            let naga::TypeInner::Array { stride, base, .. } = module.types[var.ty].inner else {
                panic!("{name} is not an array");
            };
            assert_eq!(stride as usize, element_size, "stride of {name}");
            assert_eq!(layouter[base].size as usize, element_size, "size of {name}");
        }
    }

    #[test]
    fn the_composed_kernel_has_the_declared_constants() {
        let module = parse_module(&source(&configs()[0])).unwrap();
        for (name, value) in constants() {
            let (_, c) = module
                .constants
                .iter()
                .find(|(_, c)| c.name.as_deref() == Some(name.as_str()))
                .unwrap_or_else(|| panic!("{name} is not in the kernel"));
            let got = match module.global_expressions[c.init] {
                naga::Expression::Literal(naga::Literal::U32(v)) => Value::U32(v),
                naga::Expression::Literal(naga::Literal::F32(v)) => Value::F32(v),
                ref e => panic!("{name} is {e:?}"),
            };
            match (got, value) {
                (Value::F32(a), Value::F32(b)) => assert_eq!(a.to_bits(), b.to_bits(), "{name}"),
                _ => assert_eq!(got, value, "{name}"),
            }
        }
    }

    #[test]
    fn negative_control_a_binding_declared_by_hand_is_caught() {
        let config = configs()[0];
        let text =
            source(&config) + "@group(0) @binding(40) var<storage, read> stray: array<u32>;\n";
        let module = parse_module(&text).unwrap();
        assert_ne!(naga_bindings(&module), {
            let mut want = bindings(&config.arrays, false);
            want.sort_by_key(|b| b.binding);
            want
        });
    }

    #[test]
    fn every_counter_has_its_own_word() {
        let words: Vec<u32> = (0..COUNTER_WORDS as u32).collect();
        for (i, c) in Counter::ALL.iter().enumerate() {
            assert_eq!(c.of(&words), i as u32);
        }
    }

    /// Whether `(w * scatter) % n` for w in 0..n visits every workgroup of every dispatch size.
    fn scatters_every_dispatch(scatter: u32) -> bool {
        (1..=SAMPLE_SLOTS_PER_PIXEL * BLOCKS_PER_TILE).all(|n| {
            let mut seen = vec![false; n as usize];
            (0..n).all(|w| !std::mem::replace(&mut seen[((w * scatter) % n) as usize], true))
        })
    }

    #[test]
    fn the_block_scatter_is_a_permutation_of_every_dispatch() {
        assert!(scatters_every_dispatch(BLOCK_SCATTER));
        // The control: a composite above the largest dispatch shares a factor with some size.
        assert!(!scatters_every_dispatch(BLOCK_SCATTER - 1));
    }
}
