// Closest hits: the loops over instances, the top-level BVH and each mesh's BVH: ported to the
// CPU as src/cpu/traverse.rs.

// FAR_FACTOR, 1 + 2γ(3) for f32 (Ize 2013), is declared in src/gpu/interface.rs: far slab
// distances grow by it so that round-off never loses a hit.

// lavapipe before Mesa 25 stops every loop of an invocation once they have run 65535 iterations
// together (its guard against endless shaders). There (COUNT_LOOPS) the kernel counts its own
// iterations, so that the host can size batches and tell when a pixel came near the limit and
// may be cut short; elsewhere the count is compiled out.
var<private> loop_iterations: u32;

fn count_loop() {
    if COUNT_LOOPS {
        loop_iterations += 1u;
    }
}

// BVH traversal stacks hold BVH_STACK_SIZE entries: src/bvh.rs STACK_SIZE, through the prelude.
// With FIXED_COUNTS every mesh instance's root may wait on it too (see intersect_meshes).
const MESH_STACK_SIZE: u32 = BVH_STACK_SIZE + FIXED_INSTANCE_COUNT;

var<private> bvh_stack: array<u32, MESH_STACK_SIZE>;
var<private> bvh_entry: array<f32, MESH_STACK_SIZE>;
var<private> bvh_sp: u32;

// The top-level BVH's, which waits while a leaf's mesh is traversed.
var<private> tlas_stack: array<u32, BVH_STACK_SIZE>;
var<private> tlas_entry: array<f32, BVH_STACK_SIZE>;
var<private> tlas_sp: u32;

struct HitRecord {
    t: f32,
    instance: u32,
    primitive: u32,
    b1: f32,
    b2: f32,
    hit: bool,
}

fn transform_point(m: array<vec4<f32>, 3>, p: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(dot(m[0].xyz, p) + m[0].w, dot(m[1].xyz, p) + m[1].w, dot(m[2].xyz, p) + m[2].w);
}

fn transform_vector(m: array<vec4<f32>, 3>, v: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(dot(m[0].xyz, v), dot(m[1].xyz, v), dot(m[2].xyz, v));
}

fn object_ray(i: u32, ray: Ray) -> Ray {
    let m = instances[i].world_to_object;
    return Ray(transform_point(m, ray.origin), transform_vector(m, ray.dir));
}

// Through the top-level BVH when the scene has one; else one loop per shape kind (the host
// sorts instances by kind), so that no lane ever branches on it.
fn closest_hit(ray: Ray, t_max: f32) -> HitRecord {
    var best = HitRecord(t_max, 0u, 0u, 0.0, 0.0, false);
    if uses_tlas() {
        for (var i = 0u; i < params.unbounded_count; i++) {
            count_loop();
            take_instance(&best, i, ray);
        }
        let entry = node_entry(load_node(params.tlas_first_node, 0u), ray.origin, ray.dir, t_max);
        if entry < 0.0 {
            return best;
        }
        tlas_stack[0] = 0u;
        tlas_entry[0] = entry;
        tlas_sp = 1u;
        while tlas_sp > 0u {
            count_loop();
            tlas_sp -= 1u;
            // A box entered at the best t may still hold a tie that the lower index wins.
            let limit = hit_limit(best);
            if tlas_entry[tlas_sp] >= limit {
                continue;
            }
            let node = load_node(params.tlas_first_node, tlas_stack[tlas_sp]);
            if node.count > 0u {
                for (var i = node.start; i < node.start + node.count; i++) {
                    count_loop();
                    take_instance(&best, i, ray);
                }
                continue;
            }
            let l = node.start;
            let r = node.start + 1u;
            let el = node_entry(load_node(params.tlas_first_node, l), ray.origin, ray.dir, limit);
            let er = node_entry(load_node(params.tlas_first_node, r), ray.origin, ray.dir, limit);
            if select(T_MAX, el, el >= 0.0) <= select(T_MAX, er, er >= 0.0) {
                tlas_push(r, er);
                tlas_push(l, el);
            } else {
                tlas_push(l, el);
                tlas_push(r, er);
            }
        }
        return best;
    }
    let k = kind_start();
    if HAS_SPHERES {
        for (var i = k.x; i < k.y; i++) {
            count_loop();
            let local = object_ray(i, ray);
            let g = instances[i].shape[0];
            take_nearest(&best, sphere_roots(local.origin, local.dir, g.xyz, g.w), i);
        }
    }
    if HAS_BOXES {
        for (var i = k.y; i < k.z; i++) {
            count_loop();
            let local = object_ray(i, ray);
            let g = instances[i].shape;
            take_nearest(&best, box_slab(local.origin, local.dir, g[0].xyz, g[1].xyz, 1.0), i);
        }
    }
    if HAS_PLANES {
        for (var i = k.z; i < k.w; i++) {
            count_loop();
            let local = object_ray(i, ray);
            let g = instances[i].shape;
            take_nearest(&best, plane_t(local.origin, local.dir, g[0].xyz, g[1].xyz), i);
        }
    }
    if HAS_RAY_QUERY {
        query_closest_mesh(&best, ray);
    } else if HAS_MESHES && FIXED_COUNTS {
        intersect_meshes(&best, ray);
    } else if HAS_MESHES {
        for (var i = k.w; i < instance_count(); i++) {
            count_loop();
            let hit = intersect_mesh(i, ray, loops_bound(best, i));
            if hit.hit {
                best = hit;
            }
        }
    }
    return best;
}

