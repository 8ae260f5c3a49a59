//! The mesh BVH finds exactly what testing every triangle finds.

mod common;
use glam::DVec3;
use proptest::prelude::*;
use traco::cpu::intersect::{intersect_mesh, intersect_mesh_brute_force, new_bvh_stack};

fn icosphere() -> traco::scene::Mesh {
    let s = common::scene(
        "[camera]\nposition = [0.0, 0.0, 5.0]\nlook_at = [0.0, 0.0, 0.0]\n[meshes.ball]\nfile = \"meshes/icosphere.obj\"\n\
         [[objects]]\ntype = \"mesh\"\nmesh = \"ball\"\n",
    );
    s.meshes[0].clone()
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
        let a = intersect_mesh(&mesh, o, d, t_max, &mut new_bvh_stack());
        let b = intersect_mesh_brute_force(&mesh, o, d, t_max);
        prop_assert_eq!(a.map(|h| (h.t, h.primitive)), b.map(|h| (h.t, h.primitive)));
    }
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
            intersect_mesh(&mesh, o, d, f64::INFINITY, &mut new_bvh_stack()).is_some(),
            "ray {i} escaped"
        );
    }
}
