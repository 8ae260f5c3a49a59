//! Ray/shape intersection in object space: the CPU port of `shaders/intersect.wgsl`.
//!
//! Rays are carried into each instance's object space unnormalised, so a distance t means the same
//! point in both spaces and non-uniform scale stays exact.

use super::offset::{offset_in_frame, offset_ray_origin, power_of_two_near};
use super::Ray;
use crate::bvh::{BvhNode, STACK_SIZE};
use crate::scene::{Instance, Mesh, Scene, Shape};
use glam::DVec3;

/// γ(3) of Pharr et al. for f64: bounds far distances so that round-off never loses a hit (Ize 2013).
const FAR_FACTOR: f64 = 1.0 + 2.0 * (3.0 * f64::EPSILON * 0.5) / (1.0 - 3.0 * f64::EPSILON * 0.5);

/// Both distances where the line meets the sphere, nearest first (Ray Tracing Gems, ch. 7).
pub fn sphere_roots(o: DVec3, d: DVec3, center: DVec3, radius: f64) -> Option<(f64, f64)> {
    let f = o - center;
    let a = d.dot(d);
    let b = f.dot(d);
    let c = f.dot(f) - radius * radius;
    // |f - (b/a) d| is the distance of the centre from the line, free of the cancellation in b² - ac.
    let l = f - (b / a) * d;
    let disc = a * (radius * radius - l.dot(l));
    if disc < 0.0 {
        return None;
    }
    let q = -(b + disc.sqrt().copysign(b));
    if q == 0.0 {
        return None;
    }
    let (t0, t1) = (c / q, q / a);
    // Inputs near the f64 limits overflow into ∞ − ∞ (found by fuzzing); the kernel's inputs are
    // bounded (1e18), so only the CPU needs the guard.
    if t0.is_nan() || t1.is_nan() {
        return None;
    }
    Some((t0.min(t1), t0.max(t1)))
}

/// Entry and exit distances of the line through the box; zero direction components need no division.
/// `far_factor` > 1 makes the test conservative for culling.
pub fn box_slab(o: DVec3, d: DVec3, min: DVec3, max: DVec3, far_factor: f64) -> Option<(f64, f64)> {
    let mut near = f64::NEG_INFINITY;
    let mut far = f64::INFINITY;
    for axis in 0..3 {
        if d[axis] == 0.0 {
            if o[axis] < min[axis] || o[axis] > max[axis] {
                return None;
            }
            continue;
        }
        // Division, not a reciprocal: (min - o) / d is never 0 × ∞.
        let t0 = (min[axis] - o[axis]) / d[axis];
        let t1 = (max[axis] - o[axis]) / d[axis];
        near = near.max(t0.min(t1));
        far = far.min(t0.max(t1) * far_factor);
    }
    (near <= far).then_some((near, far))
}

pub fn plane_t(o: DVec3, d: DVec3, point: DVec3, normal: DVec3) -> Option<f64> {
    let denom = d.dot(normal);
    let t = (point - o).dot(normal) / denom;
    (denom != 0.0 && !t.is_nan()).then_some(t)
}

/// The per-ray shear of the watertight ray/triangle test (Woop, Benthin & Wald, JCGT 2013).
#[derive(Debug, Clone, Copy)]
pub struct Shear {
    k: [usize; 3],
    s: DVec3,
}

pub fn ray_shear(d: DVec3) -> Shear {
    let kz = max_axis(d.abs());
    let mut kx = (kz + 1) % 3;
    let mut ky = (kx + 1) % 3;
    // Keep the winding, and so the sign of the determinant, independent of the direction's sign.
    if d[kz] < 0.0 {
        std::mem::swap(&mut kx, &mut ky);
    }
    Shear {
        k: [kx, ky, kz],
        s: DVec3::new(d[kx] / d[kz], d[ky] / d[kz], 1.0 / d[kz]),
    }
}