fn uses_tlas() -> bool {
    return HAS_TLAS && (params.use_bvh & USE_TLAS) != 0u;
}

// The smallest f32 above a positive t: `t' < next_up(t)` is `t' <= t`.
fn next_up(t: f32) -> f32 {
    return bitcast<f32>(bitcast<u32>(t) + 1u);
}

// What a box must be entered before to hold a hit that can still win (ties included).
fn hit_limit(best: HitRecord) -> f32 {
    return select(best.t, next_up(best.t), best.hit);
}

// hit_bound for the per-kind loops, whose instances are sorted by kind: by the scene's order.
fn loops_bound(best: HitRecord, i: u32) -> f32 {
    if best.hit && earlier_in_scene(i, best.instance) {
        return next_up(best.t);
    }
    return best.t;
}

fn tlas_push(node: u32, entry: f32) {
    if entry >= 0.0 && tlas_sp < BVH_STACK_SIZE {
        tlas_stack[tlas_sp] = node;
        tlas_entry[tlas_sp] = entry;
        tlas_sp += 1u;
    }
}

// The bound a hit on instance i must beat: ties in t go to the lower index, so that any
// traversal order finds the same hit as the loop over all instances.
fn hit_bound(best: HitRecord, i: u32) -> f32 {
    if best.hit && i < best.instance {
        return next_up(best.t);
    }
    return best.t;
}

fn take_instance(best: ptr<function, HitRecord>, i: u32, ray: Ray) {
    let h = intersect_instance(i, ray, hit_bound(*best, i));
    if h.hit {
        *best = h;
    }
}

// The nearest hit on instance i with t in (0, t_max), whatever its kind.
fn intersect_instance(i: u32, ray: Ray, t_max: f32) -> HitRecord {
    let kind = instances[i].kind;
    if HAS_MESHES && kind == KIND_MESH {
        return intersect_mesh(i, ray, t_max);
    }
    var best = HitRecord(t_max, i, 0u, 0.0, 0.0, false);
    let local = object_ray(i, ray);
    let g0 = instances[i].shape[0];
    let g1 = instances[i].shape[1];
    if HAS_SPHERES && kind == KIND_SPHERE {
        take_nearest(&best, sphere_roots(local.origin, local.dir, g0.xyz, g0.w), i);
    } else if HAS_BOXES && kind == KIND_BOX {
        take_nearest(&best, box_slab(local.origin, local.dir, g0.xyz, g1.xyz, 1.0), i);
    } else if HAS_PLANES && kind == KIND_PLANE {
        take_nearest(&best, plane_t(local.origin, local.dir, g0.xyz, g1.xyz), i);
    }
    return best;
}

fn take_nearest(best: ptr<function, HitRecord>, r: Roots, i: u32) {
    let t = select(r.far, r.near, r.near > 0.0);
    if r.hit && t > 0.0 && t < (*best).t {
        *best = HitRecord(t, i, 0u, 0.0, 0.0, true);
    } else if r.hit && (*best).hit && t == (*best).t {
        // An exact tie with another kind's instance (the loops meet kinds in turn): coincident
        // faces only, so that no lane takes the gathers elsewhere.
        if earlier_in_scene(i, (*best).instance) {
            *best = HitRecord(t, i, 0u, 0.0, 0.0, true);
        }
    }
}

