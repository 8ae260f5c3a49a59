//! Closest hits: the loops over instances, the top-level BVH and each mesh's BVH: the CPU port
//! of `shaders/traverse.wgsl`.

#[cfg(target_arch = "x86_64")]
use super::shapes::lanes;
use super::shapes::{
    box_slab, greater, plane_t, ray_shear, sphere_roots, triangle_pair, triangle_watertight, Shear,
};
use crate::bvh::{BvhNode, STACK_SIZE};
use crate::geometry::Ray;
use crate::scene::{Instance, Mesh, Scene, Shape};
use glam::DVec3;
use std::ops::Range;

/// 1 + 2γ(3) of Pharr et al. for a float of machine epsilon `epsilon`: far slab distances grow
/// by this so that round-off never loses a hit (Ize 2013). The kernel's is f32's.
pub const fn far_factor(epsilon: f64) -> f64 {
    let u = epsilon * 0.5;
    1.0 + 2.0 * (3.0 * u) / (1.0 - 3.0 * u)
}

const FAR_FACTOR: f64 = far_factor(f64::EPSILON);

/// BVH traversal stacks of node and entry distance: the top level's (instances) and a mesh's,
/// which a top-level leaf uses while the top-level walk waits. Callers keep one per thread (the
/// kernel's are private arrays), so that no traversal pays for initialising one.
pub struct BvhStack {
    pub top: [(u32, f64); STACK_SIZE],
    pub mesh: [(u32, f64); STACK_SIZE],
}

pub fn new_bvh_stack() -> BvhStack {
    BvhStack {
        top: [(0, 0.0); STACK_SIZE],
        mesh: [(0, 0.0); STACK_SIZE],
    }
}

/// The closest hit so far; surface normals are computed only for the final one.
#[derive(Debug, Clone, Copy)]
pub struct HitRecord {
    pub t: f64,
    pub instance: u32,
    pub primitive: u32,
    pub b1: f64,
    pub b2: f64,
}

/// The ray in an instance's object space.
pub fn object_ray(inst: &Instance, ray: &Ray) -> (DVec3, DVec3) {
    let t = &inst.transform;
    (
        t.point_to_object(ray.origin),
        t.world_to_object().transform_vector3(ray.dir),
    )
}

/// Closest hit with t in (0, t_max) over every instance: through the top-level BVH when the
/// scene has one, else a loop over all of them.
pub fn closest_hit(
    scene: &Scene,
    ray: &Ray,
    t_max: f64,
    stack: &mut BvhStack,
) -> Option<HitRecord> {
    let mut best: Option<HitRecord> = None;
    if !scene.uses_tlas() {
        for index in 0..scene.instances.len() as u32 {
            take_instance(scene, index, ray, t_max, &mut best, stack);
        }
        return best;
    }
    for index in 0..scene.unbounded() {
        take_instance(scene, index, ray, t_max, &mut best, stack);
    }
    let (o, d) = (ray.origin, ray.dir);
    let Some(entry) = node_entry(&scene.tlas()[0], o, d, t_max) else {
        return best;
    };
    stack.top[0] = (0, entry);
    let mut sp = 1;
    while sp > 0 {
        sp -= 1;
        let (index, entry) = stack.top[sp];
        // A box entered at the best t may still hold a tie that the lower index wins.
        let limit = hit_limit(&best, t_max);
        if entry >= limit {
            continue;
        }
        let node = &scene.tlas()[index as usize];
        if node.count > 0 {
            for i in node.start..node.start + node.count {
                take_instance(scene, i, ray, t_max, &mut best, stack);
            }
            continue;
        }
        let (l, r) = (node.start, node.start + 1);
        let [el, er] = sibling_entries(scene.tlas(), l, o, d, limit);
        push_ordered(&mut stack.top, &mut sp, (l, el), (r, er));
    }
    best
}

/// What a box must be entered before to hold a hit that can still win (ties included).
pub fn hit_limit(best: &Option<HitRecord>, t_max: f64) -> f64 {
    best.map_or(t_max, |b| b.t.next_up())
}

