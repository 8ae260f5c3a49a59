// The data the host packs (declared once in Rust: src/gpu/layout.rs; a test checks the two agree).

struct Params {
    origin: vec3<f32>,
    width: u32,
    forward: vec3<f32>,
    height: u32,
    right: vec3<f32>,
    samples: u32,
    up: vec3<f32>,
    max_depth: u32,
    background: vec3<f32>,
    shadows: u32,
    ambient_light: vec3<f32>,
    seed: u32,
    grid_side: u32,
    instance_count: u32,
    light_count: u32,
    block_count: u32,
    tile_origin: vec2<u32>,
    tile_size: vec2<u32>,
    sample_begin: u32,
    sample_end: u32,
    counter_slot: u32,
    blocks_x: u32,
    // First instance of each kind (sphere, box, plane, mesh); without the top-level BVH the
    // instances are sorted by kind.
    kind_start: vec4<u32>,
    min_weight: f32,
    // USE_MESH_BVH: traverse the mesh BVHs, else test every triangle (the brute-force baseline);
    // USE_TLAS: traverse the top-level BVH, else loop over the instances.
    use_bvh: u32,
    // The top-level BVH's nodes start at geometry[tlas_first_node] (as a mesh's do) and cover
    // instances from unbounded_count on; the unbounded ones come first.
    tlas_first_node: u32,
    unbounded_count: u32,
    // The adaptive sampler's refining passes: how many refined pixels the dispatch traces (the
    // compacted accumulator holds a slot per pixel and sample).
    entries: u32,
}

// Affine maps as three rows of (linear part | translation).
struct Instance {
    object_to_world: array<vec4<f32>, 3>,
    world_to_object: array<vec4<f32>, 3>,
    // The shape's parameters: sphere (center, radius) and zeros, box (min, max), plane (point,
    // normal), mesh: a copy of its BVH's root node (both halves as `geometry` holds them). Kept
    // here, so that the per-kind loops (unrolled, constant indices) load them without lavapipe's
    // lane-by-lane gather.
    shape: array<vec4<f32>, 2>,
    kind: u32,
    // Mesh: index into `meshes`.
    mesh: u32,
    material: u32,
    // The material's kt, which shadow rays need for every instance they cross.
    transmission: f32,
    // The instance's index in the scene's order (src/scene/tlas.rs), which exact ties in t go
    // by: without the top-level BVH the host sorts instances by kind.
    order: u32,
    pad0: u32,
    pad1: u32,
    pad2: u32,
}

// Triangles and BVH nodes of one mesh, shared by all its instances.
struct Mesh {
    first_triangle: u32,
    triangle_count: u32,
    // Node k is geometry[first_node + 2k] (min, start) and geometry[first_node + 2k + 1] (max, count),
    // start and count bit-cast into w.
    first_node: u32,
    // Vertex i's normal is geometry[i + normal_offset]; 0 when the mesh has no normals.
    normal_offset: u32,
    // Vertex i's texture coordinates are geometry[i + uv_offset].xy; 0 when it has none.
    uv_offset: u32,
    pad0: u32,
    pad1: u32,
    pad2: u32,
}

struct Material {
    color: vec3<f32>,
    ambient: f32,
    specular_color: vec3<f32>,
    specular: f32,
    diffuse: f32,
    shininess: f32,
    reflection: f32,
    transmission: f32,
    ior: f32,
    // 1 + the index into `textures` of the colour texture; 0: none.
    color_texture: u32,
    pad1: f32,
    pad2: f32,
}

struct Texture {
    // Object space to texture space (the inverse of the texture's transform).
    to_texture: array<vec4<f32>, 3>,
    // A checker's two colours.
    color0: vec3<f32>,
    // TEXTURE_CHECKER or TEXTURE_IMAGE.
    kind: u32,
    color1: vec3<f32>,
    // MAPPING_PLANAR, MAPPING_SPHERICAL or MAPPING_UV.
    mapping: u32,
    // An image's size and its first texel in `texels` (row 0 the top).
    width: u32,
    height: u32,
    first_texel: u32,
    // Bits: SAMPLING_BILINEAR (else nearest), SAMPLING_CLAMP (else repeat).
    sampling: u32,
}

struct Light {
    position: vec3<f32>,
    falloff: u32,
    emission: vec3<f32>,
    // In view units; 0 where the light reaches everywhere.
    range: f32,
}

// Instance and light counts: compile-time constants for small scenes (FIXED_COUNTS, prepended by
// the host), so that lavapipe unrolls the loops and loads with constant indices instead of
// gathering lane by lane; otherwise read from `params`.
fn kind_start() -> vec4<u32> {
    if FIXED_COUNTS {
        return FIXED_KIND_START;
    }
    return params.kind_start;
}

// Whether instance i comes before instance j in the scene's order, which exact ties in t go by.
fn earlier_in_scene(i: u32, j: u32) -> bool {
    return instances[i].order < instances[j].order;
}

fn instance_count() -> u32 {
    if FIXED_COUNTS {
        return FIXED_INSTANCE_COUNT;
    }
    return params.instance_count;
}

fn light_count() -> u32 {
    if FIXED_COUNTS {
        return FIXED_LIGHT_COUNT;
    }
    return params.light_count;
}

// The bindings (params, the scene arrays, accum and counters), the shape-kind ids (KIND_*),
// the flag bits and the shared constants are declared in src/gpu/interface.rs, which generates
// them into the kernel's prelude.

// `n` added to the 64-bit count in counters[word] and counters[carry]: the add that passes 2³²
// sees an old value above 2³² - 1 - n, and only it, however many invocations add at once.
fn add_carried(word: u32, carry: u32, n: u32) {
    if atomicAdd(&counters[word], n) > 0xffffffffu - n {
        atomicAdd(&counters[carry], 1u);
    }
}
