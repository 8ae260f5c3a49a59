// Ray/shape intersection in object space: ported to the CPU as src/cpu/intersect.rs.
// Rays enter object space unnormalised, so t means the same point in both spaces.

// 1 + 2γ(3) for f32 (Ize 2013): far slab distances grow by this so round-off never loses a hit.
const FAR_FACTOR: f32 = 1.0000003576;
// WGSL has no infinity literal.
const T_MAX: f32 = 3.0e38;
// lavapipe stops every loop of an invocation once they have run 65535 iterations together (its
// guard against endless shaders). The kernel counts its own iterations so that the host can tell
// when a pixel came near that and may be cut short.
var<private> loop_iterations: u32;
// BVH traversal stack: src/bvh.rs STACK_SIZE (a test checks the two agree).
const BVH_STACK_SIZE: u32 = 50u;
// With FIXED_COUNTS every mesh instance's root may wait on it too (see intersect_meshes).
const MESH_STACK_SIZE: u32 = BVH_STACK_SIZE + FIXED_INSTANCE_COUNT;
var<private> bvh_stack: array<u32, MESH_STACK_SIZE>;
var<private> bvh_entry: array<f32, MESH_STACK_SIZE>;
// intersect_meshes and meshes_transmittance keep each entry's node (its start and count, as
// loaded for the parent's test: a reload is a gather per lane on lavapipe) and instance, the
// count and the instance in one word (one store less per push: 2 % of a render). The instance
// is below FIXED_COUNTS_LIMIT (32) and the count below 2^27 (the host checks both).
const OWNER_BITS: u32 = 5u;
var<private> bvh_owned: array<u32, MESH_STACK_SIZE>;
var<private> bvh_sp: u32;
// The top-level BVH's, which waits while a leaf's mesh is traversed.
var<private> tlas_stack: array<u32, BVH_STACK_SIZE>;
var<private> tlas_entry: array<f32, BVH_STACK_SIZE>;
var<private> tlas_sp: u32;

struct Roots {
    near: f32,
    far: f32,
    hit: bool,
}

fn sphere_roots(o: vec3<f32>, d: vec3<f32>, center: vec3<f32>, radius: f32) -> Roots {
    let f = o - center;
    let a = dot(d, d);
    let b = dot(f, d);
    let c = dot(f, f) - radius * radius;
    let l = f - (b / a) * d;
    let disc = a * (radius * radius - dot(l, l));
    if disc < 0.0 {
        return Roots(0.0, 0.0, false);
    }
    let s = sqrt(disc);
    let q = -(b + select(-s, s, b >= 0.0));
    if q == 0.0 {
        return Roots(0.0, 0.0, false);
    }
    let t0 = c / q;
    let t1 = q / a;
    return Roots(min(t0, t1), max(t0, t1), true);
}

// Branch-free over the three axes (a loop here costs lavapipe a masked pass per axis); the
// semantics are the CPU loop's: zero direction components need no division.
fn box_slab(o: vec3<f32>, d: vec3<f32>, bmin: vec3<f32>, bmax: vec3<f32>, far_factor: f32) -> Roots {
    let zero = d == vec3<f32>(0.0);
    if any(zero & ((o < bmin) | (o > bmax))) {
        return Roots(0.0, 0.0, false);
    }
    let safe_d = select(d, vec3<f32>(1.0), zero);
    let t0 = (bmin - o) / safe_d;
    let t1 = (bmax - o) / safe_d;
    let lo = select(min(t0, t1), vec3<f32>(-T_MAX), zero);
    let hi = select(max(t0, t1) * far_factor, vec3<f32>(T_MAX), zero);
    let near = max(lo.x, max(lo.y, lo.z));
    let far = min(hi.x, min(hi.y, hi.z));
    return Roots(near, far, near <= far);
}

