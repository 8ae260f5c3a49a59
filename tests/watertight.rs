//! Watertightness: rays from inside closed meshes, many aimed exactly at shared edges and
//! vertices, must all hit the mesh, on both paths.

mod common;
use glam::{DAffine3, DVec3};
use traco::cpu::traverse::{closest_hit, new_bvh_stack};
use traco::geometry::Ray;
use traco::rng::SplitMix64 as Rng;
use traco::scene::Scene;

const RAYS: usize = 1_000_000;

/// A scene holding one mesh, seen from a camera at the origin (so the GPU's camera-relative frame
/// is the world frame).
fn mesh_scene(mesh: &str, transform: &str) -> Scene {
    common::scene(&format!(
        "{}[meshes.m]\n{mesh}\n[[objects]]\ntype = \"mesh\"\nmesh = \"m\"\ntransform = {transform}\n",
        common::camera("[0.0, 0.0, 0.0]", "[0.0, 0.0, -1.0]")
    ))
}

fn cube() -> String {
    common::box_mesh(DVec3::splat(-1.0), DVec3::ONE)
}

/// A closed cylinder of 1,000 sides: slivers 0.006 wide and 2 long on the side, and fans of
/// 1,000 needles meeting at each cap's centre.
fn thin_cylinder() -> String {
    let n = 1000u32;
    let mut p = Vec::new();
    for y in [-1.0, 1.0] {
        for i in 0..n {
            let a = std::f64::consts::TAU * i as f64 / n as f64;
            p.push(DVec3::new(a.cos(), y, a.sin()));
        }
    }
    p.push(DVec3::new(0.0, -1.0, 0.0));
    p.push(DVec3::new(0.0, 1.0, 0.0));
    let mut t = Vec::new();
    for i in 0..n {
        let j = (i + 1) % n;
        t.push([i, j, n + j]);
        t.push([i, n + j, n + i]);
        t.push([2 * n, j, i]);
        t.push([2 * n + 1, n + i, n + j]);
    }
    common::inline_mesh(&p, &t)
}

/// The closed meshes, with a radius inside which every origin lies.
fn cases() -> Vec<(&'static str, Scene, f64)> {
    vec![
        ("cube", mesh_scene(&cube(), "[]"), 0.9),
        ("icosphere", mesh_scene("icosphere = 4", "[]"), 0.9),
        ("thin cylinder", mesh_scene(&thin_cylinder(), "[]"), 0.9),
        (
            "icosphere, turned and scaled",
            mesh_scene(
                "icosphere = 3",
                "[ { scale = [3.0, 0.5, 1.5] }, { rotate = { axis = [1.0, 2.0, 3.0], degrees = 37.0 } }, { translate = [0.25, -0.5, 1.0] } ]",
            ),
            0.4,
        ),
    ]
}

/// Origins inside the mesh (a scaled ball about its object-space origin); a third of the rays
/// aim exactly at a vertex, a third at a point of an edge, a third in a random direction.
fn rays(scene: &Scene, inside: f64, seed: u64, count: usize) -> Vec<(DVec3, DVec3)> {
    let mesh = &scene.meshes[0];
    let to_world: DAffine3 = scene.instances[0].transform.object_to_world();
    let world: Vec<DVec3> = mesh
        .positions()
        .iter()
        .map(|&p| to_world.transform_point3(p))
        .collect();
    let mut rng = Rng(seed);
    (0..count)
        .map(|i| {
            let ball = loop {
                let v = DVec3::new(rng.unit(), rng.unit(), rng.unit()) * 2.0 - 1.0;
                if v.length_squared() <= 1.0 {
                    break v * inside;
                }
            };
            let o = to_world.transform_point3(ball);
            let tri = mesh.triangles()[rng.below(mesh.triangles().len())];
            let k = rng.below(3);
            let target = match i % 3 {
                0 => world[tri[k] as usize],
                1 => {
                    let (a, b) = (world[tri[k] as usize], world[tri[(k + 1) % 3] as usize]);
                    a + (b - a) * rng.unit()
                }
                _ => o + DVec3::new(rng.unit(), rng.unit(), rng.unit()) * 2.0 - 1.0,
            };
            (o, target - o)
        })
        .collect()
}

fn cpu_escapes(scene: &Scene, rays: &[(DVec3, DVec3)]) -> usize {
    let mut stack = new_bvh_stack();
    rays.iter()
        .filter(|&&(origin, dir)| {
            closest_hit(scene, &Ray { origin, dir }, f64::INFINITY, &mut stack)
                .is_none_or(|h| !(h.t > 0.0 && h.t.is_finite()))
        })
        .count()
}