/// The bound a hit on instance `index` must beat: ties in t go to the lower index, so that any
/// traversal order finds the same hit as the loop over all instances.
pub fn hit_bound(best: &Option<HitRecord>, t_max: f64, index: u32) -> f64 {
    match best {
        Some(b) if index < b.instance => b.t.next_up(),
        Some(b) => b.t,
        None => t_max,
    }
}

/// Makes instance `index`'s nearest hit the best one when it beats it.
pub fn take_instance(
    scene: &Scene,
    index: u32,
    ray: &Ray,
    t_max: f64,
    best: &mut Option<HitRecord>,
    stack: &mut BvhStack,
) {
    let inst = &scene.instances[index as usize];
    let bound = hit_bound(best, t_max, index);
    if let Some(mut hit) = intersect_instance(scene, inst, ray, bound, stack) {
        hit.instance = index;
        *best = Some(hit);
    }
}

/// Children onto a traversal stack, the nearer on top so that it is searched first.
fn push_ordered(
    stack: &mut [(u32, f64); STACK_SIZE],
    sp: &mut usize,
    l: (u32, Option<f64>),
    r: (u32, Option<f64>),
) {
    let key = |e: Option<f64>| e.unwrap_or(f64::INFINITY);
    let (first, second) = if key(l.1) <= key(r.1) { (r, l) } else { (l, r) };
    for (i, e) in [first, second] {
        if let Some(e) = e {
            stack[*sp] = (i, e);
            *sp += 1;
        }
    }
}

/// The nearest hit on one instance with t in (0, t_max); `instance` is left for the caller.
pub fn intersect_instance(
    scene: &Scene,
    inst: &Instance,
    ray: &Ray,
    t_max: f64,
    stack: &mut BvhStack,
) -> Option<HitRecord> {
    let (o, d) = object_ray(inst, ray);
    let in_range = |t: f64| t > 0.0 && t < t_max;
    let record = |t: f64, primitive: u32, b1: f64, b2: f64| HitRecord {
        t,
        instance: 0,
        primitive,
        b1,
        b2,
    };
    match inst.shape {
        Shape::Sphere { center, radius } => {
            let (near, far) = sphere_roots(o, d, center, radius)?;
            let t = if near > 0.0 { near } else { far };
            in_range(t).then(|| record(t, 0, 0.0, 0.0))
        }
        Shape::Box { min, max } => {
            let (near, far) = box_slab(o, d, min, max, 1.0)?;
            let t = if near > 0.0 { near } else { far };
            in_range(t).then(|| record(t, 0, 0.0, 0.0))
        }
        Shape::Plane { point, normal } => {
            let t = plane_t(o, d, point, normal)?;
            in_range(t).then(|| record(t, 0, 0.0, 0.0))
        }
        Shape::Mesh { mesh } => intersect_mesh(
            &scene.meshes[mesh as usize],
            o,
            d,
            t_max,
            scene.render.bvh,
            &mut stack.mesh,
        ),
    }
}

/// The node a mesh's traversal starts from: its BVH's root, or without the BVH one leaf holding
/// every triangle (brute force behind one bounding-box test).
pub fn mesh_root(mesh: &Mesh, bvh: bool) -> BvhNode {
    let root = mesh.bvh()[0];
    if bvh {
        return root;
    }
    BvhNode {
        start: 0,
        count: mesh.triangles().len() as u32,
        ..root
    }
}

