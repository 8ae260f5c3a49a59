//! Sampling: convergence of the grid sampler, and images that depend on nothing but scene and seed.

mod common;
use common::{cpu, cpu_threads, scene};
use traco::compare::rmse;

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

fn rendered(s: &traco::scene::Scene) -> traco::RenderOutput {
    traco::render_cpu(s, &Default::default(), &|_| {}).expect("cpu render")
}

#[test]
fn the_adaptive_sampler_refines_edges_only_and_matches_full_stratified_sampling_there() {
    let full = rendered(&edges(16, "stratified", 5));
    let mut s = edges(16, "adaptive", 5);
    let pixels = (s.render.width * s.render.height) as u64;
    let refined = |o: &traco::RenderOutput| (o.counts.camera - 4 * pixels) / 12;
    assert_eq!(full.counts.camera, 16 * pixels);
    // Threshold 0: every pixel that is not flat is refined, and a refined pixel traces exactly
    // the stratified pattern, so the image is the stratified one but for the order of the sums.
    s.render.adaptive_threshold = 0.0;
    let all = rendered(&s);
    let c = traco::compare::compare(&full.film, &all.film);
    assert!(c.share_within() >= 0.999, "{c}");
    assert!(
        refined(&all) < pixels,
        "the flat background was refined too"
    );
    // The default refines edges only: far fewer pixels, the image still close.
    s.render.adaptive_threshold = traco::scene::DEFAULT_ADAPTIVE_THRESHOLD;
    let adaptive = rendered(&s);
    assert!(
        refined(&adaptive) > pixels / 20 && refined(&adaptive) < refined(&all) * 2 / 3,
        "{} of {pixels} pixels refined ({} at threshold 0)",
        refined(&adaptive),
        refined(&all)
    );
    let c = traco::compare::compare(&full.film, &adaptive.film);
    assert!(c.share_within() >= 0.97, "{c}");
    assert_eq!(
        adaptive.film.pixels,
        rendered(&s).film.pixels,
        "not deterministic"
    );
    // Negative control: a threshold no contrast reaches refines nothing, and the comparison sees it.
    s.render.adaptive_threshold = 1.0;
    let coarse = rendered(&s);
    assert_eq!(coarse.counts.camera, 4 * pixels);
    let c = traco::compare::compare(&full.film, &coarse.film);
    assert!(
        c.share_within() < c_share(&full, &adaptive),
        "four samples passed for adaptive: {c}"
    );
}

fn c_share(a: &traco::RenderOutput, b: &traco::RenderOutput) -> f64 {
    traco::compare::compare(&a.film, &b.film).share_within()
}

#[test]
fn the_adaptive_sampler_needs_an_even_grid_and_stays_off_the_gpu() {
    let mut s = edges(16, "adaptive", 0);
    s.render.samples = 9;
    let e = traco::scene::check_settings(&s.render).unwrap_err();
    assert!(e.contains("(2m)²"), "{e}");
    s.render.samples = 16;
    let e = traco::gpu::render(&s, &Default::default(), &|_| {})
        .err()
        .expect("the GPU path must refuse the adaptive sampler")
        .to_string();
    assert!(e.contains("CPU path only"), "{e}");
}
