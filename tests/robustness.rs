//! Numerical stability: the showcase moved to other scales and far from the origin must render
//! as the original.

mod common;
use glam::{DAffine3, DVec3};
use traco::compare::compare;
use traco::film::Film;
use traco::scene::{Falloff, Scene, Transform};

/// The scene with every position mapped by x ↦ s·x + t; inverse-square lights are brightened by s²
/// so that the image stays the same.
fn moved(scene: &Scene, s: f64, t: DVec3) -> Scene {
    let w = DAffine3::from_translation(t) * DAffine3::from_scale(DVec3::splat(s));
    let mut out = scene.clone();
    for inst in &mut out.instances {
        inst.transform = Transform::new(w * inst.transform.object_to_world).expect("invertible");
    }
    out.camera.position = w.transform_point3(out.camera.position);
    out.camera.look_at = w.transform_point3(out.camera.look_at);
    for l in &mut out.lights {
        l.position = w.transform_point3(l.position);
        if l.falloff == Falloff::InverseSquare {
            l.emission *= s * s;
        }
    }
    out
}

/// Scale s and translation t of the showcase.
const CASES: [(f64, DVec3); 6] = [
    (1e-4, DVec3::ZERO),
    (1e-2, DVec3::ZERO),
    (1e2, DVec3::ZERO),
    (1e4, DVec3::ZERO),
    (1.0, DVec3::splat(1e3)),
    (1.0, DVec3::splat(1e5)),
];

#[test]
fn the_cpu_path_is_invariant_under_scale_and_translation() {
    let original = common::load_small(&common::repo().join("scenes/showcase.toml"), 120);
    let reference = common::cpu(&original);
    for (s, t) in CASES {
        let c = compare(&reference, &common::cpu(&moved(&original, s, t)));
        eprintln!("cpu scale {s:e} translate {:e}: {c}", t.x);
        assert!(c.share_within() >= 0.995, "scale {s:e}, translate {t}: {c}");
        assert_eq!(c.non_finite_test, 0);
    }
}

/// The same cases on the GPU. It works in f32 in a view frame (camera at the origin, the scene
/// scaled by a power of two to a size near 1), so neither translation nor scale costs precision.
#[test]
fn the_gpu_path_is_invariant_under_scale_and_translation() {
    let original = common::load_small(&common::repo().join("scenes/showcase.toml"), 120);
    let reference = common::cpu(&original);
    for (s, t) in CASES {
        let c = compare(&reference, &common::gpu(&moved(&original, s, t)));
        eprintln!("gpu scale {s:e} translate {:e}: {c}", t.x);
        assert_eq!(c.non_finite_test, 0, "scale {s:e}, translate {t}");
        assert!(c.share_within() >= 0.995, "scale {s:e}, translate {t}: {c}");
    }
}

/// Pixels of `test` darker than `reference` by more than 10 % and by more than 1/255 in a channel.
fn darker_pixels(reference: &Film, test: &Film) -> usize {
    reference
        .pixels
        .iter()
        .zip(&test.pixels)
        .filter(|(r, t)| (0..3).any(|c| r[c] - t[c] > (0.1 * r[c]).max(1.0 / 255.0)))
        .count()
}

fn unshadowed(scene: &Scene) -> Scene {
    let mut s = scene.clone();
    s.render.shadows = false;
    s
}

fn grazing(name: &str) -> Scene {
    let path = format!("scenes/stress/grazing-{name}.toml");
    common::load_small(&common::repo().join(path), 160)
}

/// Each grazing scene holds one convex shape, which cannot shadow itself where it faces a light:
/// rendered with shadow rays it must match the render without them. A darker pixel is acne.
#[test]
fn grazing_lights_cause_no_acne_on_either_path() {
    for name in ["plane", "sphere", "box", "mesh"] {
        let scene = grazing(name);
        let reference = common::cpu(&unshadowed(&scene));
        let cpu = darker_pixels(&reference, &common::cpu(&scene));
        let gpu = common::gpu(&scene);
        let gpu_own = darker_pixels(&common::gpu(&unshadowed(&scene)), &gpu);
        let gpu_vs_f64 = darker_pixels(&reference, &gpu);
        eprintln!(
            "acne {name}: cpu {cpu} px, gpu {gpu_own} px (against the f64 reference {gpu_vs_f64} px) of {}",
            reference.pixels.len()
        );
        assert_eq!(cpu, 0, "{name}: acne on the CPU path");
        assert_eq!(gpu_own, 0, "{name}: acne on the GPU path");
    }
}

#[test]
fn the_acne_count_sees_a_real_shadow() {
    let mut scene = grazing("sphere");
    let reference = common::cpu(&unshadowed(&scene));
    assert_eq!(darker_pixels(&reference, &common::cpu(&scene)), 0);
    // A second sphere between the first and one of its lights.
    let mut blocker = scene.instances[0];
    blocker.transform = Transform::new(DAffine3::from_scale_rotation_translation(
        DVec3::splat(0.5),
        glam::DQuat::IDENTITY,
        DVec3::new(3.0, 0.0, 0.0),
    ))
    .unwrap();
    scene.instances.push(blocker);
    let reference = common::cpu(&unshadowed(&scene));
    assert!(darker_pixels(&reference, &common::cpu(&scene)) > 100);
}