/// Nearest triangle hit with t in (0, t_max): ordered BVH traversal with a fixed stack. Ties in
/// t go to the lower triangle index, so that the result is the brute-force one bit for bit.
pub fn intersect_mesh(
    mesh: &Mesh,
    o: DVec3,
    d: DVec3,
    t_max: f64,
    bvh: bool,
    stack: &mut [(u32, f64); STACK_SIZE],
) -> Option<HitRecord> {
    let root = mesh_root(mesh, bvh);
    let entry = node_entry(&root, o, d, t_max)?;
    stack[0] = (0, entry);
    let mut sp = 1;
    let sh = ray_shear(d);
    let mut best: Option<HitRecord> = None;
    while sp > 0 {
        sp -= 1;
        let (index, entry) = stack[sp];
        let limit = hit_limit(&best, t_max);
        if entry >= limit {
            continue;
        }
        let node = if index == 0 {
            &root
        } else {
            &mesh.bvh()[index as usize]
        };
        if node.count > 0 {
            leaf_hits(
                mesh,
                o,
                &sh,
                node.start..node.start + node.count,
                |k, (t, b1, b2)| {
                    let beats = match best {
                        Some(b) => t < b.t || (t == b.t && k < b.primitive),
                        None => t < t_max,
                    };
                    if t > 0.0 && beats {
                        best = Some(HitRecord {
                            t,
                            instance: 0,
                            primitive: k,
                            b1,
                            b2,
                        });
                    }
                    false
                },
            );
            continue;
        }
        let (l, r) = (node.start, node.start + 1);
        let [el, er] = sibling_entries(mesh.bvh(), l, o, d, limit);
        push_ordered(stack, &mut sp, (l, el), (r, er));
    }
    best
}

/// Every hit of the ray (origin `o`, shear `sh`) on the triangles `range` of `mesh`, in index
/// order, tested two at a time: `visit` is given each hit triangle's index and hit, and stops
/// the loop by returning true, which `leaf_hits` then returns.
pub fn leaf_hits(
    mesh: &Mesh,
    o: DVec3,
    sh: &Shear,
    range: Range<u32>,
    mut visit: impl FnMut(u32, (f64, f64, f64)) -> bool,
) -> bool {
    let corners = |k: u32| mesh.triangles()[k as usize].map(|v| mesh.positions()[v as usize]);
    let mut k = range.start;
    while k + 1 < range.end {
        let pair = triangle_pair(o, sh, corners(k), corners(k + 1));
        for (i, hit) in (k..).zip(pair) {
            if hit.is_some_and(|h| visit(i, h)) {
                return true;
            }
        }
        k += 2;
    }
    if k < range.end {
        let [v0, v1, v2] = corners(k);
        return triangle_watertight(o, sh, v0, v1, v2).is_some_and(|h| visit(k, h));
    }
    false
}

/// Where the ray enters the node's box (0 if it starts inside), when that is before `t_max`.
pub fn node_entry(node: &BvhNode, o: DVec3, d: DVec3, t_max: f64) -> Option<f64> {
    let (near, far) = box_slab(o, d, node.min, node.max, FAR_FACTOR)?;
    (far > 0.0 && near < t_max).then_some(greater(near, 0.0))
}

/// `node_entry` of the sibling nodes `nodes[first]` and `nodes[first + 1]`, both boxes tested at
/// once (two lanes of SSE2, which every x86-64 has; elsewhere one after the other). Each lane
/// makes the scalar test's operations in its order, and SSE's min and max pick as `lesser` and
/// `greater` do, so the distances are the same bits; the two lanes share the ray, and so the
/// branch on each zero direction component.
#[inline(always)]
pub fn sibling_entries(
    nodes: &[BvhNode],
    first: u32,
    o: DVec3,
    d: DVec3,
    t_max: f64,
) -> [Option<f64>; 2] {
    let (a, b) = (&nodes[first as usize], &nodes[first as usize + 1]);
    #[cfg(not(target_arch = "x86_64"))]
    let entries = [a, b].map(|n| node_entry(n, o, d, t_max));
    #[cfg(target_arch = "x86_64")]
    // SAFETY: SSE2 is part of x86-64 itself, and no intrinsic here touches memory.
    let entries = unsafe {
        use std::arch::x86_64::*;
        let mut near = _mm_set1_pd(f64::NEG_INFINITY);
        let mut far = _mm_set1_pd(f64::INFINITY);
        let mut outside = _mm_setzero_pd();
        for axis in 0..3 {
            // _mm_set_pd takes the high lane first.
            let lo = _mm_set_pd(b.min[axis], a.min[axis]);
            let hi = _mm_set_pd(b.max[axis], a.max[axis]);
            let oa = _mm_set1_pd(o[axis]);
            if d[axis] == 0.0 {
                let out = _mm_or_pd(_mm_cmplt_pd(oa, lo), _mm_cmpgt_pd(oa, hi));
                outside = _mm_or_pd(outside, out);
                continue;
            }
            let da = _mm_set1_pd(d[axis]);
            let t0 = _mm_div_pd(_mm_sub_pd(lo, oa), da);
            let t1 = _mm_div_pd(_mm_sub_pd(hi, oa), da);
            near = _mm_max_pd(near, _mm_min_pd(t0, t1));
            let exit = _mm_mul_pd(_mm_max_pd(t0, t1), _mm_set1_pd(FAR_FACTOR));
            far = _mm_min_pd(far, exit);
        }
        let entered = _mm_andnot_pd(
            outside,
            _mm_and_pd(
                _mm_cmple_pd(near, far),
                _mm_and_pd(
                    _mm_cmpgt_pd(far, _mm_setzero_pd()),
                    _mm_cmplt_pd(near, _mm_set1_pd(t_max)),
                ),
            ),
        );
        let entered = _mm_movemask_pd(entered);
        let entry = lanes(_mm_max_pd(near, _mm_setzero_pd()));
        [0, 1].map(|i| (entered >> i & 1 != 0).then_some(entry[i]))
    };
    entries
}

