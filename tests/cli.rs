//! The `traco` command line: exit codes, one-line errors, and no partial output files.

mod common;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn traco(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_traco"))
        .args(args)
        .output()
        .expect("run traco")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("traco-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

const SMALL: &str = "[render]\nwidth = 16\nheight = 12\n[camera]\nposition = [0.0, 0.0, 3.0]\nlook_at = [0.0, 0.0, 0.0]\n\
[[lights]]\nposition = [1.0, 2.0, 3.0]\n[[objects]]\ntype = \"sphere\"\ncenter = [0.0, 0.0, 0.0]\nradius = 1.0\n";

#[test]
fn renders_png_and_exr_and_prints_a_summary() {
    let dir = temp_dir("ok");
    let scene = write(&dir, "s.toml", SMALL);
    for ext in ["png", "exr"] {
        let out = dir.join(format!("s.{ext}"));
        let o = traco(&[
            "render",
            scene.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--backend",
            "cpu",
        ]);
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

#[test]
fn a_bad_scene_exits_2_with_one_located_line_and_writes_nothing() {
    let dir = temp_dir("bad");
    let scene = write(
        &dir,
        "bad.toml",
        &SMALL.replace("radius = 1.0", "radius = -1.0"),
    );
    let out = dir.join("bad.png");
    let o = traco(&[
        "render",
        scene.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = stderr(&o);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("bad.toml:12:10: radius must be positive"),
        "{err}"
    );
    assert!(!out.exists());
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        1,
        "no stray files"
    );
}

#[test]
fn an_unknown_output_extension_is_refused_before_rendering() {
    let dir = temp_dir("ext");
    let scene = write(
        &dir,
        "s.toml",
        &SMALL
            .replace("width = 16", "width = 16000")
            .replace("height = 12", "height = 16000"),
    );
    let start = std::time::Instant::now();
    let o = traco(&[
        "render",
        scene.to_str().unwrap(),
        "-o",
        dir.join("s.jpg").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("unknown output format"),
        "{}",
        stderr(&o)
    );
    assert!(start.elapsed().as_secs() < 5, "it rendered first");
}

#[test]
fn bad_overrides_and_usage_exit_2() {
    let dir = temp_dir("usage");
    let scene = write(&dir, "s.toml", SMALL);
    let s = scene.to_str().unwrap();
    for args in [
        vec!["render", s, "--sampler", "grid", "--samples", "5"],
        vec!["render", s, "--width", "0"],
        vec!["render", s, "--threads", "0"],
        vec!["render", s, "--sampler", "sobol"],
        vec!["render", s, "--frobnicate"],
        vec!["render", "/nonexistent/scene.toml"],
    ] {
        let o = traco(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert_eq!(stderr(&o).lines().count(), 1, "{args:?}: {}", stderr(&o));
    }
}

#[test]
fn an_unwritable_output_exits_1_and_leaves_no_file() {
    let dir = temp_dir("unwritable");
    let scene = write(&dir, "s.toml", SMALL);
    let out = dir.join("missing-dir").join("s.png");
    let o = traco(&[
        "render",
        scene.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--backend",
        "cpu",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(!out.exists());
}

#[test]
fn check_summarises_the_showcase() {
    let path = common::repo().join("scenes/showcase.toml");
    let o = traco(&["check", path.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    for want in [
        "1 plane",
        "3 mesh",
        "lights     2",
        "reflection",
        "refraction",
        "smooth normals",
    ] {
        assert!(text.contains(want), "{want:?} not in\n{text}");
    }
}

#[test]
fn compare_accepts_the_same_image_and_rejects_a_different_one() {
    let dir = temp_dir("compare");
    let scene = write(&dir, "s.toml", SMALL);
    let moved = write(
        &dir,
        "m.toml",
        &SMALL.replace("position = [1.0, 2.0, 3.0]", "position = [-2.0, 2.0, 3.0]"),
    );
    let (a, b) = (dir.join("a.exr"), dir.join("b.exr"));
    for (s, out) in [(&scene, &a), (&moved, &b)] {
        let o = traco(&[
            "render",
            s.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--backend",
            "cpu",
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let same = traco(&["compare", a.to_str().unwrap(), a.to_str().unwrap()]);
    assert!(same.status.success(), "{}", stderr(&same));
    let diff = dir.join("diff.png");
    let other = traco(&[
        "compare",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--diff",
        diff.to_str().unwrap(),
    ]);
    assert_eq!(other.status.code(), Some(1));
    assert!(diff.exists());
}

/// `traco check scene | head -0`: a reader that closed the pipe is no reason to panic.
#[test]
fn a_closed_stdout_is_not_a_panic() {
    let dir = temp_dir("pipe");
    let scene = write(&dir, "s.toml", SMALL);
    let mut child = Command::new(env!("CARGO_BIN_EXE_traco"))
        .args(["check", scene.to_str().unwrap()])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("run traco");
    drop(child.stdout.take()); // the reader goes away before traco writes
    let o = child.wait_with_output().unwrap();
    assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
    assert_eq!(o.status.code(), Some(0));
}

/// `traco tradeoff` writes its table, CSV and plot, and caches the reference.
#[test]
fn tradeoff_writes_a_table_a_csv_and_a_plot() {
    let dir = temp_dir("tradeoff");
    let scene = common::repo().join("scenes/showcase.toml");
    let cache = dir.join("cache");
    let args = [
        "tradeoff",
        "--scenes",
        scene.to_str().unwrap(),
        "--width",
        "16",
        "--samples",
        "1,4",
        "--runs",
        "1",
        "--reference-samples",
        "16",
        "--out",
        dir.to_str().unwrap(),
        "--cache",
        cache.to_str().unwrap(),
    ];
    let o = traco(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(dir.join("tradeoff.csv")).unwrap();
    // A header and two sample counts for each of the nine configurations, but the adaptive
    // sampler's first, which takes 4 samples.
    assert_eq!(csv.lines().count(), 1 + 9 * 2 - 1, "{csv}");
    // Every row has the header's seven fields, however many commas a name holds.
    let fields = |l: &str| {
        l.split('"')
            .nth(2)
            .is_none_or(|rest| rest.split(',').count() == 6)
    };
    assert!(csv.lines().all(fields), "{csv}");
    assert!(std::fs::read_to_string(dir.join("tradeoff.md"))
        .unwrap()
        .contains("| showcase | cpu stratified | 4 |"));
    assert!(std::fs::read_to_string(dir.join("tradeoff.svg"))
        .unwrap()
        .starts_with("<svg"));
    let png = image::open(dir.join("tradeoff.png")).expect("tradeoff.png");
    assert!(png.width() > 400 && png.height() > 300);
    assert_eq!(std::fs::read_dir(&cache).unwrap().count(), 1);
    // More samples, less error.
    let rmse = |config: &str, spp: &str| -> f64 {
        let row = csv
            .lines()
            .find(|l| l.contains(&format!(",\"{config}\",{spp},")))
            .unwrap();
        row.split(',').nth(4).unwrap().parse().unwrap()
    };
    assert!(rmse("cpu stratified", "4") < rmse("cpu stratified", "1"));
}

#[test]
fn scaling_writes_a_table_a_csv_and_a_plot() {
    let dir = temp_dir("scaling");
    let args = [
        "scaling",
        "--triangles",
        "1000",
        "--instances",
        "1,20",
        "--width",
        "8",
        "--runs",
        "1",
        "--out",
        dir.to_str().unwrap(),
    ];
    let o = traco(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(dir.join("scaling.csv")).unwrap();
    // Three sizes, two backends, BVH and brute force.
    assert_eq!(csv.lines().count(), 1 + 3 * 2 * 2, "{csv}");
    assert!(csv.contains("torus,992,cpu,bvh,") && csv.contains("lattice,20,gpu,brute_force,"));
    let md = std::fs::read_to_string(dir.join("scaling.md")).unwrap();
    assert!(
        md.contains("| sphere lattice (instances) | 20 | cpu | BVH |"),
        "{md}"
    );
    assert!(std::fs::read_to_string(dir.join("scaling.svg"))
        .unwrap()
        .starts_with("<svg"));
    assert!(image::open(dir.join("scaling.png")).is_ok());
}

/// `traco info` lists every adapter with the limits that matter, and the one `--backend gpu`
/// takes: in CI that is lavapipe, with its subgroups of 8.
#[test]
fn info_lists_the_lavapipe_adapter() {
    let o = traco(&["info"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    let lavapipe = out
        .lines()
        .find(|l| l.starts_with("llvmpipe"))
        .unwrap_or_else(|| panic!("no llvmpipe line in:\n{out}"));
    for field in [
        "| Vulkan | Cpu |",
        "max storage binding",
        "subgroups of 8..8",
    ] {
        assert!(lavapipe.contains(field), "{field} missing: {lavapipe}");
    }
    assert!(
        out.lines().any(|l| l.starts_with("--backend gpu uses: ")),
        "{out}"
    );
}