fn plane_t(o: vec3<f32>, d: vec3<f32>, point: vec3<f32>, normal: vec3<f32>) -> Roots {
    let denom = dot(d, normal);
    if denom == 0.0 {
        return Roots(0.0, 0.0, false);
    }
    let t = dot(point - o, normal) / denom;
    return Roots(t, t, true);
}

// The axes as one-hot vectors: dot(v, e) picks a component without dynamic indexing, which
// lavapipe turns into a memory round trip per lane.
struct Shear {
    ex: vec3<f32>,
    ey: vec3<f32>,
    ez: vec3<f32>,
    s: vec3<f32>,
}

fn axis_vector(k: u32) -> vec3<f32> {
    return vec3<f32>(f32(k == 0u), f32(k == 1u), f32(k == 2u));
}

fn ray_shear(d: vec3<f32>) -> Shear {
    let kz = max_axis(abs(d));
    var kx = (kz + 1u) % 3u;
    var ky = (kx + 1u) % 3u;
    if dot(d, axis_vector(kz)) < 0.0 {
        let swap = kx;
        kx = ky;
        ky = swap;
    }
    let ex = axis_vector(kx);
    let ey = axis_vector(ky);
    let ez = axis_vector(kz);
    let dz = dot(d, ez);
    return Shear(ex, ey, ez, vec3<f32>(dot(d, ex) / dz, dot(d, ey) / dz, 1.0 / dz));
}

struct TriangleHit {
    t: f32,
    b1: f32,
    b2: f32,
    hit: bool,
}

fn triangle_watertight(o: vec3<f32>, sh: Shear, v0: vec3<f32>, v1: vec3<f32>, v2: vec3<f32>) -> TriangleHit {
    let a = v0 - o;
    let b = v1 - o;
    let c = v2 - o;
    let az = dot(a, sh.ez);
    let bz = dot(b, sh.ez);
    let cz = dot(c, sh.ez);
    let ax = dot(a, sh.ex) - sh.s.x * az;
    let ay = dot(a, sh.ey) - sh.s.y * az;
    let bx = dot(b, sh.ex) - sh.s.x * bz;
    let by = dot(b, sh.ey) - sh.s.y * bz;
    let cx = dot(c, sh.ex) - sh.s.x * cz;
    let cy = dot(c, sh.ey) - sh.s.y * cz;
    let u = cx * by - cy * bx;
    let v = ax * cy - ay * cx;
    let w = bx * ay - by * ax;
    let miss = TriangleHit(0.0, 0.0, 0.0, false);
    if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
        return miss;
    }
    let det = u + v + w;
    if det == 0.0 {
        return miss;
    }
    let t = (u * sh.s.z * az + v * sh.s.z * bz + w * sh.s.z * cz) / det;
    return TriangleHit(t, v / det, w / det, true);
}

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
            loop_iterations += 1u;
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
            loop_iterations += 1u;
            tlas_sp -= 1u;
            // A box entered at the best t may still hold a tie that the lower index wins.
            let limit = hit_limit(best);
            if tlas_entry[tlas_sp] >= limit {
                continue;
            }
            let node = load_node(params.tlas_first_node, tlas_stack[tlas_sp]);
            if node.count > 0u {
                for (var i = node.start; i < node.start + node.count; i++) {
                    loop_iterations += 1u;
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
            loop_iterations += 1u;
            let local = object_ray(i, ray);
            let g = instances[i].shape[0];
            take_nearest(&best, sphere_roots(local.origin, local.dir, g.xyz, g.w), i);
        }
    }
    if HAS_BOXES {
        for (var i = k.y; i < k.z; i++) {
            loop_iterations += 1u;
            let local = object_ray(i, ray);
            let g = instances[i].shape;
            take_nearest(&best, box_slab(local.origin, local.dir, g[0].xyz, g[1].xyz, 1.0), i);
        }
    }
    if HAS_PLANES {
        for (var i = k.z; i < k.w; i++) {
            loop_iterations += 1u;
            let local = object_ray(i, ray);
            let g = instances[i].shape;
            take_nearest(&best, plane_t(local.origin, local.dir, g[0].xyz, g[1].xyz), i);
        }
    }
    if HAS_MESHES && FIXED_COUNTS {
        intersect_meshes(&best, ray);
    } else if HAS_MESHES {
        for (var i = k.w; i < instance_count(); i++) {
            loop_iterations += 1u;
            let hit = intersect_mesh(i, ray, best.t);
            if hit.hit {
                best = hit;
            }
        }
    }
    return best;
}