// The node a mesh's traversal starts from: its BVH's root, or without the BVH one leaf holding
// every triangle (brute force behind one bounding-box test).
// The root is read from the instance (a copy of node 0 in Instance.shape), which costs no gather
// where i is a constant.
fn mesh_root(i: u32) -> BvhNode {
    let g = instances[i].shape;
    var root = BvhNode(g[0].xyz, g[1].xyz, bitcast<u32>(g[0].w), bitcast<u32>(g[1].w));
    if BRUTE_FORCE && (params.use_bvh & USE_MESH_BVH) == 0u {
        root.start = 0u;
        root.count = meshes[instances[i].mesh].triangle_count;
    }
    return root;
}

// Ties in t go to the lower triangle index, as on the CPU.
fn intersect_mesh(i: u32, ray: Ray, t_max: f32) -> HitRecord {
    let local = object_ray(i, ray);
    let o = local.origin;
    let d = local.dir;
    let mesh = meshes[instances[i].mesh];
    var best = HitRecord(t_max, i, 0u, 0.0, 0.0, false);
    let root = mesh_root(i);
    let entry = node_entry(root, o, d, t_max);
    if entry < 0.0 {
        return best;
    }
    bvh_stack[0] = 0u;
    bvh_entry[0] = entry;
    bvh_sp = 1u;
    let sh = ray_shear(d);
    while bvh_sp > 0u {
        count_loop();
        bvh_sp -= 1u;
        let limit = hit_limit(best);
        if bvh_entry[bvh_sp] >= limit {
            continue;
        }
        let index = bvh_stack[bvh_sp];
        var node = load_node(mesh.first_node, index);
        if BRUTE_FORCE && index == 0u {
            node = root;
        }
        if node.count > 0u {
            for (var k = node.start; k < node.start + node.count; k++) {
                count_loop();
                let h = mesh_triangle(mesh, k, o, sh);
                let beats = h.t < best.t || (best.hit && h.t == best.t && k < best.primitive);
                if h.hit && h.t > 0.0 && beats {
                    best = HitRecord(h.t, i, k, h.b1, h.b2, true);
                }
            }
            continue;
        }
        // Nearer child on top of the stack, so that it is searched first.
        let l = node.start;
        let r = node.start + 1u;
        let el = node_entry(load_node(mesh.first_node, l), o, d, limit);
        let er = node_entry(load_node(mesh.first_node, r), o, d, limit);
        if select(T_MAX, el, el >= 0.0) <= select(T_MAX, er, er >= 0.0) {
            bvh_push(r, er);
            bvh_push(l, el);
        } else {
            bvh_push(l, el);
            bvh_push(r, er);
        }
    }
    return best;
}

// Triangle k of a mesh against the ray (o, sh) in its object space.
fn mesh_triangle(mesh: Mesh, k: u32, o: vec3<f32>, sh: Shear) -> TriangleHit {
    let tri = triangle_at(mesh.first_triangle + k);
    return triangle_watertight(o, sh, geometry_at(tri.x).xyz, geometry_at(tri.y).xyz, geometry_at(tri.z).xyz);
}

struct BvhNode {
    min: vec3<f32>,
    max: vec3<f32>,
    start: u32,
    count: u32,
}

// Node `index` of the tree whose nodes start at geometry[first_node].
fn load_node(first_node: u32, index: u32) -> BvhNode {
    let a = geometry_at(first_node + 2u * index);
    let b = geometry_at(first_node + 2u * index + 1u);
    return BvhNode(a.xyz, b.xyz, bitcast<u32>(a.w), bitcast<u32>(b.w));
}

// Where the ray enters the node's box (0 if it starts inside) when that is before t_max; else -1.
fn node_entry(node: BvhNode, o: vec3<f32>, d: vec3<f32>, t_max: f32) -> f32 {
    let r = box_slab(o, d, node.min, node.max, FAR_FACTOR);
    if r.hit && r.far > 0.0 && r.near < t_max {
        return max(r.near, 0.0);
    }
    return -1.0;
}

fn bvh_push(node: u32, entry: f32) {
    if entry >= 0.0 && bvh_sp < BVH_STACK_SIZE {
        bvh_stack[bvh_sp] = node;
        bvh_entry[bvh_sp] = entry;
        bvh_sp += 1u;
    }
}
