//! Whitted tracing with an explicit stack of pending rays: the CPU port of `shaders/trace.wgsl`.
//! The GPU has no recursion, so the CPU walks the ray tree the same way, in the same order.

use super::shade::{face_forward, reflect_dir, refract_dir, shade_direct, spawn_origin};
use super::surface::{surface_at, Surface};
use super::texture::texture_value;
use super::traverse::{closest_hit, new_bvh_stack, BvhStack};
use crate::geometry::{Ray, RayCounts};
use crate::scene::{Material, Scene};
use glam::DVec3;

/// A ray waiting to be traced, with the weight its colour is added with.
#[derive(Debug, Clone, Copy)]
pub struct RayTask {
    pub ray: Ray,
    pub weight: f64,
    pub depth: u32,
}

/// Reused storage of one thread: pending rays and the BVH traversal stack, so no ray allocates.
pub struct Workspace {
    pub tasks: Vec<RayTask>,
    pub bvh: BvhStack,
}

impl Workspace {
    pub fn new(max_depth: u32) -> Workspace {
        Workspace {
            tasks: Vec::with_capacity(stack_size(max_depth)),
            bvh: new_bvh_stack(),
        }
    }

    /// `primary` as the only pending ray, its weight 1.
    pub fn start(&mut self, primary: Ray) {
        self.tasks.clear();
        self.tasks.push(RayTask {
            ray: primary,
            weight: 1.0,
            depth: 0,
        });
    }
}

/// The most tasks pending at once: each level of the tree leaves at most one sibling waiting.
pub fn stack_size(max_depth: u32) -> usize {
    max_depth as usize + 1
}

/// Colour seen along `primary`; `stack` is reused storage so that no ray allocates.
pub fn trace_ray(scene: &Scene, primary: Ray, ws: &mut Workspace, counts: &mut RayCounts) -> DVec3 {
    ws.start(primary);
    let mut color = DVec3::ZERO;
    while let Some(task) = ws.tasks.pop() {
        color += trace_task(scene, task, ws, counts);
    }
    color
}

/// One popped ray: the colour it adds, with its secondary rays pushed.
pub fn trace_task(
    scene: &Scene,
    task: RayTask,
    ws: &mut Workspace,
    counts: &mut RayCounts,
) -> DVec3 {
    let Some(hit) = closest_hit(scene, &task.ray, f64::INFINITY, &mut ws.bvh) else {
        return task.weight * scene.render.background;
    };
    let surface = surface_at(scene, &task.ray, &hit);
    let m = &scene.materials[scene.instances[hit.instance as usize].material as usize];
    let textured;
    let m = match m.color_texture {
        None => m,
        Some(t) => {
            let t = &scene.textures[t as usize];
            textured = Material {
                color: m.color * texture_value(scene, t, surface.local, surface.uv),
                ..*m
            };
            &textured
        }
    };
    let color = task.weight * shade_direct(scene, &surface, m, task.ray.dir, counts, &mut ws.bvh);
    if task.depth >= scene.render.max_depth {
        return color;
    }
    let d = task.ray.dir;
    let n = face_forward(surface.shading_normal, d);
    let mut reflected = m.reflection;
    if m.transmission > 0.0 {
        // Entering when the ray meets the outside of the surface; the geometric normal decides.
        let entering = surface.geometric_normal.dot(d) < 0.0;
        let eta = if entering { 1.0 / m.ior } else { m.ior };
        match refract_dir(d, n, eta) {
            Some(t) => push_secondary(
                scene,
                &mut ws.tasks,
                &surface,
                t,
                task.weight * m.transmission,
                task.depth,
                counts,
            ),
            // Total internal reflection: the transmitted share follows the mirror direction.
            None => reflected += m.transmission,
        }
    }
    if reflected > 0.0 {
        let r = reflect_dir(d, n);
        push_secondary(
            scene,
            &mut ws.tasks,
            &surface,
            r,
            task.weight * reflected,
            task.depth,
            counts,
        );
    }
    color
}

/// Queues a secondary ray, unless its weight is below `min_weight` (ray-tree pruning).
fn push_secondary(
    scene: &Scene,
    stack: &mut Vec<RayTask>,
    surface: &Surface,
    dir: DVec3,
    weight: f64,
    depth: u32,
    counts: &mut RayCounts,
) {
    if weight < scene.render.min_weight {
        return;
    }
    counts.secondary += 1;
    stack.push(RayTask {
        ray: Ray {
            origin: spawn_origin(surface, dir),
            dir,
        },
        weight,
        depth: depth + 1,
    });
}