/// Distance and the barycentrics of v1 and v2; two-sided. Edges shared by two triangles are hit by
/// exactly one of them or both, never neither.
pub fn triangle_watertight(
    o: DVec3,
    sh: &Shear,
    v0: DVec3,
    v1: DVec3,
    v2: DVec3,
) -> Option<(f64, f64, f64)> {
    let [kx, ky, kz] = sh.k;
    let (a, b, c) = (v0 - o, v1 - o, v2 - o);
    let (ax, ay) = (a[kx] - sh.s.x * a[kz], a[ky] - sh.s.y * a[kz]);
    let (bx, by) = (b[kx] - sh.s.x * b[kz], b[ky] - sh.s.y * b[kz]);
    let (cx, cy) = (c[kx] - sh.s.x * c[kz], c[ky] - sh.s.y * c[kz]);
    let u = cx * by - cy * bx;
    let v = ax * cy - ay * cx;
    let w = bx * ay - by * ax;
    if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
        return None;
    }
    let det = u + v + w;
    if det == 0.0 {
        return None;
    }
    let t = (u * sh.s.z * a[kz] + v * sh.s.z * b[kz] + w * sh.s.z * c[kz]) / det;
    let (b1, b2) = (v / det, w / det);
    (!(t.is_nan() || b1.is_nan() || b2.is_nan())).then_some((t, b1, b2))
}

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
    let w2o = &inst.transform.world_to_object;
    (
        w2o.transform_point3(ray.origin),
        w2o.transform_vector3(ray.dir),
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
    for index in 0..scene.unbounded {
        take_instance(scene, index, ray, t_max, &mut best, stack);
    }
    let (o, d) = (ray.origin, ray.dir);
    let Some(entry) = node_entry(&scene.tlas[0], o, d, t_max) else {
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
        let node = &scene.tlas[index as usize];
        if node.count > 0 {
            for i in node.start..node.start + node.count {
                take_instance(scene, i, ray, t_max, &mut best, stack);
            }
            continue;
        }
        let (l, r) = (node.start, node.start + 1);
        let el = node_entry(&scene.tlas[l as usize], o, d, limit);
        let er = node_entry(&scene.tlas[r as usize], o, d, limit);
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
    let root = mesh.bvh[0];
    if bvh {
        return root;
    }
    BvhNode {
        start: 0,
        count: mesh.triangles.len() as u32,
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
            &mesh.bvh[index as usize]
        };
        if node.count > 0 {
            for k in node.start..node.start + node.count {
                let [v0, v1, v2] = mesh.triangles[k as usize].map(|v| mesh.positions[v as usize]);
                if let Some((t, b1, b2)) = triangle_watertight(o, &sh, v0, v1, v2) {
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
                }
            }
            continue;
        }
        let (l, r) = (node.start, node.start + 1);
        let el = node_entry(&mesh.bvh[l as usize], o, d, limit);
        let er = node_entry(&mesh.bvh[r as usize], o, d, limit);
        push_ordered(stack, &mut sp, (l, el), (r, er));
    }
    best
}

/// Where the ray enters the node's box (0 if it starts inside), when that is before `t_max`.
pub fn node_entry(node: &BvhNode, o: DVec3, d: DVec3, t_max: f64) -> Option<f64> {
    let (near, far) = box_slab(o, d, node.min, node.max, FAR_FACTOR)?;
    (far > 0.0 && near < t_max).then_some(near.max(0.0))
}

