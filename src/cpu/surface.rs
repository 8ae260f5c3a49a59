//! The surface at a hit, rebuilt from the shape itself, with the origins of the rays that leave
//! it: the CPU port of `shaders/surface.wgsl`.

use super::offset::{offset_from_terms, offset_in_frame, offset_near_origin};
use super::shapes::box_normal;
use super::traverse::{object_ray, HitRecord};
use crate::geometry::{cross_direction, max_axis, power_of_two_near, unit, Ray};
use crate::scene::{Scene, Shape, Transform};
use glam::{DAffine3, DMat3, DVec2, DVec3};

/// The surface at a hit: world point, outward geometric normal and shading normal, both unit,
/// and the origins for new rays leaving it on either side.
#[derive(Debug, Clone, Copy)]
pub struct Surface {
    pub point: DVec3,
    pub geometric_normal: DVec3,
    pub shading_normal: DVec3,
    /// The point in its object's space, where textures are looked up, and the mesh's
    /// interpolated texture coordinates there (zero without them).
    pub local: DVec3,
    pub uv: DVec2,
    /// The origin of rays leaving to the side the arriving ray came from (`Surface::leaving`).
    facing: DVec3,
    facing_above: bool,
    /// What the other side's origin is made from, on demand.
    frame: SpawnFrame,
}

/// The shape's point, normal and error frame, and the instance's transform: the origins of new
/// rays are made from these.
#[derive(Debug, Clone, Copy)]
struct SpawnFrame {
    n: DVec3,
    anchor: DVec3,
    size: f64,
    to_world: DAffine3,
    /// The magnitudes of the point's transform products (`transform_terms`), both sides'.
    terms: DVec3,
    /// The scene's `offset_size`, for the world step near the origin.
    world_size: f64,
}

impl Surface {
    /// The origin of a new ray leaving above the surface (the side the geometric normal points
    /// to) or below it. Nearly every new ray (reflections, shadow rays to lights in front) leaves
    /// to the side the arriving ray came from, made at once; the other side is made when asked,
    /// by the same operations, so the origin is the same bits either way.
    pub fn leaving(&self, above: bool) -> DVec3 {
        if above == self.facing_above {
            self.facing
        } else {
            origin_on_side(
                self.point,
                self.local,
                self.geometric_normal,
                &self.frame,
                above,
            )
        }
    }
}

/// The origin of rays leaving the world point `point` (the shape's point `p`) above or below.
fn origin_on_side(point: DVec3, p: DVec3, normal: DVec3, f: &SpawnFrame, above: bool) -> DVec3 {
    let side = if above { 1.0 } else { -1.0 };
    let shape = f
        .to_world
        .transform_point3(offset_in_frame(p, side * f.n, f.anchor, f.size));
    spawn_point(point, side * normal, shape, f.terms, f.world_size)
}

