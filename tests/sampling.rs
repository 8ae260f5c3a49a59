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
    // The camera rays past every pixel's first sample.
    let more = |o: &traco::RenderOutput| o.counts.camera - pixels;
    assert_eq!(full.counts.camera, 16 * pixels);
    // Threshold 0: every pixel that is not flat is refined, and a refined pixel traces exactly
    // the stratified pattern, so the image is the stratified one but for the order of the sums
    // and the few pixels whose lone first sample matched its neighbours' though an edge
    // crossed it (2 of these 1200).
    s.render.adaptive_threshold = 0.0;
    let all = rendered(&s);
    let c = traco::compare::compare(&full.film, &all.film);
    assert!(c.share_within() >= 0.997, "{c}");
    assert!(
        more(&all) < 15 * pixels,
        "the flat background was refined too"
    );
    // A threshold of 1/8 refines edges only: far fewer pixels, the image still close.
    s.render.adaptive_threshold = 1.0 / 8.0;
    let adaptive = rendered(&s);
    assert!(
        more(&adaptive) > 15 * pixels / 20 && more(&adaptive) < more(&all) * 2 / 3,
        "{} camera rays past the first {pixels} ({} at threshold 0)",
        more(&adaptive),
        more(&all)
    );
    let c = traco::compare::compare(&full.film, &adaptive.film);
    assert!(c.share_within() >= 0.97, "{c}");
    assert_eq!(
        adaptive.film.pixels,
        rendered(&s).film.pixels,
        "not deterministic"
    );
    // The default, finer, refines more than 1/8 and fewer than every pixel that is not flat.
    s.render.adaptive_threshold = traco::scene::DEFAULT_ADAPTIVE_THRESHOLD;
    let default = rendered(&s);
    assert!(
        more(&default) > more(&adaptive) && more(&default) < more(&all),
        "default {}, 1/8 {}, 0 {}",
        more(&default),
        more(&adaptive),
        more(&all)
    );
    // Negative control: a threshold no contrast reaches takes no pixel past four samples (and
    // the flat background past one), and the comparison sees it.
    s.render.adaptive_threshold = 1.0;
    let coarse = rendered(&s);
    assert!((pixels..4 * pixels).contains(&coarse.counts.camera));
    let c = traco::compare::compare(&full.film, &coarse.film);
    assert!(
        c.share_within() < c_share(&full, &adaptive),
        "four samples passed for adaptive: {c}"
    );
}

/// At 64 samples the sampler refines in levels: 1, 4 where neighbours differ, then 16 where the
/// four samples' rule says so, then 64 only where the 16 moved the pixel's mean by more than
/// the threshold.
#[test]
fn the_adaptive_sampler_goes_on_to_64_only_where_16_moved_the_mean() {
    let reference = cpu(&edges(256, "grid", 0));
    let with = |samples, threshold: f64| {
        let mut s = edges(samples, "adaptive", 5);
        s.render.adaptive_threshold = threshold;
        rendered(&s)
    };
    let pixels = 40 * 30;
    let (a16, a64) = (with(16, 1.0 / 16.0), with(64, 1.0 / 16.0));
    // Which level each pixel reached, by its value: a pixel that went on to 64 is stratified
    // 64's (but for the order of the sums); one that stopped earlier is neither that nor the
    // one or four samples that a threshold no contrast reaches leaves.
    let full = rendered(&edges(64, "stratified", 5));
    let four = with(64, 1.0);
    assert!(four.counts.camera < 4 * pixels);
    let same = |a: [f32; 3], b: [f32; 3]| (0..3).all(|c| (a[c] - b[c]).abs() < 1e-5);
    let (mut went_on, mut stopped) = (0u64, 0u64);
    for ((a, f), c) in a64
        .film
        .pixels
        .iter()
        .zip(&full.film.pixels)
        .zip(&four.film.pixels)
    {
        if !same(*f, *c) {
            went_on += same(*a, *f) as u64;
            stopped += (!same(*a, *f) && !same(*a, *c)) as u64;
        }
    }
    assert!(
        went_on > 0 && stopped > 0,
        "{went_on} pixels went on to 64, {stopped} stopped at 16"
    );
    // And the rays agree: 1 in every pixel, 3 more in each refined, 63 in each that went on (at
    // least: a refined pixel whose new samples all matched its first looks unrefined).
    assert!(a64.counts.camera >= pixels + 3 * stopped + 63 * went_on);
    let (e16, e64) = (rmse(&a16.film, &reference), rmse(&a64.film, &reference));
    assert!(e64 < 0.9 * e16, "rmse {e64} at 64 against {e16} at 16");
    // Threshold 0: every refined pixel whose mean moved at all goes on, which comes close to the
    // stratified 64 (but for pixels whose 16 samples all missed what the 64 find).
    let c = traco::compare::compare(&full.film, &with(64, 0.0).film);
    assert!(c.share_within() >= 0.99, "{c}");
    // Negative control: where nothing goes on past 16, the comparison with stratified 64 sees it.
    let c16 = traco::compare::compare(&full.film, &with(16, 0.0).film);
    assert!(
        c16.share_within() < c.share_within(),
        "16 passed for 64: {c16}"
    );
}

