// GPU only: every mesh instance of a small scene walked in one traversal loop, for closest hits
// (intersect_meshes) and shadows (meshes_transmittance). lavapipe runs a loop's body at least
// once even when no lane needs it, so one loop beats one per mesh; the CPU path's per-instance
// loops (src/cpu/traverse.rs, src/cpu/shadows.rs) give the same bits.

// intersect_meshes and meshes_transmittance keep each entry's node (its start and count, as
// loaded for the parent's test: a reload is a gather per lane on lavapipe) and instance, the
// count and the instance in one word (one store less per push: 2 % of a render). The instance
// takes the low OWNER_BITS: it is below FIXED_COUNTS_LIMIT and the count below
// FIXED_COUNTS_TRIANGLE_LIMIT (src/gpu/interface.rs; the host checks both).
var<private> bvh_owned: array<u32, MESH_STACK_SIZE>;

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
    let first_mesh = kind_start().w;
    // Bit i: mesh instance i wins an exact tie with the analytic shapes' hit (loops_bound); read
    // only while that hit stands. i is below FIXED_COUNTS_LIMIT (32).
    var earlier = 0u;
    var shape_order = 0u;
    if (*best).hit {
        shape_order = instances[(*best).instance].order;
    }
    // Highest instance pushed first, so that the lowest is walked first.
    for (var j = instance_count(); j > first_mesh; j--) {
        let i = j - 1u;
        if instances[i].order < shape_order {
            earlier |= 1u << i;
        }
        let local = object_ray(i, ray);
        let root = mesh_root(i);
        let bound = select((*best).t, next_up((*best).t), ((earlier >> i) & 1u) != 0u);
        owned_push(i, root, node_entry(root, local.origin, local.dir, bound));
    }
    while bvh_sp > 0u {
        count_loop();
        bvh_sp -= 1u;
        let i = owned_instance(bvh_owned[bvh_sp]);
        // As intersect_mesh's hit_limit and loops_bound: ties within the instance, and with an
        // analytic shape's hit where the instance is earlier.
        let b = *best;
        let limit = select(b.t, next_up(b.t), b.hit && (b.instance == i || over_shape(b, i, earlier, first_mesh)));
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
                count_loop();
                let h = mesh_triangle(mesh, k, o, sh);
                let b = *best;
                // From the hit as it stands: a triangle of this mesh may have taken it already.
                let tie = b.hit && h.t == b.t && ((b.instance == i && k < b.primitive) || over_shape(b, i, earlier, first_mesh));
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

// Whether mesh instance i wins an exact tie with `best`: where `best` is an analytic shape's hit
// and bit i of `earlier` says that i is earlier in the scene's order.
fn over_shape(best: HitRecord, i: u32, earlier: u32, first_mesh: u32) -> bool {
    return best.instance < first_mesh && ((earlier >> i) & 1u) != 0u;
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
        count_loop();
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
                count_loop();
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