pub fn surface_at(scene: &Scene, ray: &Ray, hit: &HitRecord) -> Surface {
    let inst = &scene.instances[hit.instance as usize];
    let (o, d) = object_ray(inst, ray);
    let p = o + hit.t * d;
    // The point is rebuilt from the surface itself (Wächter & Binder): o + t·d carries an error
    // relative to the ray origin, which the ULP offset, relative to the point, cannot cover.
    // Each shape also gives the frame its point's error follows: (anchor, power-of-two size).
    let mut uv = DVec2::ZERO;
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
            (
                on,
                normal,
                normal,
                point,
                plane_frame_size(&inst.transform, on, on - point, normal),
            )
        }
        Shape::Mesh { mesh } => {
            let mesh = &scene.meshes[mesh as usize];
            let tri = mesh.triangles()[hit.primitive as usize];
            let [v0, v1, v2] = tri.map(|v| mesh.positions()[v as usize]);
            let b0 = 1.0 - hit.b1 - hit.b2;
            let ng = cross_direction(v1 - v0, v2 - v0);
            let ns = match mesh.normals() {
                Some(n) => {
                    let [n0, n1, n2] = tri.map(|v| n[v as usize]);
                    b0 * n0 + hit.b1 * n1 + hit.b2 * n2
                }
                None => ng,
            };
            if let Some(t) = mesh.uvs() {
                let [t0, t1, t2] = tri.map(|v| t[v as usize]);
                uv = b0 * t0 + hit.b1 * t1 + hit.b2 * t2;
            }
            let root = &mesh.bvh()[0];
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
    let geometric_normal = inst
        .transform
        .unit_normal_to_world(ng)
        .unwrap_or(DVec3::NAN);
    let ns = inst
        .transform
        .unit_normal_to_world(ns)
        .unwrap_or(DVec3::ZERO);
    let to_world = inst.transform.object_to_world();
    // The point errs by its world coordinates' rounding and by its shape's: a point of a sphere of
    // radius 1e6 errs by 1e6 × ε however near the origin it lies. Where the shape's frame needs
    // the larger step, it is taken first (in object space), then the world one; else the world
    // one alone, since every extra step moves shadow edges.
    let point = to_world.transform_point3(p);
    let frame = SpawnFrame {
        n: unit(ng).unwrap_or(DVec3::ZERO),
        anchor,
        size,
        to_world,
        terms: transform_terms(&to_world, p),
        world_size: scene.offset_size(),
    };
    let facing_above = geometric_normal.dot(ray.dir) <= 0.0;
    Surface {
        point,
        local: p,
        uv,
        facing: origin_on_side(point, p, geometric_normal, &frame, facing_above),
        facing_above,
        frame,
        geometric_normal,
        shading_normal: if ns == DVec3::ZERO {
            geometric_normal
        } else {
            ns
        },
    }
}

/// The least size of a plane's error frame, as a share of the largest |dᵢ| of its point's `d`
/// from the plane's: it keeps the point's coordinates in the frame finite (2⁶⁰ holds in f32).
pub const PLANE_FRAME_FLOOR: f64 = 1.0 / (1u64 << 60) as f64;

/// The power-of-two size of the error frame of `on`, projected onto a plane at `d` from its point
/// (unit normal `n`) and placed by `t`. Along the normal, the projection errs by the rounding of
/// `d`'s products, Σ |dᵢ nᵢ|, and the point taken to the world by that of the transform's
/// products, |M⁻ᵀn|ᵀ |M| |on| in object units (Σ |onᵢ nᵢ| under a uniform scale; more where the
/// transform stretches and turns): not by the distance, for along an axis the projection is
/// exact however far the point lies. Where that is 0, the least normal f64: no step of its own.
fn plane_frame_size(t: &Transform, on: DVec3, d: DVec3, n: DVec3) -> f64 {
    let placed = t
        .normal_to_world(n)
        .abs()
        .dot(abs_products(&t.object_to_world().matrix3, on));
    let d = d.abs();
    let along = (d.dot(n.abs()) + placed).max(d.max_element() * PLANE_FRAME_FLOOR);
    if along > 0.0 {
        power_of_two_near(along)
    } else {
        f64::MIN_POSITIVE
    }
}

/// `point` offset along `n` in world space, from `shape` (the point offset in its shape's frame)
/// when that moved it farther than the plain world step; `terms`, the magnitudes of the point's
/// transform products, may lengthen either step (compared with the longer one, the shape's step
/// could lose where it won before).
pub fn spawn_point(point: DVec3, n: DVec3, shape: DVec3, terms: DVec3, world_size: f64) -> DVec3 {
    let world = offset_near_origin(point, n, world_size);
    if (shape - point).length_squared() > (world - point).length_squared() {
        let plain = offset_near_origin(shape, n, world_size);
        offset_from_terms(shape, n, terms, plain, world_size)
    } else {
        offset_from_terms(point, n, terms, world, world_size)
    }
}

/// The magnitudes |M| |p| + |t| that M p + t sums per coordinate: where they exceed the result
/// (a huge box's face seen near the camera, its origin far), it rounds by their ULPs.
fn transform_terms(m: &DAffine3, p: DVec3) -> DVec3 {
    abs_products(&m.matrix3, p) + m.translation.abs()
}

/// |M| |p|: the magnitudes of the products M p sums per coordinate.
fn abs_products(m: &DMat3, p: DVec3) -> DVec3 {
    DMat3::from_cols(m.x_axis.abs(), m.y_axis.abs(), m.z_axis.abs()) * p.abs()
}
