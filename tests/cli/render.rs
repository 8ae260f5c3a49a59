//! Rendering and checking: the outputs, the summary, and the flags that change a render.

use crate::common::{self, stderr, temp_dir, traco};
use crate::run::{refused, render, small, write};
use std::path::Path;

#[test]
fn renders_png_and_exr_and_prints_a_summary() {
    let dir = temp_dir("ok");
    let scene = write(&dir, "s.toml", &small());
    for ext in ["png", "exr"] {
        let out = dir.join(format!("s.{ext}"));
        let o = render(&scene, &out, &["--backend", "cpu"]);
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(out.exists());
        let err = stderr(&o);
        assert!(
            err.contains("16x12, 1 spp (uniform), cpu") && err.contains("camera"),
            "{err}"
        );
    }
    // Without -o the image goes next to the scene.
    let o = traco(&[
        "render",
        scene.to_str().unwrap(),
        "--backend",
        "cpu",
        "--samples",
        "4",
        "--sampler",
        "grid",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let img = traco::film::Film::read(&dir.join("s.png")).unwrap();
    assert_eq!((img.width, img.height), (16, 12));
}

/// `--adaptive-threshold` reaches the sampler: a coarser threshold refines fewer pixels, so it
/// traces fewer camera rays than the scene's own threshold, and a finer one more.
#[test]
fn the_adaptive_threshold_can_be_set_on_the_command_line() {
    let dir = temp_dir("threshold");
    // The scene's own threshold between the two the command line gives.
    let text = small().replacen("[render]\n", "[render]\nadaptive_threshold = 0.125\n", 1);
    let scene = write(&dir, "s.toml", &text);
    let camera_rays = |threshold: Option<&str>| {
        let out = dir.join("a.exr");
        let mut args = vec![
            "--backend",
            "cpu",
            "--sampler",
            "adaptive",
            "--samples",
            "16",
        ];
        if let Some(t) = threshold {
            args.extend(["--adaptive-threshold", t]);
        }
        let o = render(&scene, &out, &args);
        assert!(o.status.success(), "{}", stderr(&o));
        let err = stderr(&o);
        // The adaptive sampler takes the threshold: no word of it being ignored.
        assert!(!err.contains("takes no threshold"), "{err}");
        let rays = err.split("rays ").nth(1).and_then(|r| r.split(' ').next());
        rays.and_then(|r| r.parse::<u64>().ok()).expect(&err)
    };
    let (own, coarse, fine) = (
        camera_rays(None),
        camera_rays(Some("1")),
        camera_rays(Some("0")),
    );
    // Threshold 1 takes no pixel past four samples (encoded values differ by at most 1), and
    // only those whose single samples differ by an eighth of it to four; 0 refines every one
    // that varies at all.
    assert!((16 * 12..16 * 12 * 4).contains(&coarse), "{coarse}");
    assert!(coarse < own && own < fine, "{coarse} {own} {fine}");
    // Under another sampler it is said to be ignored (under the adaptive one it is not: above).
    let o = render(
        &scene,
        &dir.join("b.exr"),
        &[
            "--backend",
            "cpu",
            "--sampler",
            "grid",
            "--samples",
            "4",
            "--adaptive-threshold",
            "0.5",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains(
            "warning: --adaptive-threshold: the grid sampler takes no threshold; it is ignored"
        ),
        "{}",
        stderr(&o)
    );
    // So is a seed under the grid sampler, which draws nothing; under the others it is not.
    let seeded = |sampler: &str| {
        let args = [
            "--backend",
            "cpu",
            "--sampler",
            sampler,
            "--samples",
            "4",
            "--seed",
            "7",
        ];
        let o = render(&scene, &dir.join("c.exr"), &args);
        assert!(o.status.success(), "{}", stderr(&o));
        stderr(&o)
    };
    assert!(
        seeded("grid").contains("warning: --seed: the grid sampler draws no positions"),
        "{}",
        seeded("grid")
    );
    let e = seeded("stratified");
    assert!(!e.contains("--seed:"), "{e}");
}

/// A material whose reflection and transmission add energy is warned of at the depth the
/// render takes, the command line's where it sets one.
#[test]
fn the_energy_warning_follows_the_depth_of_the_render() {
    let dir = temp_dir("energy");
    let scene = |depth: u32| {
        // The sphere is the last table: it wears the material.
        let text = small().replace("[render]\n", &format!("[render]\nmax_depth = {depth}\n"))
            + "material = \"glass\"\n[materials.glass]\nreflection = 0.8\ntransmission = 0.8\n";
        write(&dir, &format!("d{depth}.toml"), &text)
    };
    let warned = |scene: &Path, args: &[&str]| {
        let mut all = vec!["--backend", "cpu"];
        all.extend(args);
        let o = render(scene, &dir.join("e.png"), &all);
        assert!(o.status.success(), "{}", stderr(&o));
        stderr(&o).contains("reflection + transmission = 1.6 > 1 adds energy")
    };
    let (flat, deep) = (scene(0), scene(1));
    assert!(warned(&deep, &[]));
    assert!(!warned(&flat, &[]));
    assert!(warned(&flat, &["--max-depth", "3"]));
    assert!(!warned(&deep, &["--max-depth", "0"]));
    // `check` takes a render's settings and says what that render would be told.
    let checked = |scene: &Path, args: &[&str]| {
        let o = traco(&[&["check", scene.to_str().unwrap()][..], args].concat());
        assert!(o.status.success(), "{}", stderr(&o));
        (String::from_utf8_lossy(&o.stdout).into_owned(), stderr(&o))
    };
    let (_, said) = checked(&flat, &["--max-depth", "3"]);
    assert!(said.contains("adds energy"), "{said}");
    let (out, said) = checked(&deep, &["--max-depth", "0", "--width", "40"]);
    assert!(!said.contains("adds energy"), "{said}");
    assert!(
        out.contains("40x12,") && out.contains("max depth 0"),
        "{out}"
    );
    let (_, said) = checked(
        &deep,
        &["--sampler", "grid", "--samples", "4", "--seed", "3"],
    );
    assert!(
        said.contains("--seed: the grid sampler draws no positions"),
        "{said}"
    );
    let e = refused(&traco(&[
        "check",
        deep.to_str().unwrap(),
        "--sampler",
        "grid",
        "--samples",
        "5",
    ]));
    assert!(
        e.contains(
            "d1.toml with the command line's settings: sampler \"grid\" needs a perfect square"
        ),
        "{e}"
    );
}

#[test]
fn check_summarises_the_showcase() {
    let path = common::repo().join("scenes/showcase.toml");
    let o = traco(&["check", path.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    for want in [
        "1 plane",
        "3 meshes",
        "lights     2",
        "reflection",
        "refraction",
        "smooth normals",
        "9 samples (grid)",
        "9 instances:",
    ] {
        assert!(text.contains(want), "{want:?} not in\n{text}");
    }
    // One of a thing is said in the singular.
    let dir = temp_dir("check-one");
    let one = write(
        &dir,
        "one.toml",
        &small().replace("height = 12\n", "height = 12\nsamples = 1\n"),
    );
    let o = traco(&["check", one.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&o.stdout);
    for want in [
        "1 sample (",
        "1 instance:",
        "textures   0 (0 images, 0 texels)",
    ] {
        assert!(text.contains(want), "{want:?} not in\n{text}");
    }
}
