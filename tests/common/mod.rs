//! Helpers shared by the integration tests.
#![allow(dead_code)] // each test binary uses a different subset

use std::path::{Path, PathBuf};
use traco::compare::Tolerance;
use traco::film::Film;
use traco::scene::{self, Scene};
use traco::{render_cpu, RenderOptions};

/// traco with `args` under `ulimit -v kb`: a cap of its address space, so that what it cannot
/// allocate shows on a machine of any memory.
pub fn capped<S: AsRef<std::ffi::OsStr>>(kb: u64, args: &[S]) -> std::process::Command {
    let mut c = std::process::Command::new("sh");
    c.arg("-c")
        .arg(format!("ulimit -v {kb} && exec \"$0\" \"$@\""))
        .arg(env!("CARGO_BIN_EXE_traco"))
        .args(args);
    c
}

pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A scene from TOML text; OBJ paths resolve against `scenes/`. Its GPU renders walk the
/// kernel's own BVHs, as every scene these helpers load (`tests/ray_queries.rs` checks the
/// adapter's ray queries); a `traversal` key in the text still decides.
pub fn scene(text: &str) -> Scene {
    try_scene(text).unwrap_or_else(|e| panic!("test scene does not load: {e}"))
}

pub fn try_scene(text: &str) -> Result<Scene, scene::SceneError> {
    let mut s = scene::load_str(text, Path::new("test.toml"), &repo().join("scenes"))?;
    if !text.contains("traversal") {
        s.render.traversal = scene::Traversal::Software;
    }
    Ok(s)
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
    traco::gpu::render(scene, &RenderOptions::default(), &|_| {})
        .unwrap_or_else(|e| panic!("GPU render failed: {e:#}"))
        .film
}

/// The hard configurations of scenes/stress/, with the agreement the GPU (f32) must reach with
/// the CPU (f64) on each. Two cannot reach the cross-precision bar, for reasons of f32 itself:
/// - planet: f32 resolves a sphere of radius 1e6 only to 0.06 units where the camera is, so the
///   offset that keeps its shadow rays off it lifts them above the unit objects' contact shadows;
/// - nested-glass: chains of refraction amplify f32's direction error, and total internal
///   reflection switches on a different pixel.
pub const HARD: [(&str, Tolerance); 9] = [
    (
        "nested-glass",
        Tolerance {
            min_share_within: 0.995,
            max_flip_mean: 0.005,
        },
    ),
    // Faces of different objects in one plane: an exact tie in t goes by the scene's order on
    // both paths (tests/gpu.rs); near ties, where f32 and f64 differ, are too few to miss the bar.
    ("coplanar", Tolerance::CROSS_PRECISION),
    ("inside-glass", Tolerance::CROSS_PRECISION),
    ("lights-inside", Tolerance::CROSS_PRECISION),
    (
        "planet",
        Tolerance {
            min_share_within: 0.9,
            max_flip_mean: 0.05,
        },
    ),
    ("microscopic", Tolerance::CROSS_PRECISION),
    ("dense-mesh", Tolerance::CROSS_PRECISION),
    ("degenerate", Tolerance::CROSS_PRECISION),
    ("mirrors", Tolerance::CROSS_PRECISION),
];

// The command line, as the CLI tests run it.

/// Runs the traco binary with `args` and waits for it.
pub fn traco(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_traco"))
        .args(args)
        .output()
        .expect("run traco")
}