/// Every triangle tested: the reference that BVH traversal must reproduce.
pub fn intersect_mesh_brute_force(
    mesh: &Mesh,
    o: DVec3,
    d: DVec3,
    t_max: f64,
) -> Option<HitRecord> {
    let sh = ray_shear(d);
    let mut best: Option<HitRecord> = None;
    let mut t_best = t_max;
    for (k, tri) in mesh.triangles().iter().enumerate() {
        let [v0, v1, v2] = tri.map(|v| mesh.positions()[v as usize]);
        if let Some((t, b1, b2)) = triangle_watertight(o, &sh, v0, v1, v2) {
            if t > 0.0 && t < t_best {
                t_best = t;
                best = Some(HitRecord {
                    t,
                    instance: 0,
                    primitive: k as u32,
                    b1,
                    b2,
                });
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bits(e: [Option<f64>; 2]) -> [Option<u64>; 2] {
        e.map(|e| e.map(f64::to_bits))
    }

    #[test]
    fn sibling_entries_are_node_entry_of_each_bit_for_bit() {
        // Components drawn from a few values that make ties, zeros, slab planes and overflow.
        let values = [
            0.0, -0.0, 1.0, -1.0, 0.5, 2.0, -3.0, 1e-300, -1e300, 1e308, -1e308,
        ];
        let mut pick = crate::cpu::drawn_from(&values, 11);
        let (mut one_lane, mut both) = (0, 0);
        for round in 0..200_000 {
            let mut v = || DVec3::new(pick(), pick(), pick());
            let (o, d) = (v(), v());
            let node = |a: DVec3, b: DVec3| BvhNode {
                min: a.min(b),
                max: a.max(b),
                start: 0,
                count: 1,
            };
            let nodes = [node(v(), v()), node(v(), v())];
            let t_max = [1.0, 1e300, f64::INFINITY][round % 3];
            let pair = sibling_entries(&nodes, 0, o, d, t_max);
            let each = [0, 1].map(|i| node_entry(&nodes[i], o, d, t_max));
            assert_eq!(bits(pair), bits(each), "{o} {d} {nodes:?} {t_max}");
            match pair.iter().filter(|e| e.is_some()).count() {
                1 => one_lane += 1,
                2 => both += 1,
                _ => {}
            }
        }
        assert!(one_lane > 10_000 && both > 1_000, "{one_lane} {both}");
    }

    #[test]
    fn the_bitwise_comparison_sees_a_sign_and_an_ulp() {
        // Negative control of the test above: its comparison tells apart what `==` would not.
        let e = [Some(0.0), Some(1.0)];
        assert_ne!(bits(e), bits([Some(-0.0), Some(1.0)]));
        assert_ne!(bits(e), bits([Some(0.0), Some(1.0f64.next_up())]));
        assert_ne!(bits(e), bits([Some(0.0), None]));
    }
}