fn gpu_escapes(scene: &Scene, rays: &[(DVec3, DVec3)]) -> usize {
    escapes_on_the_gpu(scene, rays, false)
}

/// `hardware`: the meshes through the adapter's ray queries (`--traversal hardware`).
fn escapes_on_the_gpu(scene: &Scene, rays: &[(DVec3, DVec3)], hardware: bool) -> usize {
    let gpu = traco::gpu::Gpu::get(None).expect("a GPU adapter (lavapipe in CI)");
    // In f32, aimed from the rounded origin at the rounded target: the aim stays exact.
    let rays: Vec<([f32; 3], [f32; 3])> = rays
        .iter()
        .map(|&(o, d)| {
            let (o, t) = (o.as_vec3(), (o + d).as_vec3());
            (o.to_array(), (t - o).to_array())
        })
        .collect();
    let hits = traco::gpu::probe::closest_hits(&gpu, scene, &rays, hardware).expect("probe");
    hits.iter()
        .filter(|h| !h.is_some_and(|t| t > 0.0 && t.is_finite()))
        .count()
}

#[test]
fn no_ray_escapes_a_closed_mesh_on_the_cpu_path() {
    for (i, (name, scene, inside)) in cases().into_iter().enumerate() {
        let escapes = cpu_escapes(&scene, &rays(&scene, inside, i as u64, RAYS));
        eprintln!("watertight cpu {name}: {escapes} escapes of {RAYS} rays");
        assert_eq!(escapes, 0, "{name}");
    }
}

#[test]
fn no_ray_escapes_a_closed_mesh_on_the_gpu_path() {
    for (i, (name, scene, inside)) in cases().into_iter().enumerate() {
        let escapes = gpu_escapes(&scene, &rays(&scene, inside, i as u64, RAYS));
        eprintln!("watertight gpu {name}: {escapes} escapes of {RAYS} rays");
        assert_eq!(escapes, 0, "{name}");
    }
}

/// The adapter's ray queries: their watertightness is the driver's, so the escapes are counted
/// by kind of ray and compared with the kernel's own walk (none). Measured on Mesa 25.0.7's
/// lavapipe: rays aimed exactly at a vertex or an edge escape (2 % of them on the cube), rays in
/// random directions never (docs/ARCHITECTURE.md, "Hardware traversal").
#[test]
fn escapes_through_ray_queries_are_counted_against_the_software_walk() {
    for (i, (name, scene, inside)) in cases().into_iter().enumerate() {
        let rays = rays(&scene, inside, i as u64, RAYS);
        assert_eq!(escapes_on_the_gpu(&scene, &rays, false), 0, "{name}");
        // Every third ray is aimed at a vertex, an edge, anywhere (see `rays`).
        let class =
            |k: usize| -> Vec<(DVec3, DVec3)> { rays.iter().skip(k).step_by(3).copied().collect() };
        let [vertex, edge, random] = [0, 1, 2].map(|k| escapes_on_the_gpu(&scene, &class(k), true));
        eprintln!(
            "watertight ray queries {name}: {vertex} of the rays at vertices, {edge} at edges, {random} of the random ones escape ({} each)",
            RAYS / 3
        );
        assert_eq!(random, 0, "{name}: random rays escaped");
        assert!(vertex + edge < RAYS / 10, "{name}: {vertex} + {edge}");
    }
}

/// The count sees a hole: the cube without one of its twelve triangles lets rays out.
#[test]
fn rays_escape_through_a_missing_triangle_on_both_paths() {
    let cube = cube();
    let open = cube.replacen("[0, 2, 3], ", "", 1);
    assert_ne!(open, cube);
    let scene = mesh_scene(&open, "[]");
    let rays = rays(&scene, 0.9, 7, 30_000);
    let (cpu, gpu) = (cpu_escapes(&scene, &rays), gpu_escapes(&scene, &rays));
    let hardware = escapes_on_the_gpu(&scene, &rays, true);
    eprintln!(
        "open cube: cpu {cpu}, gpu {gpu}, ray queries {hardware} escapes of {}",
        rays.len()
    );
    assert!(
        cpu > 300 && gpu > 300 && hardware > 300,
        "cpu {cpu}, gpu {gpu}, ray queries {hardware}"
    );
}