pub fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// An empty directory of this test's own under the system's temporary directory.
pub fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("traco-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

// The scene snippets the tests repeat (TOML text; vectors as TOML arrays).

/// `[camera]` at `position`, looking at `look_at`.
pub fn camera(position: &str, look_at: &str) -> String {
    format!("[camera]\nposition = {position}\nlook_at = {look_at}\n")
}

/// A `[[lights]]` entry at `position`, white, of intensity 1.
pub fn light(position: &str) -> String {
    format!("[[lights]]\nposition = {position}\n")
}

/// An `[[objects]]` sphere with the default material.
pub fn sphere(center: &str, radius: &str) -> String {
    format!("[[objects]]\ntype = \"sphere\"\ncenter = {center}\nradius = {radius}\n")
}

/// A mesh table's `positions` and `triangles` keys, every digit kept.
pub fn inline_mesh(positions: &[glam::DVec3], triangles: &[[u32; 3]]) -> String {
    let list = |items: Vec<String>| format!("[{}]", items.join(", "));
    format!(
        "positions = {}\ntriangles = {}",
        list(
            positions
                .iter()
                .map(|p| format!("[{:?}, {:?}, {:?}]", p.x, p.y, p.z))
                .collect()
        ),
        list(
            triangles
                .iter()
                .map(|t| format!("[{}, {}, {}]", t[0], t[1], t[2]))
                .collect()
        )
    )
}

/// The twelve triangles of the box from `min` to `max`, wound counter-clockwise from outside:
/// a mesh table's `positions` and `triangles`.
pub fn box_mesh(min: glam::DVec3, max: glam::DVec3) -> String {
    let positions: Vec<glam::DVec3> = (0..8)
        .map(|i| {
            glam::DVec3::new(
                if i & 1 == 0 { min.x } else { max.x },
                if i & 2 == 0 { min.y } else { max.y },
                if i & 4 == 0 { min.z } else { max.z },
            )
        })
        .collect();
    let quads = [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    let triangles: Vec<[u32; 3]> = quads
        .iter()
        .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
        .collect();
    inline_mesh(&positions, &triangles)
}

/// 200 instances of every kind, rotated and scaled, some of them glass, overlapping in places,
/// with two planes and a light.
pub fn crowd() -> Scene {
    let mut text = camera("[0.0, 0.0, 30.0]", "[0.0, 0.0, 0.0]")
            + &light("[5.0, 20.0, 20.0]")
            + "[materials.glass]\ntransmission = 0.7\n[materials.tinted]\ntransmission = 0.3\n[materials.matte]\n\
         [meshes.ball]\nicosphere = 2\n\
         [[objects]]\ntype = \"plane\"\npoint = [0.0, -6.0, 0.0]\nnormal = [0.0, 1.0, 0.0]\nmaterial = \"matte\"\n\
         [[objects]]\ntype = \"plane\"\npoint = [0.0, 0.0, -8.0]\nnormal = [0.0, 0.0, 1.0]\nmaterial = \"tinted\"\n";
    for i in 0..200u32 {
        let h = |k: u32| {
            traco::cpu::sampler::unit_f32(traco::cpu::sampler::random_u32(i, k, 9, 0)) as f64
        };
        let p = [h(0) * 12.0 - 6.0, h(1) * 12.0 - 6.0, h(2) * 12.0 - 6.0];
        let material = ["glass", "tinted", "matte"][i as usize % 3];
        let shape = match i % 3 {
            0 => "type = \"sphere\"\ncenter = [0.0, 0.0, 0.0]\nradius = 0.6".to_string(),
            1 => "type = \"box\"\nmin = [-0.5, -0.3, -0.4]\nmax = [0.5, 0.3, 0.4]".to_string(),
            _ => "type = \"mesh\"\nmesh = \"ball\"".to_string(),
        };
        text += &format!(
            "[[objects]]\n{shape}\nmaterial = \"{material}\"\ntransform = [{{ scale = [1.0, {:?}, 0.7] }}, {{ rotate = {{ axis = [{:?}, {:?}, 1.0], degrees = {:?} }} }}, {{ translate = [{:?}, {:?}, {:?}] }}]\n",
            0.5 + h(6), h(3) - 0.5, h(4) - 0.5, h(5) * 360.0, p[0], p[1], p[2]
        );
    }
    scene(&text)
}

/// Every scene shipped in `scenes/` and `scenes/stress/`: scene files and glTF files.
pub fn shipped_scenes() -> Vec<PathBuf> {
    let mut out = Vec::new();
    for dir in ["scenes", "scenes/stress"] {
        let Ok(entries) = std::fs::read_dir(repo().join(dir)) else {
            continue;
        };
        for e in entries.flatten() {
            if e.path()
                .extension()
                .is_some_and(|x| x == "toml" || x == "glb")
            {
                out.push(e.path());
            }
        }
    }
    out.sort();
    assert!(out.len() >= 4, "shipped scenes are missing");
    out
}

/// The scene at `width` pixels wide, keeping its aspect ratio and every other setting but the
/// GPU traversal: the kernel's own walks (see `scene`).
pub fn load_small(path: &Path, width: u32) -> Scene {
    let mut s = scene::load_file(path).unwrap_or_else(|e| panic!("{e}"));
    s.render.traversal = scene::Traversal::Software;
    let aspect = s.render.height as f64 / s.render.width as f64;
    s.render.width = width;
    s.render.height = ((width as f64 * aspect).round() as u32).max(1);
    s
}

/// Pixels whose bits differ between two films of the same size (a film of another size, or one
/// cut short, is a failure, not a count of none).
pub fn differing_pixels(a: &Film, b: &Film) -> usize {
    assert_eq!(
        (a.width, a.height),
        (b.width, b.height),
        "films of different sizes"
    );
    assert_eq!(a.pixels.len(), b.pixels.len(), "a film cut short");
    assert_eq!(
        a.pixels.len(),
        (a.width * a.height) as usize,
        "a film cut short"
    );
    a.pixels
        .iter()
        .zip(&b.pixels)
        .filter(|(x, y)| x != y)
        .count()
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
