//! The BVHs (per mesh and over instances) find exactly what testing everything finds.

mod common;
use glam::DVec3;
use proptest::prelude::*;
use traco::cpu::shadows::shadow_transmittance;
use traco::cpu::traverse::{
    closest_hit, intersect_mesh, intersect_mesh_brute_force, new_bvh_stack,
};
use traco::geometry::Ray;
use traco::scene::Scene;

fn icosphere() -> traco::scene::Mesh {
    let s = common::scene(
        &(common::camera("[0.0, 0.0, 5.0]", "[0.0, 0.0, 0.0]")
            + "[meshes.ball]\nfile = \"meshes/icosphere.obj\"\n\
               [[objects]]\ntype = \"mesh\"\nmesh = \"ball\"\n"),
    );
    s.meshes[0].clone()
}

fn crowd() -> (Scene, Scene) {
    let with = common::crowd();
    let mut without = with.clone();
    without.render.bvh = false;
    assert!(with.uses_tlas() && !without.uses_tlas());
    (with, without)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn bvh_closest_hit_equals_brute_force(
        o in prop::array::uniform3(-3.0f64..3.0),
        d in prop::array::uniform3(-1.0f64..1.0),
        t_max in prop_oneof![Just(f64::INFINITY), 0.1f64..6.0],
    ) {
        let mesh = icosphere();
        let (o, d) = (DVec3::from_array(o), DVec3::from_array(d));
        prop_assume!(d.length() > 1e-3);
        let a = intersect_mesh(&mesh, o, d, t_max, true, &mut new_bvh_stack().mesh);
        let b = intersect_mesh_brute_force(&mesh, o, d, t_max);
        let c = intersect_mesh(&mesh, o, d, t_max, false, &mut new_bvh_stack().mesh);
        let key = |h: Option<traco::cpu::traverse::HitRecord>| h.map(|h| (h.t, h.primitive, h.b1, h.b2));
        prop_assert_eq!(key(a), key(b));
        prop_assert_eq!(key(c), key(b));
    }
}

#[test]
fn the_top_level_bvh_finds_the_brute_force_hit_and_shadow() {
    let (with, without) = crowd();
    let mut stack = new_bvh_stack();
    let (mut hits, mut partial_shadows) = (0, 0);
    for i in 0..20_000u32 {
        let h = |k: u32| {
            traco::cpu::sampler::unit_f32(traco::cpu::sampler::random_u32(i, k, 11, 0)) as f64
        };
        let origin = DVec3::new(h(0) - 0.5, h(1) - 0.5, h(2) - 0.5) * 20.0;
        let dir = DVec3::new(h(3) - 0.5, h(4) - 0.5, h(5) - 0.5);
        if dir.length() < 1e-3 {
            continue;
        }
        let ray = Ray { origin, dir };
        let key = |h: Option<traco::cpu::traverse::HitRecord>| {
            h.map(|h| (h.t, h.instance, h.primitive, h.b1, h.b2))
        };
        let a = key(closest_hit(&with, &ray, f64::INFINITY, &mut stack));
        let b = key(closest_hit(&without, &ray, f64::INFINITY, &mut stack));
        assert_eq!(a, b, "ray {i}");
        hits += a.is_some() as u32;
        let target = origin + dir * 30.0;
        let sa = shadow_transmittance(&with, origin, target, &mut stack);
        let sb = shadow_transmittance(&without, origin, target, &mut stack);
        assert_eq!(
            sa.to_bits(),
            sb.to_bits(),
            "shadow ray {i}: {sa} against {sb}"
        );
        partial_shadows += (sa > 0.0 && sa < 1.0) as u32;
    }
    // The rays must have met the crowd, and light through glass, for the test to mean anything.
    assert!(
        hits > 10_000 && partial_shadows > 1_000,
        "{hits} hits, {partial_shadows} partial shadows"
    );
}

#[test]
fn every_shipped_scene_renders_the_same_bits_without_the_bvhs() {
    for path in common::shipped_scenes() {
        let mut scene = common::load_small(&path, 40);
        if scene.triangle_count() > 100_000 {
            // Brute force over a million triangles: a few rays are enough.
            scene = common::load_small(&path, 8);
        }
        let mut brute = scene.clone();
        brute.render.bvh = false;
        let (a, b) = (common::cpu(&scene), common::cpu(&brute));
        let differ = common::differing_pixels(&a, &b);
        assert_eq!(differ, 0, "{}: {differ} pixels differ", path.display());
    }
}

#[test]
fn the_comparison_sees_a_changed_scene() {
    // Negative control: the bit-for-bit check above rejects a scene with one instance moved.
    let (with, _) = crowd();
    let mut moved = with.clone();
    moved.render.bvh = false;
    let last = moved.instances.len() - 1;
    moved.instances[last].transform =
        traco::scene::Transform::new(glam::DAffine3::from_translation(DVec3::new(0.0, 0.0, 9.0)))
            .unwrap();
    let small = |s: &Scene| {
        let mut s = s.clone();
        s.render.width = 48;
        s.render.height = 48;
        common::cpu(&s)
    };
    let (a, b) = (small(&with), small(&moved));
    let differ = common::differing_pixels(&a, &b);
    assert!(differ > 0, "moving an instance changed no pixel");
}

#[test]
fn rays_from_inside_always_hit() {
    let mesh = icosphere();
    for i in 0..10_000u32 {
        let h = |k: u32| {
            traco::cpu::sampler::unit_f32(traco::cpu::sampler::random_u32(i, k, 5, 0)) as f64
        };
        let d = DVec3::new(h(0) - 0.5, h(1) - 0.5, h(2) - 0.5);
        let o = DVec3::new(h(3) - 0.5, h(4) - 0.5, h(5) - 0.5) * 0.5;
        if d.length() < 1e-6 {
            continue;
        }
        assert!(
            intersect_mesh(&mesh, o, d, f64::INFINITY, true, &mut new_bvh_stack().mesh).is_some(),
            "ray {i} escaped"
        );
    }
}
