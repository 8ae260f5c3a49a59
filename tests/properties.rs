//! Properties of hits and ray origins, for random shapes from 1e-6 to 1e6 in size and position.
//! - A hit point lies on its surface within 16 ε of the magnitudes involved (ε = f64 epsilon): for
//!   a sphere | |p − c| − r | ≤ 16 ε (|c| + r); for a plane or a triangle the distance to its plane
//!   is ≤ 16 ε (|p| + |a point of it|); on a box the face coordinate is exact.
//! - A ray leaving through the spawn origin never re-hits its own surface: none at all outwards
//!   from a convex shape or from a plane or triangle, even at a grazing 1e-6 rad; and inwards
//!   through a sphere it meets only the far side, where the chord ends (up to the offset).

mod common;
use glam::DVec3;
use proptest::prelude::*;
use traco::cpu::shade::spawn_origin;
use traco::cpu::surface::surface_at;
use traco::cpu::traverse::{closest_hit, new_bvh_stack};
use traco::geometry::Ray;
use traco::scene::Scene;

const EPS: f64 = f64::EPSILON;

fn v(p: DVec3) -> String {
    format!("[{:?}, {:?}, {:?}]", p.x, p.y, p.z)
}

/// One shape of kind `k` and size `s` about `c`, seen by a camera far enough away.
fn one_shape(k: u8, c: DVec3, s: f64) -> Scene {
    let body = match k {
        0 => format!("type = \"sphere\"\ncenter = {}\nradius = {s:?}", v(c)),
        1 => format!(
            "type = \"box\"\nmin = {}\nmax = {}",
            v(c - DVec3::new(s, 0.5 * s, 0.7 * s)),
            v(c + DVec3::new(0.8 * s, s, 0.6 * s))
        ),
        2 => format!(
            "type = \"plane\"\npoint = {}\nnormal = [0.3, 1.0, -0.2]",
            v(c)
        ),
        _ => format!(
            "type = \"mesh\"\nmesh = \"t\"\n[meshes.t]\npositions = [{}, {}, {}]\ntriangles = [[0, 1, 2]]",
            v(c + DVec3::new(-s, -0.5 * s, 0.2 * s)),
            v(c + DVec3::new(s, -0.4 * s, -0.3 * s)),
            v(c + DVec3::new(0.1 * s, s, 0.1 * s))
        ),
    };
    common::scene(&format!(
        "[camera]\nposition = {}\nlook_at = {}\n[[objects]]\n{body}\n",
        v(c + DVec3::new(0.0, 0.0, 10.0 * s)),
        v(c)
    ))
}

fn unit(a: [f64; 3]) -> DVec3 {
    DVec3::from_array(a).normalize_or(DVec3::Y)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 3000, ..ProptestConfig::default() })]

    #[test]
    fn hit_points_lie_on_the_surface_and_spawned_rays_do_not_rehit_it(
        k in 0u8..4,
        size_exp in -6i32..=6,
        offset_exp in -6i32..=6,
        far in any::<bool>(),
        centre_dir in prop::array::uniform3(-1.0f64..1.0),
        from in prop::array::uniform3(-1.0f64..1.0),
        aim in prop::array::uniform3(-0.9f64..0.9),
        leave in prop::array::uniform3(-1.0f64..1.0),
        grazing in any::<bool>(),
    ) {
        let s = 10f64.powi(size_exp);
        let c = if far { unit(centre_dir) * 10f64.powi(offset_exp) } else { DVec3::ZERO };
        let scene = one_shape(k, c, s);
        // Aim at a point near the shape's middle from 3 sizes away.
        let target = c + DVec3::from_array(aim) * s * 0.5;
        let origin = target + unit(from) * 3.0 * s;
        let ray = Ray { origin, dir: (target - origin).normalize() };
        let mut stack = new_bvh_stack();
        let hit = closest_hit(&scene, &ray, f64::INFINITY, &mut stack);
        prop_assume!(hit.is_some());
        let surface = surface_at(&scene, &ray, &hit.unwrap());
        let p = surface.point;
        let n = surface.geometric_normal;
        match scene.instances[0].shape {
            traco::scene::Shape::Sphere { center, radius } => {
                let err = ((p - center).length() - radius).abs();
                prop_assert!(err <= 16.0 * EPS * (center.length() + radius), "sphere: off by {err:e}");
            }
            traco::scene::Shape::Box { min, max } => {
                let on_face = (0..3).any(|a| p[a] == min[a] || p[a] == max[a]);
                prop_assert!(on_face, "box: {p} is on no face of {min} {max}");
            }
            traco::scene::Shape::Plane { point, normal } => {
                let err = (p - point).dot(normal.normalize()).abs();
                prop_assert!(err <= 16.0 * EPS * (p.length() + point.length()), "plane: off by {err:e}");
            }
            traco::scene::Shape::Mesh { mesh } => {
                let m = &scene.meshes[mesh as usize];
                let [a, b, d] = m.triangles()[0].map(|i| m.positions()[i as usize]);
                let err = (p - a).dot((b - a).cross(d - a).normalize()).abs();
                prop_assert!(err <= 16.0 * EPS * (p.length() + a.length()), "triangle: off by {err:e}");
            }
        }
        // Leave outwards: anywhere in the hemisphere, or grazing at 1e-6 rad.
        let tangent = unit(leave).reject_from(n).normalize_or(n.any_orthonormal_vector());
        let out = if grazing {
            (tangent + 1e-6 * n).normalize()
        } else {
            (unit(leave) * n.dot(unit(leave)).signum()).normalize()
        };
        prop_assume!(out.dot(n) > 0.0);
        let again = closest_hit(&scene, &Ray { origin: spawn_origin(&surface, out), dir: out }, f64::INFINITY, &mut stack);
        prop_assert!(again.is_none(), "re-hit at t = {:e} leaving outwards", again.unwrap().t);
        // Leave inwards: open surfaces are never met again; a sphere only at its far side.
        let inward = (-out + -0.2 * n).normalize();
        let inside = closest_hit(&scene, &Ray { origin: spawn_origin(&surface, inward), dir: inward }, f64::INFINITY, &mut stack);
        match (k, inside) {
            (0, Some(h)) => {
                // The far side, at the chord's length, up to the origin's offset (≤ 2 × 256 ULPs
                // of the point on each axis) and the chord's own rounding.
                let chord = 2.0 * s * (-inward.dot(n));
                let slack = 1e-6 * chord + 4096.0 * EPS * (c.length() + s);
                prop_assert!((h.t - chord).abs() <= slack, "sphere: chord {chord:e}, hit at {:e}", h.t);
            }
            (0, None) => prop_assert!(false, "a ray into a sphere must leave it"),
            (2 | 3, Some(h)) => prop_assert!(false, "re-hit at t = {:e} leaving inwards", h.t),
            _ => {}
        }
    }
}
