//! Sampling: convergence of the grid sampler, and images that depend on nothing but scene and seed.

mod common;
use common::{cpu, cpu_threads, scene};
use traco::film::Film;

fn edges(samples: u32, sampler: &str, seed: u32) -> traco::scene::Scene {
    scene(&format!(
        r#"
[render]
width = 40
height = 30
samples = {samples}
sampler = "{sampler}"
seed = {seed}
background = [0.0, 0.0, 0.0]

[camera]
position = [0.0, 0.0, 4.0]
look_at = [0.0, 0.0, 0.0]
fov = 50.0

[[lights]]
position = [2.0, 2.0, 5.0]

[materials.m]
ambient = 0.2
diffuse = 0.8

[[objects]]
type = "sphere"
center = [0.0, 0.0, 0.0]
radius = 1.0
material = "m"

[[objects]]
type = "box"
min = [-1.8, -1.2, -1.0]
max = [-1.0, 1.3, -0.5]
material = "m"
transform = [{{ rotate_z = 17.0 }}]
"#
    ))
}

fn rmse(a: &Film, b: &Film) -> f64 {
    let sum: f64 = a
        .pixels
        .iter()
        .zip(&b.pixels)
        .flat_map(|(p, q)| (0..3).map(move |i| (p[i] as f64 - q[i] as f64).powi(2)))
        .sum();
    (sum / (3.0 * a.pixels.len() as f64)).sqrt()
}

#[test]
fn grid_sampler_error_falls_as_samples_grow() {
    let reference = cpu(&edges(64, "grid", 0));
    let errors: Vec<f64> = [1, 4, 16]
        .iter()
        .map(|&n| rmse(&cpu(&edges(n, "grid", 0)), &reference))
        .collect();
    assert!(
        errors[0] > errors[1] && errors[1] > errors[2],
        "errors {errors:?}"
    );
    assert!(errors[2] < 0.5 * errors[0], "errors {errors:?}");
}

#[test]
fn the_image_does_not_depend_on_the_thread_count() {
    let s = edges(4, "uniform", 9);
    let one = cpu_threads(&s, Some(1));
    for threads in [2, 3, 7] {
        assert_eq!(
            cpu_threads(&s, Some(threads)).pixels,
            one.pixels,
            "{threads} threads"
        );
    }
}

#[test]
fn same_seed_same_image_other_seed_other_image() {
    for sampler in ["uniform", "stratified"] {
        let a = cpu(&edges(4, sampler, 1));
        assert_eq!(
            a.pixels,
            cpu(&edges(4, sampler, 1)).pixels,
            "{sampler}: not reproducible"
        );
        assert_ne!(
            a.pixels,
            cpu(&edges(4, sampler, 2)).pixels,
            "{sampler}: seed is ignored"
        );
    }
}
