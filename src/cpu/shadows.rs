//! Shadow rays: any-hit walks and the transmittance of every surface a segment crosses: the CPU
//! port of `shaders/shadows.wgsl`.

use super::shapes::{box_slab, plane_t, ray_shear, sphere_roots};
use super::traverse::{leaf_hits, mesh_root, node_entry, object_ray, sibling_entries, BvhStack};
use crate::bvh::STACK_SIZE;
use crate::geometry::Ray;
use crate::scene::{Mesh, Scene, Shape};
use glam::DVec3;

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
            &mesh.bvh()[index as usize]
        };
        if node.count > 0 {
            let range = node.start..node.start + node.count;
            let stopped = leaf_hits(mesh, o, &sh, range, |_, (t, _, _)| {
                let inside = t > 0.0 && t < 1.0;
                n += inside as u32;
                inside && opaque
            });
            if stopped {
                return n;
            }
            continue;
        }
        let entries = sibling_entries(mesh.bvh(), node.start, o, d, 1.0);
        for (child, entry) in (node.start..).zip(entries) {
            if entry.is_some() {
                stack[sp] = (child, 0.0);
                sp += 1;
            }
        }
    }
    n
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
        scene.unbounded()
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
    if !scene.uses_tlas() || node_entry(&scene.tlas()[0], origin, ray.dir, 1.0).is_none() {
        return s;
    }
    stack.top[0] = (0, 0.0);
    let mut sp = 1;
    while sp > 0 {
        sp -= 1;
        let node = &scene.tlas()[stack.top[sp].0 as usize];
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
        let [l, r] = sibling_entries(scene.tlas(), node.start, origin, ray.dir, 1.0);
        for (child, entry) in [(node.start + 1, r), (node.start, l)] {
            if entry.is_some() {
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
