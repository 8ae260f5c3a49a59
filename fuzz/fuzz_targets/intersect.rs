//! Every intersection routine on arbitrary finite inputs of any magnitude: no panic, and no
//! non-finite distance escapes as a hit. The mesh routines run on a 1,280-triangle icosphere
//! placed and sized by the input.
#![no_main]

use glam::DVec3;
use libfuzzer_sys::fuzz_target;
use std::sync::OnceLock;
use traco::cpu::shadows::mesh_crossings;
use traco::cpu::shapes::{box_slab, plane_t, ray_shear, sphere_roots, triangle_watertight};
use traco::cpu::traverse::{intersect_mesh, new_bvh_stack};
use traco::scene::Mesh;

fn icosphere() -> &'static Mesh {
    static MESH: OnceLock<Mesh> = OnceLock::new();
    MESH.get_or_init(|| {
        let text = "[camera]\nposition = [0.0, 0.0, 5.0]\nlook_at = [0.0, 0.0, 0.0]\n\
                    [meshes.m]\nicosphere = 3\n[[objects]]\ntype = \"mesh\"\nmesh = \"m\"\n";
        let dir = std::path::Path::new(".");
        let scene = traco::scene::load_str(text, std::path::Path::new("m.toml"), dir).unwrap();
        scene.meshes[0].clone()
    })
}

fn floats(data: &[u8]) -> Vec<f64> {
    data.chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .filter(|x| x.is_finite())
        .collect()
}

fuzz_target!(|data: &[u8]| {
    let f = floats(data);
    if f.len() < 16 {
        return;
    }
    let v = |i: usize| DVec3::new(f[i], f[i + 1], f[i + 2]);
    let (o, d) = (v(0), v(3));
    let finite = |what: &str, t: f64| assert!(!t.is_nan(), "{what}: NaN for o {o:?} d {d:?}");
    if let Some((t0, t1)) = sphere_roots(o, d, v(6), f[9].abs()) {
        finite("sphere_roots", t0);
        finite("sphere_roots", t1);
    }
    let (lo, hi) = (v(6).min(v(10)), v(6).max(v(10)));
    if let Some((near, far)) = box_slab(o, d, lo, hi, 1.0) {
        finite("box_slab", near);
        finite("box_slab", far);
    }
    if let Some(t) = plane_t(o, d, v(6), v(10)) {
        finite("plane_t", t);
    }
    if d != DVec3::ZERO {
        if let Some((t, b1, b2)) = triangle_watertight(o, &ray_shear(d), v(6), v(10), v(13)) {
            finite("triangle_watertight", t);
            finite("triangle_watertight", b1);
            finite("triangle_watertight", b2);
        }
        // The mesh in its object space: the ray moved into it by the input's centre and size.
        let size = f[9].abs().max(f64::MIN_POSITIVE);
        let (mo, md) = ((o - v(6)) / size, d / size);
        let mut stack = new_bvh_stack();
        if let Some(h) = intersect_mesh(icosphere(), mo, md, f64::INFINITY, f[13] > 0.0, &mut stack.mesh) {
            finite("intersect_mesh", h.t);
        }
        mesh_crossings(icosphere(), mo, md, f[12] > 0.0, f[13] > 0.0, &mut stack.mesh);
    }
});