fn uses_tlas() -> bool {
    return HAS_TLAS && (params.use_bvh & 2u) != 0u;
}

// The smallest f32 above a positive t: `t' < next_up(t)` is `t' <= t`.
fn next_up(t: f32) -> f32 {
    return bitcast<f32>(bitcast<u32>(t) + 1u);
}

// What a box must be entered before to hold a hit that can still win (ties included).
fn hit_limit(best: HitRecord) -> f32 {
    return select(best.t, next_up(best.t), best.hit);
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
    }
}

// The node a mesh's traversal starts from: its BVH's root, or without the BVH one leaf holding
// every triangle (brute force behind one bounding-box test).
// The root is read from the instance (a copy of node 0 in Instance.shape), which costs no gather
// where i is a constant.
fn mesh_root(i: u32) -> BvhNode {
    let g = instances[i].shape;
    var root = BvhNode(g[0].xyz, g[1].xyz, bitcast<u32>(g[0].w), bitcast<u32>(g[1].w));
    if BRUTE_FORCE && (params.use_bvh & 1u) == 0u {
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
        loop_iterations += 1u;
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
                loop_iterations += 1u;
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

fn owned_push(owner: u32, node: BvhNode, entry: f32) {
    if entry >= 0.0 && bvh_sp < MESH_STACK_SIZE {
        bvh_entry[bvh_sp] = entry;
        any_hit_push(owner, node);
    }
}

// The instance and the triangle count of a `bvh_owned` word.
fn owned_instance(word: u32) -> u32 {
    return word & ((1u << OWNER_BITS) - 1u);
}

fn owned_count(word: u32) -> u32 {
    return word >> OWNER_BITS;
}

// owned_push without the entry distance, which an any-hit walk never culls by.
fn any_hit_push(owner: u32, node: BvhNode) {
    if bvh_sp < MESH_STACK_SIZE {
        bvh_stack[bvh_sp] = node.start;
        bvh_owned[bvh_sp] = (node.count << OWNER_BITS) | owner;
        bvh_sp += 1u;
    }
}

// intersect_mesh for every mesh instance of a FIXED_COUNTS scene in one traversal loop, whose
// stack starts with each root the ray enters. lavapipe runs a loop's body at least once even
// when no lane needs it: one loop instead of one per mesh. The walk meets the instances in index
// order, each with the bounds intersect_mesh would use at its turn, so the hit is the
// per-instance loop's bit for bit.
fn intersect_meshes(best: ptr<function, HitRecord>, ray: Ray) {
    bvh_sp = 0u;
    // Highest instance pushed first, so that the lowest is walked first.
    for (var j = instance_count(); j > kind_start().w; j--) {
        let i = j - 1u;
        let local = object_ray(i, ray);
        let root = mesh_root(i);
        owned_push(i, root, node_entry(root, local.origin, local.dir, (*best).t));
    }
    while bvh_sp > 0u {
        loop_iterations += 1u;
        bvh_sp -= 1u;
        let i = owned_instance(bvh_owned[bvh_sp]);
        // As intersect_mesh's hit_limit: ties only within the instance.
        let b = *best;
        let limit = select(b.t, next_up(b.t), b.hit && b.instance == i);
        if bvh_entry[bvh_sp] >= limit {
            continue;
        }
        let start = bvh_stack[bvh_sp];
        let count = owned_count(bvh_owned[bvh_sp]);
        let local = object_ray(i, ray);
        let o = local.origin;
        let d = local.dir;
        let mesh = meshes[instances[i].mesh];
        if count > 0u {
            let sh = ray_shear(d);
            for (var k = start; k < start + count; k++) {
                loop_iterations += 1u;
                let h = mesh_triangle(mesh, k, o, sh);
                let b = *best;
                let tie = b.hit && b.instance == i && h.t == b.t && k < b.primitive;
                if h.hit && h.t > 0.0 && (h.t < b.t || tie) {
                    *best = HitRecord(h.t, i, k, h.b1, h.b2, true);
                }
            }
            continue;
        }
        let l = load_node(mesh.first_node, start);
        let r = load_node(mesh.first_node, start + 1u);
        let el = node_entry(l, o, d, limit);
        let er = node_entry(r, o, d, limit);
        if select(T_MAX, el, el >= 0.0) <= select(T_MAX, er, er >= 0.0) {
            owned_push(i, r, er);
            owned_push(i, l, el);
        } else {
            owned_push(i, l, el);
            owned_push(i, r, er);
        }
    }
}

// mesh_transmittance for every mesh instance of a FIXED_COUNTS scene in one traversal loop (as
// intersect_meshes). Instances are walked in index order, each one's factor taken when the
// walk leaves it, so the product is the per-instance loop's bit for bit.
fn meshes_transmittance(ray: Ray) -> f32 {
    bvh_sp = 0u;
    for (var j = instance_count(); j > kind_start().w; j--) {
        let i = j - 1u;
        let local = object_ray(i, ray);
        let root = mesh_root(i);
        if node_entry(root, local.origin, local.dir, 1.0) >= 0.0 {
            any_hit_push(i, root);
        }
    }
    var s = 1.0;
    // The instance being walked (none yet), its kt and its crossings so far.
    var current = 0xffffffffu;
    var kt = 1.0;
    var n = 0u;
    while bvh_sp > 0u {
        loop_iterations += 1u;
        bvh_sp -= 1u;
        let i = owned_instance(bvh_owned[bvh_sp]);
        let start = bvh_stack[bvh_sp];
        let count = owned_count(bvh_owned[bvh_sp]);
        if i != current {
            s *= kt_power(kt, n);
            current = i;
            kt = instances[i].transmission;
            n = 0u;
        }
        let local = object_ray(i, ray);
        let o = local.origin;
        let d = local.dir;
        let mesh = meshes[instances[i].mesh];
        if count > 0u {
            let sh = ray_shear(d);
            for (var k = start; k < start + count; k++) {
                loop_iterations += 1u;
                let h = mesh_triangle(mesh, k, o, sh);
                if h.hit && inside_segment(h.t) {
                    n += 1u;
                    // Any-hit: an opaque mesh needs only one crossing. The walk ends by emptying
                    // its stack: lavapipe pays far more for a return inside a loop.
                    if kt == 0.0 {
                        bvh_sp = 0u;
                        break;
                    }
                }
            }
            continue;
        }
        for (var c = start; c < start + 2u; c++) {
            let child = load_node(mesh.first_node, c);
            if node_entry(child, o, d, 1.0) >= 0.0 {
                any_hit_push(i, child);
            }
        }
    }
    return s * kt_power(kt, n);
}

// kt^n for n crossings of one instance, as mesh_transmittance takes it.
fn kt_power(kt: f32, n: u32) -> f32 {
    if n == 0u {
        return 1.0;
    }
    return select(pow(kt, f32(n)), 0.0, kt == 0.0);
}

// Triangle crossings with t in (0, 1), counted; stops at the first when `opaque`.
fn mesh_crossings(i: u32, o: vec3<f32>, d: vec3<f32>, opaque: bool) -> u32 {
    let mesh = meshes[instances[i].mesh];
    let root = mesh_root(i);
    if node_entry(root, o, d, 1.0) < 0.0 {
        return 0u;
    }
    bvh_stack[0] = 0u;
    bvh_sp = 1u;
    let sh = ray_shear(d);
    var n = 0u;
    while bvh_sp > 0u {
        loop_iterations += 1u;
        bvh_sp -= 1u;
        let index = bvh_stack[bvh_sp];
        var node = load_node(mesh.first_node, index);
        if BRUTE_FORCE && index == 0u {
            node = root;
        }
        if node.count > 0u {
            for (var k = node.start; k < node.start + node.count; k++) {
                loop_iterations += 1u;
                let h = mesh_triangle(mesh, k, o, sh);
                if h.hit && inside_segment(h.t) {
                    n += 1u;
                    if opaque {
                        bvh_sp = 0u;
                        break;
                    }
                }
            }
            continue;
        }
        for (var c = node.start; c < node.start + 2u; c++) {
            if node_entry(load_node(mesh.first_node, c), o, d, 1.0) >= 0.0 {
                bvh_push(c, 0.0);
            }
        }
    }
    return n;
}

// Instances are visited in index order with or without the top-level BVH (its left-first walk
// meets them so), as on the CPU.
fn shadow_transmittance(origin: vec3<f32>, target_point: vec3<f32>) -> f32 {
    let ray = Ray(origin, target_point - origin);
    var s = 1.0;
    if uses_tlas() {
        for (var i = 0u; i < params.unbounded_count; i++) {
            loop_iterations += 1u;
            s *= instance_transmittance(i, ray);
            if s == 0.0 {
                return 0.0;
            }
        }
        if node_entry(load_node(params.tlas_first_node, 0u), origin, ray.dir, 1.0) < 0.0 {
            return s;
        }
        tlas_stack[0] = 0u;
        tlas_sp = 1u;
        while tlas_sp > 0u {
            loop_iterations += 1u;
            tlas_sp -= 1u;
            let node = load_node(params.tlas_first_node, tlas_stack[tlas_sp]);
            if node.count > 0u {
                for (var i = node.start; i < node.start + node.count; i++) {
                    loop_iterations += 1u;
                    s *= instance_transmittance(i, ray);
                    if s == 0.0 {
                        return 0.0;
                    }
                }
                continue;
            }
            // Right pushed first, so that the left child is walked first.
            if node_entry(load_node(params.tlas_first_node, node.start + 1u), origin, ray.dir, 1.0) >= 0.0 {
                tlas_push(node.start + 1u, 0.0);
            }
            if node_entry(load_node(params.tlas_first_node, node.start), origin, ray.dir, 1.0) >= 0.0 {
                tlas_push(node.start, 0.0);
            }
        }
        return s;
    }
    // The analytic shapes without an early exit (a product that reached 0 stays 0): a return
    // inside these loops cost lavapipe 5 % of a render. Only the meshes' walk is skipped.
    let k = kind_start();
    if HAS_SPHERES {
        for (var i = k.x; i < k.y; i++) {
            loop_iterations += 1u;
            let local = object_ray(i, ray);
            let g = instances[i].shape[0];
            let r = sphere_roots(local.origin, local.dir, g.xyz, g.w);
            s *= crossing_factor(r, i);
        }
    }
    if HAS_BOXES {
        for (var i = k.y; i < k.z; i++) {
            loop_iterations += 1u;
            let local = object_ray(i, ray);
            let g = instances[i].shape;
            let r = box_slab(local.origin, local.dir, g[0].xyz, g[1].xyz, 1.0);
            s *= crossing_factor(r, i);
        }
    }
    if HAS_PLANES {
        for (var i = k.z; i < k.w; i++) {
            loop_iterations += 1u;
            let local = object_ray(i, ray);
            let g = instances[i].shape;
            var r = plane_t(local.origin, local.dir, g[0].xyz, g[1].xyz);
            r.far = -1.0;
            s *= crossing_factor(r, i);
        }
    }
    if s == 0.0 {
        return 0.0;
    }
    if HAS_MESHES && FIXED_COUNTS {
        return s * meshes_transmittance(ray);
    } else if HAS_MESHES {
        for (var i = k.w; i < instance_count(); i++) {
            loop_iterations += 1u;
            s *= mesh_transmittance(i, ray);
            if s == 0.0 {
                return 0.0;
            }
        }
    }
    return s;
}

// The transmission of instance i raised to the number of its crossings inside the segment,
// whatever its kind.
fn instance_transmittance(i: u32, ray: Ray) -> f32 {
    let kind = instances[i].kind;
    if HAS_MESHES && kind == KIND_MESH {
        return mesh_transmittance(i, ray);
    }
    let local = object_ray(i, ray);
    let g0 = instances[i].shape[0];
    let g1 = instances[i].shape[1];
    var r = Roots(0.0, 0.0, false);
    if HAS_SPHERES && kind == KIND_SPHERE {
        r = sphere_roots(local.origin, local.dir, g0.xyz, g0.w);
    } else if HAS_BOXES && kind == KIND_BOX {
        r = box_slab(local.origin, local.dir, g0.xyz, g1.xyz, 1.0);
    } else if HAS_PLANES && kind == KIND_PLANE {
        r = plane_t(local.origin, local.dir, g0.xyz, g1.xyz);
        r.far = -1.0;
    }
    return crossing_factor(r, i);
}

// instance_transmittance for a mesh: its own function, so that the per-kind loop over meshes
// carries no code for the other kinds (lavapipe would run it under a mask).
fn mesh_transmittance(i: u32, ray: Ray) -> f32 {
    let local = object_ray(i, ray);
    let kt = instances[i].transmission;
    // Any-hit: an opaque mesh needs only one crossing.
    return kt_power(kt, mesh_crossings(i, local.origin, local.dir, kt == 0.0));
}

// The transmission of instance i raised to the number of its crossings inside the segment.
fn crossing_factor(r: Roots, i: u32) -> f32 {
    if !r.hit {
        return 1.0;
    }
    let kt = instances[i].transmission;
    return select(1.0, kt, inside_segment(r.near)) * select(1.0, kt, inside_segment(r.far));
}

fn inside_segment(t: f32) -> bool {
    return t > 0.0 && t < 1.0;
}

struct Surface {
    point: vec3<f32>,
    geometric_normal: vec3<f32>,
    shading_normal: vec3<f32>,
    // Moved off the surface to the side the geometric normal points to, and to the other side.
    above: vec3<f32>,
    below: vec3<f32>,
}

fn surface_at(ray: Ray, hit: HitRecord) -> Surface {
    let i = hit.instance;
    let local = object_ray(i, ray);
    var p = local.origin + hit.t * local.dir;
    let kind = instances[i].kind;
    var ng: vec3<f32>;
    var ns: vec3<f32>;
    // The frame the point's error follows: (anchor, power-of-two size).
    var anchor = vec3<f32>(0.0);
    var size = 1.0;
    // The point is rebuilt from the surface itself: o + t·d errs relative to the ray origin.
    if HAS_MESHES && kind == KIND_MESH {
        let mesh = meshes[instances[i].mesh];
        let tri = triangle_at(mesh.first_triangle + hit.primitive);
        let v0 = geometry_at(tri.x).xyz;
        let v1 = geometry_at(tri.y).xyz;
        let v2 = geometry_at(tri.z).xyz;
        let b0 = 1.0 - hit.b1 - hit.b2;
        ng = cross(v1 - v0, v2 - v0);
        ns = ng;
        if SMOOTH_NORMALS && mesh.normal_offset != 0u {
            let off = mesh.normal_offset;
            ns = b0 * geometry_at(tri.x + off).xyz + hit.b1 * geometry_at(tri.y + off).xyz + hit.b2 * geometry_at(tri.z + off).xyz;
        }
        p = b0 * v0 + hit.b1 * v1 + hit.b2 * v2;
        let root = mesh_root(i);
        let extent = root.max - root.min;
        size = power_of_two_near(max(extent.x, max(extent.y, extent.z)));
    } else {
        let g0 = instances[i].shape[0];
        let g1 = instances[i].shape[1];
        if HAS_SPHERES && kind == KIND_SPHERE {
            let r = p - g0.xyz;
            ng = r;
            ns = r;
            let len = length(r);
            if len > 0.0 {
                p = g0.xyz + r * (g0.w / len);
            }
            anchor = g0.xyz;
            size = power_of_two_near(g0.w);
        } else if HAS_BOXES && kind == KIND_BOX {
            let n = box_normal(p, g0.xyz, g1.xyz);
            let on_face = abs(n) > vec3<f32>(0.0);
            p = select(p, select(g0.xyz, g1.xyz, n > vec3<f32>(0.0)), on_face);
            ng = n;
            ns = n;
            let extent = g1.xyz - g0.xyz;
            size = power_of_two_near(max(extent.x, max(extent.y, extent.z)));
        } else if HAS_PLANES {
            p = p - dot(p - g0.xyz, g1.xyz) * g1.xyz;
            ng = g1.xyz;
            ns = g1.xyz;
            anchor = g0.xyz;
            size = power_of_two_near(length(p - g0.xyz));
        }
    }
    let geometric_normal = safe_normalize(normal_to_world(i, ng));
    var shading_normal = safe_normalize(normal_to_world(i, ns));
    if all(shading_normal == vec3<f32>(0.0)) {
        shading_normal = geometric_normal;
    }
    // The world step, preceded by the shape frame's where that one is larger (as on the CPU).
    let to_world = instances[i].object_to_world;
    let point = transform_point(to_world, p);
    let n = safe_normalize(ng);
    let above = spawn_point(point, geometric_normal, transform_point(to_world, offset_in_frame(p, n, anchor, size)));
    let below = spawn_point(point, -geometric_normal, transform_point(to_world, offset_in_frame(p, -n, anchor, size)));
    return Surface(point, geometric_normal, shading_normal, above, below);
}

// `point` offset along `n` in world space, from `shape` (the point offset in its shape's frame)
// when that moved it farther.
fn spawn_point(point: vec3<f32>, n: vec3<f32>, shape: vec3<f32>) -> vec3<f32> {
    let world = offset_ray_origin(point, n);
    let ds = shape - point;
    let dw = world - point;
    if dot(ds, ds) > dot(dw, dw) {
        return offset_ray_origin(shape, n);
    }
    return world;
}

// Through the inverse transpose: the transpose of world_to_object's linear part.
fn normal_to_world(i: u32, n: vec3<f32>) -> vec3<f32> {
    let m = instances[i].world_to_object;
    return n.x * m[0].xyz + n.y * m[1].xyz + n.z * m[2].xyz;
}

// Zero stays zero (normalize would make NaN); tiny vectors are rescaled first so dot() cannot underflow.
fn safe_normalize(v: vec3<f32>) -> vec3<f32> {
    let m = max(abs(v.x), max(abs(v.y), abs(v.z)));
    if m == 0.0 {
        return vec3<f32>(0.0);
    }
    return normalize(v / m);
}

fn max_axis(v: vec3<f32>) -> u32 {
    if v.x >= v.y && v.x >= v.z {
        return 0u;
    }
    if v.y >= v.z {
        return 1u;
    }
    return 2u;
}

fn box_normal(p: vec3<f32>, bmin: vec3<f32>, bmax: vec3<f32>) -> vec3<f32> {
    let q = (p - 0.5 * (bmin + bmax)) / (0.5 * (bmax - bmin));
    return axis_vector(max_axis(abs(q))) * sign(q);
}
