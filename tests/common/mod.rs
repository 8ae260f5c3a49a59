//! Helpers shared by the integration tests.
#![allow(dead_code)] // each test binary uses a different subset

use std::path::{Path, PathBuf};
use traco::film::Film;
use traco::render::{render_cpu, RenderOptions};
use traco::scene::{self, Scene};

pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A scene from TOML text; OBJ paths resolve against `scenes/`.
pub fn scene(text: &str) -> Scene {
    try_scene(text).unwrap_or_else(|e| panic!("test scene does not load: {e}"))
}

pub fn try_scene(text: &str) -> Result<Scene, scene::SceneError> {
    scene::load_str(text, Path::new("test.toml"), &repo().join("scenes"))
}

pub fn cpu(scene: &Scene) -> Film {
    cpu_threads(scene, None)
}

pub fn cpu_threads(scene: &Scene, threads: Option<usize>) -> Film {
    let options = RenderOptions {
        threads,
        ..Default::default()
    };
    render_cpu(scene, &options, &|_| {})
        .expect("cpu render")
        .film
}

/// Renders on the GPU path; fails (never skips) when there is no adapter.
pub fn gpu(scene: &Scene) -> Film {
    let bar = indicatif::ProgressBar::hidden();
    traco::gpu::render(scene, &RenderOptions::default(), &bar)
        .unwrap_or_else(|e| panic!("GPU render failed: {e:#}"))
        .film
}

/// Every scene shipped in `scenes/` and `scenes/stress/`.
pub fn shipped_scenes() -> Vec<PathBuf> {
    let mut out = Vec::new();
    for dir in ["scenes", "scenes/stress"] {
        let Ok(entries) = std::fs::read_dir(repo().join(dir)) else {
            continue;
        };
        for e in entries.flatten() {
            if e.path().extension().is_some_and(|x| x == "toml") {
                out.push(e.path());
            }
        }
    }
    out.sort();
    assert!(out.len() >= 4, "shipped scenes are missing");
    out
}

/// The scene at `width` pixels wide, keeping its aspect ratio and every other setting.
pub fn load_small(path: &Path, width: u32) -> Scene {
    let mut s = scene::load_file(path).unwrap_or_else(|e| panic!("{e}"));
    let aspect = s.render.height as f64 / s.render.width as f64;
    s.render.width = width;
    s.render.height = ((width as f64 * aspect).round() as u32).max(1);
    s
}

pub fn relative_error(a: f64, b: f64) -> f64 {
    if a == b {
        0.0
    } else {
        (a - b).abs() / a.abs().max(b.abs())
    }
}

pub fn assert_close(got: glam::DVec3, want: glam::DVec3, tol: f64, what: &str) {
    for i in 0..3 {
        let e = relative_error(got[i], want[i]);
        assert!(
            e <= tol,
            "{what}: channel {i}: got {} want {} (relative error {e:e})",
            got[i],
            want[i]
        );
    }
}