/// Every triangle crossing with t in (0, 1), as a count; stops at the first when `opaque`.
pub fn mesh_crossings(
    mesh: &Mesh,
    o: DVec3,
    d: DVec3,
    opaque: bool,
    bvh: bool,
    stack: &mut [(u32, f64); STACK_SIZE],
) -> u32 {
    let root = mesh_root(mesh, bvh);
    if node_entry(&root, o, d, 1.0).is_none() {
        return 0;
    }
    stack[0] = (0, 0.0);
    let mut sp = 1;
    let sh = ray_shear(d);
    let mut n = 0;
    while sp > 0 {
        sp -= 1;
        let index = stack[sp].0;
        let node = if index == 0 {
            &root
        } else {
            &mesh.bvh[index as usize]
        };
        if node.count > 0 {
            for tri in &mesh.triangles[node.start as usize..(node.start + node.count) as usize] {
                let [v0, v1, v2] = tri.map(|v| mesh.positions[v as usize]);
                if triangle_watertight(o, &sh, v0, v1, v2)
                    .is_some_and(|(t, _, _)| t > 0.0 && t < 1.0)
                {
                    n += 1;
                    if opaque {
                        return n;
                    }
                }
            }
            continue;
        }
        for child in [node.start, node.start + 1] {
            if node_entry(&mesh.bvh[child as usize], o, d, 1.0).is_some() {
                stack[sp] = (child, 0.0);
                sp += 1;
            }
        }
    }
    n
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
    for (k, tri) in mesh.triangles.iter().enumerate() {
        let [v0, v1, v2] = tri.map(|v| mesh.positions[v as usize]);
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

/// Fraction of light passing the segment from `origin` to `target`: the product of the
/// transmission of every surface crossed strictly between them (shadow rays do not bend).
/// Instances are visited in index order with or without the top-level BVH (its left-first walk
/// meets them so), so that the product is the same bit for bit.
pub fn shadow_transmittance(
    scene: &Scene,
    origin: DVec3,
    target: DVec3,
    stack: &mut BvhStack,
) -> f64 {
    let ray = Ray {
        origin,
        dir: target - origin,
    };
    let direct = if scene.uses_tlas() {
        scene.unbounded
    } else {
        scene.instances.len() as u32
    };
    let mut s = 1.0;
    for index in 0..direct {
        s *= instance_transmittance(scene, index, &ray, stack);
        if s == 0.0 {
            return 0.0;
        }
    }
    if !scene.uses_tlas() || node_entry(&scene.tlas[0], origin, ray.dir, 1.0).is_none() {
        return s;
    }
    stack.top[0] = (0, 0.0);
    let mut sp = 1;
    while sp > 0 {
        sp -= 1;
        let node = &scene.tlas[stack.top[sp].0 as usize];
        if node.count > 0 {
            for index in node.start..node.start + node.count {
                s *= instance_transmittance(scene, index, &ray, stack);
                if s == 0.0 {
                    return 0.0;
                }
            }
            continue;
        }
        // Right pushed first, so that the left child is walked first.
        for child in [node.start + 1, node.start] {
            if node_entry(&scene.tlas[child as usize], origin, ray.dir, 1.0).is_some() {
                stack.top[sp] = (child, 0.0);
                sp += 1;
            }
        }
    }
    s
}

/// The transmission of instance `index` raised to the number of its crossings inside the segment.
pub fn instance_transmittance(scene: &Scene, index: u32, ray: &Ray, stack: &mut BvhStack) -> f64 {
    let inst = &scene.instances[index as usize];
    let (o, d) = object_ray(inst, ray);
    let inside = |t: f64| t > 0.0 && t < 1.0;
    let kt = scene.materials[inst.material as usize].transmission;
    let crossings = match inst.shape {
        Shape::Sphere { center, radius } => sphere_roots(o, d, center, radius)
            .map_or(0, |(t0, t1)| inside(t0) as i32 + inside(t1) as i32),
        Shape::Box { min, max } => box_slab(o, d, min, max, 1.0)
            .map_or(0, |(near, far)| inside(near) as i32 + inside(far) as i32),
        Shape::Plane { point, normal } => plane_t(o, d, point, normal).is_some_and(inside) as i32,
        Shape::Mesh { mesh } => {
            // Any-hit: an opaque mesh needs only one crossing.
            let mesh = &scene.meshes[mesh as usize];
            mesh_crossings(mesh, o, d, kt == 0.0, scene.render.bvh, &mut stack.mesh) as i32
        }
    };
    if crossings == 0 {
        return 1.0;
    }
    kt.powi(crossings)
}

/// The surface at a hit: world point, outward geometric normal and shading normal, both unit,
/// and the origins for new rays leaving it on either side.
#[derive(Debug, Clone, Copy)]
pub struct Surface {
    pub point: DVec3,
    pub geometric_normal: DVec3,
    pub shading_normal: DVec3,
    /// Moved off the surface to the side the geometric normal points to, and to the other side.
    pub above: DVec3,
    pub below: DVec3,
}

pub fn surface_at(scene: &Scene, ray: &Ray, hit: &HitRecord) -> Surface {
    let inst = &scene.instances[hit.instance as usize];
    let (o, d) = object_ray(inst, ray);
    let p = o + hit.t * d;
    // The point is rebuilt from the surface itself (Wächter & Binder): o + t·d carries an error
    // relative to the ray origin, which the ULP offset, relative to the point, cannot cover.
    // Each shape also gives the frame its point's error follows: (anchor, power-of-two size).
    let (p, ng, ns, anchor, size) = match inst.shape {
        Shape::Sphere { center, radius } => {
            let r = p - center;
            let on = center + r * (radius / r.length());
            let on = if on.is_finite() { on } else { p };
            (on, r, r, center, power_of_two_near(radius))
        }
        Shape::Box { min, max } => {
            let n = box_normal(p, min, max);
            let axis = max_axis(n.abs());
            let mut on = p;
            on[axis] = if n[axis] > 0.0 { max[axis] } else { min[axis] };
            let size = power_of_two_near((max - min).max_element());
            (on, n, n, DVec3::ZERO, size)
        }
        Shape::Plane { point, normal } => {
            let on = p - (p - point).dot(normal) * normal;
            let size = power_of_two_near((on - point).length());
            (on, normal, normal, point, size)
        }
        Shape::Mesh { mesh } => {
            let mesh = &scene.meshes[mesh as usize];
            let tri = mesh.triangles[hit.primitive as usize];
            let [v0, v1, v2] = tri.map(|v| mesh.positions[v as usize]);
            let b0 = 1.0 - hit.b1 - hit.b2;
            let ng = (v1 - v0).cross(v2 - v0);
            let ns = match &mesh.normals {
                Some(n) => {
                    let [n0, n1, n2] = tri.map(|v| n[v as usize]);
                    b0 * n0 + hit.b1 * n1 + hit.b2 * n2
                }
                None => ng,
            };
            let root = &mesh.bvh[0];
            let size = power_of_two_near((root.max - root.min).max_element());
            (
                b0 * v0 + hit.b1 * v1 + hit.b2 * v2,
                ng,
                ns,
                DVec3::ZERO,
                size,
            )
        }
    };
    let geometric_normal = inst.transform.normal_to_world(ng).normalize();
    let ns = inst.transform.normal_to_world(ns).normalize_or_zero();
    let to_world = &inst.transform.object_to_world;
    // The point errs by its world coordinates' rounding and by its shape's: a point of a sphere of
    // radius 1e6 errs by 1e6 × ε however near the origin it lies. Where the shape's frame needs
    // the larger step, it is taken first (in object space), then the world one; else the world
    // one alone, since every extra step moves shadow edges.
    let point = to_world.transform_point3(p);
    let n = ng.normalize_or_zero();
    let off = |side: f64| {
        let shape = to_world.transform_point3(offset_in_frame(p, side * n, anchor, size));
        spawn_point(point, side * geometric_normal, shape)
    };
    Surface {
        point,
        above: off(1.0),
        below: off(-1.0),
        geometric_normal,
        shading_normal: if ns == DVec3::ZERO {
            geometric_normal
        } else {
            ns
        },
    }
}

/// `point` offset along `n` in world space, from `shape` (the point offset in its shape's frame)
/// when that moved it farther.
pub fn spawn_point(point: DVec3, n: DVec3, shape: DVec3) -> DVec3 {
    let world = offset_ray_origin(point, n);
    if (shape - point).length_squared() > (world - point).length_squared() {
        offset_ray_origin(shape, n)
    } else {
        world
    }
}

/// Index of the largest component; ties go to the lower index (the kernel breaks them the same way).
pub fn max_axis(v: DVec3) -> usize {
    if v.x >= v.y && v.x >= v.z {
        0
    } else if v.y >= v.z {
        1
    } else {
        2
    }
}

/// The face normal of the box face nearest to `p` (object space).
pub fn box_normal(p: DVec3, min: DVec3, max: DVec3) -> DVec3 {
    let q = (p - 0.5 * (min + max)) / (0.5 * (max - min));
    let axis = max_axis(q.abs());
    let mut n = DVec3::ZERO;
    n[axis] = q[axis].signum();
    n
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overflowing_inputs_give_no_nan_distance() {
        // ∞ − ∞ inside each routine (the first found by scripts/fuzz.sh).
        let o = DVec3::new(-1e-204, -9.1e303, 4.8e-317);
        let d = DVec3::new(-1e-200, 1e-300, -1e-299);
        let no_nan = |r: Option<(f64, f64)>| r.is_none_or(|(a, b)| !a.is_nan() && !b.is_nan());
        assert!(no_nan(sphere_roots(
            o,
            d,
            DVec3::new(1e300, 0.0, 0.0),
            1e300
        )));
        let big = DVec3::new(1e308, 0.0, 0.0);
        assert!(no_nan(sphere_roots(big, -DVec3::X, DVec3::ZERO, 1e308)));
        assert!(plane_t(
            big,
            DVec3::new(1e308, 1e308, 0.0),
            -big,
            DVec3::new(1e308, 1.0, 0.0)
        )
        .is_none_or(|t| !t.is_nan()));
        let h = triangle_watertight(
            big,
            &ray_shear(DVec3::X),
            -big,
            DVec3::Y * 1e308,
            DVec3::Z * 1e308,
        );
        assert!(h.is_none_or(|(t, b1, b2)| !(t.is_nan() || b1.is_nan() || b2.is_nan())));
    }

    #[test]
    fn sphere_roots_are_exact_far_from_the_sphere() {
        let (t0, t1) =
            sphere_roots(DVec3::new(0.0, 0.0, -1e9), DVec3::Z, DVec3::ZERO, 1.0).unwrap();
        assert_eq!((t0, t1), (1e9 - 1.0, 1e9 + 1.0));
        assert!(sphere_roots(DVec3::new(0.0, 2.0, -5.0), DVec3::Z, DVec3::ZERO, 1.0).is_none());
    }

    #[test]
    fn box_slab_handles_zero_direction_components_on_the_slab_plane() {
        // The origin lies exactly on the min.x plane with d.x = 0: a naive slab test makes 0 × ∞ = NaN.
        let hit = box_slab(
            DVec3::new(0.0, 0.5, -2.0),
            DVec3::Z,
            DVec3::ZERO,
            DVec3::ONE,
            1.0,
        );
        assert_eq!(hit, Some((2.0, 3.0)));
        assert!(box_slab(
            DVec3::new(-1e-300, 0.5, -2.0),
            DVec3::Z,
            DVec3::ZERO,
            DVec3::ONE,
            1.0
        )
        .is_none());
    }

    #[test]
    fn shared_edge_is_never_missed() {
        // Two triangles sharing the diagonal of a unit square; rays aimed exactly at the diagonal.
        let (a, b, c, d) = (DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y);
        for i in 1..100 {
            let s = i as f64 / 100.0;
            let o = DVec3::new(s, s, 1.0);
            let dir = DVec3::new(0.0, 0.0, -1.0);
            let sh = ray_shear(dir);
            let hits = triangle_watertight(o, &sh, a, b, c).is_some() as u32
                + triangle_watertight(o, &sh, a, c, d).is_some() as u32;
            assert!(hits >= 1, "ray {i} slipped through");
        }
    }

    #[test]
    fn triangle_barycentrics_and_distance() {
        let sh = ray_shear(DVec3::NEG_Z);
        let (t, b1, b2) = triangle_watertight(
            DVec3::new(0.25, 0.5, 2.0),
            &sh,
            DVec3::ZERO,
            DVec3::X,
            DVec3::Y,
        )
        .unwrap();
        assert_eq!((t, b1, b2), (2.0, 0.25, 0.5));
    }
}