fn c_share(a: &traco::RenderOutput, b: &traco::RenderOutput) -> f64 {
    traco::compare::compare(&a.film, &b.film).share_within()
}

#[test]
fn the_adaptive_sampler_needs_an_even_grid() {
    let mut s = edges(16, "adaptive", 0);
    s.render.samples = 9;
    let e = traco::scene::check_settings(&s.render).unwrap_err();
    assert!(e.contains("(2m)²"), "{e}");
}

/// The GPU's adaptive sampler against the CPU's: the same strata in the same order and the
/// same rule, so the images agree as every other pair does; its crops keep their bits.
#[test]
fn the_gpu_adaptive_sampler_matches_the_cpu_one_and_its_crops_keep_their_bits() {
    let gpu = |s: &traco::scene::Scene, crop| {
        let options = traco::RenderOptions {
            crop,
            ..Default::default()
        };
        traco::gpu::render(s, &options, &|_| {}).expect("gpu render")
    };
    for (name, samples) in [("showcase", 16), ("instancing", 16), ("refraction", 64)] {
        let mut s = common::load_small(&common::repo().join(format!("scenes/{name}.toml")), 160);
        s.render.sampler = traco::scene::SamplerKind::Stratified;
        s.render.samples = samples;
        // How well the two paths agree on this scene at this many stratified samples: the
        // instancing scene's small instances part f32 from f64 on 0.17 % of its pixels.
        let stratified = traco::compare::compare(&rendered(&s).film, &gpu(&s, None).film);
        s.render.sampler = traco::scene::SamplerKind::Adaptive;
        let (cpu, g) = (rendered(&s), gpu(&s, None));
        let c = traco::compare::compare(&cpu.film, &g.film);
        eprintln!(
            "{name} adaptive {samples}: {c}; camera rays cpu {} gpu {}; stratified: {stratified}",
            cpu.counts.camera, g.counts.camera
        );
        // Like every other pair: within 1/255 on 99.9 % of pixels, or where the scene's
        // stratified pair is below that, as close as it (a decision flipped by f32's rounding
        // of a colour near the threshold moves a pixel by its noise; the first decision, on
        // single samples at an eighth of the threshold, flips more: 10 of the instancing
        // scene's 14400 pixels).
        let bar = traco::compare::Tolerance {
            min_share_within: (stratified.share_within() - 0.001).min(0.999),
            ..traco::compare::Tolerance::CROSS_PRECISION
        };
        c.check(bar).unwrap_or_else(|e| panic!("{name}: {e}"));
        // The same decisions up to f32's rounding of a few colours near the threshold.
        let (a, b) = (cpu.counts.camera as f64, g.counts.camera as f64);
        assert!(
            (a - b).abs() / a < 0.01,
            "{name}: camera rays {a} against {b}"
        );
        let pixels = (s.render.width * s.render.height) as f64;
        assert!(
            b > 1.5 * pixels && b < samples as f64 * pixels * 0.8,
            "{name}: {b} rays: refined nothing or everything"
        );
        // Negative control: the GPU's stratified render of as many samples per pixel as the
        // adaptive one traced on average is told apart... at the flat share of one or four
        // samples.
        let mut coarse = s.clone();
        coarse.render.adaptive_threshold = 1.0;
        // At the bar the adaptive pair passed above, not a stricter one.
        let c = traco::compare::compare(&cpu.film, &gpu(&coarse, None).film);
        assert!(
            c.check(bar).is_err(),
            "{name}: one or four samples passed: {c}"
        );
        if name == "showcase" {
            // A crop holds the whole render's bits: its halo sees the same neighbours.
            let crop = traco::piece::Crop {
                x0: 37,
                y0: 20,
                x1: 101,
                y1: 71,
            };
            let part = gpu(&s, Some(crop)).film;
            for y in crop.y0..crop.y1 {
                for x in crop.x0..crop.x1 {
                    assert_eq!(
                        part.get(x - crop.x0, y - crop.y0).map(f32::to_bits),
                        g.film.get(x, y).map(f32::to_bits),
                        "pixel ({x}, {y})"
                    );
                }
            }
        }
    }
}
