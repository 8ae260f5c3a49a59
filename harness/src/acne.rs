//! `traco-harness acne`: random scenes of one convex shape (sphere, box, plane or icosphere mesh)
//! under random turns, scales that differ by axis, moves and sizes, seen from near and far and
//! lit at grazing angles, each rendered with shadow rays and without. A convex shape cannot
//! shadow itself where it faces a light, so a pixel darker with them is acne. Writes a table
//! (acne.md) and, for each scene with acne, its file, which `traco render` reproduces.

use crate::input;
use std::fmt::Write as _;
use std::ops::Range;
use std::path::{Path, PathBuf};
use traco::backend::render;
use traco::film::Film;
use traco::measure::machine;
use traco::options::{Backend, RenderOptions};
use traco::rng::SplitMix64 as Rng;
use traco::scene::{self, Scene};

#[derive(clap::Args)]
pub struct AcneArgs {
    /// The scenes' seeds, as FIRST..END (END not included).
    #[arg(long, default_value = "0..400", value_parser = seeds)]
    pub seeds: Range<u64>,
    /// Paths to render on, comma-separated (cpu, gpu).
    #[arg(long, value_delimiter = ',', default_value = "cpu,gpu", value_parser = crate::path)]
    pub backends: Vec<Backend>,
    /// Directory for acne.md and the scenes with acne (scenes/seed-N.toml).
    #[arg(long, default_value = "docs/acne")]
    pub out: PathBuf,
}

fn seeds(text: &str) -> Result<Range<u64>, String> {
    let bad = || format!("{text:?} is not FIRST..END with FIRST < END");
    let (a, b) = text.split_once("..").ok_or_else(bad)?;
    let (a, b) = (
        a.trim().parse().map_err(|_| bad())?,
        b.trim().parse().map_err(|_| bad())?,
    );
    if a < b {
        Ok(a..b)
    } else {
        Err(bad())
    }
}

const KINDS: [&str; 4] = ["sphere", "box", "plane", "mesh"];

/// One scene's acne: pixels darker with shadow rays than without, per backend.
struct Found {
    seed: u64,
    kind: &'static str,
    darker: Vec<usize>,
}

pub fn run(args: AcneArgs) -> anyhow::Result<()> {
    if args.backends.is_empty() {
        return Err(input("--backends names no backend"));
    }
    crate::once("--backends", &args.backends, |b| b.name().to_string())?;
    crate::report::check_dir(&args.out, "--out")?;
    let scenes_dir = args.out.join("scenes");
    // A rerun lists only its own scenes: those an earlier run wrote go first.
    if let Ok(entries) = std::fs::read_dir(&scenes_dir) {
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if name.starts_with("seed-") && name.ends_with(".toml") {
                std::fs::remove_file(e.path())?;
            }
        }
    }
    let mut found = Vec::new();
    // Each renderer as the render names it (a GPU's adapter and driver), once.
    let mut renderers = std::collections::BTreeSet::new();
    let started = std::time::Instant::now();
    for seed in args.seeds.clone() {
        let (kind, text) = scene_text(seed);
        let darker = args
            .backends
            .iter()
            .map(|&b| acne_pixels(&text, b, &mut renderers))
            .collect::<anyhow::Result<Vec<_>>>()?;
        if darker.iter().any(|&d| d > 0) {
            eprintln!("seed {seed} ({kind}): {darker:?} pixels of acne");
            std::fs::create_dir_all(&scenes_dir)?;
            std::fs::write(
                scenes_dir.join(format!("seed-{seed}.toml")),
                with(&text, true),
            )?;
        }
        found.push(Found { seed, kind, darker });
    }
    let table = report(&args, &found, &renderers, started.elapsed().as_secs_f64());
    std::fs::create_dir_all(&args.out)?;
    std::fs::write(args.out.join("acne.md"), &table)?;
    print!("{table}");
    Ok(())
}

/// The scene's text with shadow rays on or off.
fn with(text: &str, shadows: bool) -> String {
    text.replace("shadows = SHADOWS", &format!("shadows = {shadows}"))
}

/// Pixels of the render with shadow rays darker, in a channel's 8-bit value, than without.
fn acne_pixels(
    text: &str,
    backend: Backend,
    renderers: &mut std::collections::BTreeSet<String>,
) -> anyhow::Result<usize> {
    let mut film = |shadows: bool| -> anyhow::Result<Film> {
        let s = load(&with(text, shadows))?;
        let out = render(&s, backend, &RenderOptions::default(), &|_| {})?;
        renderers.insert(out.renderer);
        Ok(out.film)
    };
    let without = film(false)?;
    Ok(darker_pixels(&without, &film(true)?))
}

fn load(text: &str) -> anyhow::Result<Scene> {
    scene::load_str(text, Path::new("acne.toml"), Path::new("."))
        .map_err(|e| anyhow::anyhow!("a generated scene does not load: {e}"))
}

fn darker_pixels(reference: &Film, test: &Film) -> usize {
    let (a, b) = (reference.to_srgb8(), test.to_srgb8());
    a.chunks(3)
        .zip(b.chunks(3))
        .filter(|(p, q)| p.iter().zip(q.iter()).any(|(x, y)| y < x))
        .count()
}

fn report(
    args: &AcneArgs,
    found: &[Found],
    renderers: &std::collections::BTreeSet<String>,
    seconds: f64,
) -> String {
    let names: Vec<&str> = args.backends.iter().map(|b| b.name()).collect();
    let mut t = String::new();
    let _ = writeln!(
        t,
        "# Acne: {} random scenes of one convex shape lit at grazing angles\n\n\
         `traco-harness acne --seeds {}..{} --backends {}` ({}; {:.0} s; renderers: {}). A \
         pixel darker with shadow rays than without, in a channel's 8-bit value, is acne.\n",
        found.len(),
        args.seeds.start,
        args.seeds.end,
        names.join(","),
        machine(),
        seconds,
        renderers.iter().cloned().collect::<Vec<_>>().join("; ")
    );
    let _ = write!(t, "| shape | scenes |");
    for n in &names {
        let _ = write!(t, " {n}: scenes with acne | {n}: most pixels |");
    }
    let _ = writeln!(t);
    let _ = writeln!(t, "|---|---:|{}", "---:|---:|".repeat(names.len()));
    for kind in KINDS.iter().copied().map(Some).chain([None]) {
        let rows: Vec<&Found> = found
            .iter()
            .filter(|f| kind.is_none_or(|k| f.kind == k))
            .collect();
        let _ = write!(t, "| {} | {} |", kind.unwrap_or("all"), rows.len());
        for b in 0..names.len() {
            let with_acne = rows.iter().filter(|f| f.darker[b] > 0).count();
            let most = rows.iter().map(|f| f.darker[b]).max().unwrap_or(0);
            let _ = write!(t, " {with_acne} | {most} |");
        }
        let _ = writeln!(t);
    }
    let bad: Vec<&Found> = found
        .iter()
        .filter(|f| f.darker.iter().any(|&d| d > 0))
        .collect();
    if !bad.is_empty() {
        let _ = writeln!(
            t,
            "\nScenes with acne (pixels per backend), in `scenes/`:\n"
        );
        for f in bad {
            let _ = writeln!(t, "- seed-{}.toml ({}): {:?}", f.seed, f.kind, f.darker);
        }
    }
    t
}

/// A direction drawn uniformly over the sphere (by rejection).
fn direction(r: &mut Rng) -> V {
    loop {
        let v = [0; 3].map(|_| r.uniform(-1.0, 1.0));
        let l = dot(v, v);
        if l > 1e-4 && l <= 1.0 {
            return scale(v, 1.0 / l.sqrt());
        }
    }
}

type V = [f64; 3];
/// An affine map as three rows of (linear part | translation).
type M = [[f64; 4]; 3];

fn dot(a: V, b: V) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn add(a: V, b: V) -> V {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn scale(a: V, s: f64) -> V {
    a.map(|x| x * s)
}

fn cross(a: V, b: V) -> V {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn unit(a: V) -> V {
    scale(a, 1.0 / dot(a, a).sqrt())
}

fn apply(m: &M, p: V) -> V {
    [0, 1, 2].map(|i| m[i][0] * p[0] + m[i][1] * p[1] + m[i][2] * p[2] + m[i][3])
}

fn then(a: &M, b: &M) -> M {
    // b after a.
    let mut m = [[0.0; 4]; 3];
    for (i, row) in m.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            *x =
                (0..3).map(|k| b[i][k] * a[k][j]).sum::<f64>() + if j == 3 { b[i][3] } else { 0.0 };
        }
    }
    m
}

fn rotation(axis: V, degrees: f64) -> M {
    let [x, y, z] = axis;
    let (s, c) = degrees.to_radians().sin_cos();
    let k = 1.0 - c;
    [
        [c + x * x * k, x * y * k - z * s, x * z * k + y * s, 0.0],
        [y * x * k + z * s, c + y * y * k, y * z * k - x * s, 0.0],
        [z * x * k - y * s, z * y * k + x * s, c + z * z * k, 0.0],
    ]
}

/// A normal carried to the world: through the inverse transpose, as the cofactors.
fn normal_to_world(m: &M, n: V) -> V {
    let r = |i: usize| [m[i][0], m[i][1], m[i][2]];
    let (a, b, c) = (r(0), r(1), r(2));
    // The rows of the inverse transpose, times the determinant (positive here), are the cross
    // products of the rows.
    unit([cross(b, c), cross(c, a), cross(a, b)].map(|row| dot(row, n)))
}

fn v3(v: V) -> String {
    format!("[{:?}, {:?}, {:?}]", v[0], v[1], v[2])
}

/// Scene `seed`'s shape kind and text, `shadows = SHADOWS` standing for either setting.
fn scene_text(seed: u64) -> (&'static str, String) {
    let r = &mut Rng(seed ^ 0x5eed_acde_0000_0000);
    let kind = KINDS[r.below(4)];
    // The shape in its own space (its text, centre, extent and, for a box, half-sizes), and
    // how to draw a point of it with its normal.
    let (object, centre, extent, half): (String, V, f64, V) = match kind {
        "sphere" => {
            let c = if r.chance(0.6) {
                [0.0; 3]
            } else {
                [0; 3].map(|_| r.uniform(-2.0, 2.0))
            };
            let radius = if r.chance(0.6) {
                1.0
            } else {
                10f64.powf(r.uniform(-1.0, 1.0))
            };
            let text = format!(
                "type = \"sphere\"\ncenter = {}\nradius = {radius:?}\n",
                v3(c)
            );
            (text, c, radius, [radius; 3])
        }
        "box" => {
            let lo = if r.chance(0.5) {
                [0; 3].map(|_| r.uniform(-2.0, 0.0) - 0.05)
            } else {
                [-1.0; 3]
            };
            let hi = if r.chance(0.5) {
                lo.map(|l| l + 10f64.powf(r.uniform(-1.0, 1.0)))
            } else {
                lo.map(|l| l + 2.0)
            };
            let text = format!("type = \"box\"\nmin = {}\nmax = {}\n", v3(lo), v3(hi));
            let half = [0, 1, 2].map(|i| (hi[i] - lo[i]) / 2.0);
            let extent = half.iter().fold(0.0f64, |a, &b| a.max(b));
            (text, scale(add(lo, hi), 0.5), extent, half)
        }
        "plane" => (
            "type = \"plane\"\npoint = [0.0, 0.0, 0.0]\nnormal = [0.0, 1.0, 0.0]\n".into(),
            [0.0; 3],
            1.0,
            [1.0; 3],
        ),
        _ => (
            "type = \"mesh\"\nmesh = \"ico\"\n".into(),
            [0.0; 3],
            1.0,
            [1.0; 3],
        ),
    };
    let sample = |r: &mut Rng| -> (V, V) {
        match kind {
            "sphere" => {
                let n = direction(r);
                (add(centre, scale(n, extent)), n)
            }
            "box" => {
                let axis = r.below(3);
                let sign = if r.chance(0.5) { 1.0 } else { -1.0 };
                let mut p = [0; 3].map(|_| r.uniform(-0.96, 0.96));
                p[axis] = sign;
                let mut n = [0.0; 3];
                n[axis] = sign;
                // From [-1, 1]³ into the box.
                (add(centre, [0, 1, 2].map(|i| p[i] * half[i])), n)
            }
            "plane" => (
                [r.uniform(-1.0, 1.0), 0.0, r.uniform(-1.0, 1.0)],
                [0.0, 1.0, 0.0],
            ),
            // Just outside the icosphere's facets: only to place camera and lights.
            _ => {
                let n = direction(r);
                (n, n)
            }
        }
    };
    // Turn, scale by axis (spread up to 1e3 between axes), turn, move.
    let (a1, d1) = (direction(r), r.uniform(-180.0, 180.0));
    let (a2, d2) = (direction(r), r.uniform(-180.0, 180.0));
    let spread = [0.0, r.uniform(0.0, 1.0), r.uniform(0.0, 3.0), 3.0][r.below(4)];
    let u = [0; 3].map(|_| r.uniform(0.0, spread));
    let mean = (u[0] + u[1] + u[2]) / 3.0;
    let size = 10f64.powf(r.uniform(-4.0, 4.0));
    let s = u.map(|ui| size * 10f64.powf(ui - mean));
    let t = if r.chance(0.25) {
        [0.0; 3]
    } else {
        [0; 3].map(|_| r.uniform(-1.0, 1.0) * 10f64.powf(r.uniform(0.0, 5.0)))
    };
    let stretch: M = [
        [s[0], 0.0, 0.0, 0.0],
        [0.0, s[1], 0.0, 0.0],
        [0.0, 0.0, s[2], 0.0],
    ];
    let mut m = then(&then(&rotation(a1, d1), &stretch), &rotation(a2, d2));
    for (row, ti) in m.iter_mut().zip(t) {
        row[3] = ti;
    }
    let steps = format!(
        "{{ rotate = {{ axis = {}, degrees = {d1:?} }} }}, {{ scale = {} }}, \
         {{ rotate = {{ axis = {}, degrees = {d2:?} }} }}, {{ translate = {} }}",
        v3(a1),
        v3(s),
        v3(a2),
        v3(t)
    );
    // The camera on the lit side of the tangent plane at a point of the shape, near or whole.
    let (p0, n0) = sample(r);
    let (p, n) = (apply(&m, p0), normal_to_world(&m, n0));
    let largest = s.iter().fold(0.0f64, |a, &b| a.max(b)) * extent;
    let smallest = s.iter().fold(f64::INFINITY, |a, &b| a.min(b)) * extent;
    let tangent = unit(cross(n, direction(r)));
    let whole = r.below(3) == 0 && kind != "plane";
    let (camera, look, fov) = if whole {
        let c = apply(&m, centre);
        let towards = unit(add(n, scale(tangent, r.uniform(0.0, 0.8))));
        let mut camera = add(c, scale(towards, largest * r.uniform(3.0, 8.0)));
        if dot(add(camera, scale(p, -1.0)), n) <= 0.0 {
            camera = add(p, scale(towards, largest * 3.0));
        }
        (camera, c, r.uniform(20.0, 60.0))
    } else {
        let towards = unit(add(n, scale(tangent, r.uniform(0.0, 2.5))));
        let near = if r.chance(0.5) { smallest } else { largest };
        let distance = near * 10f64.powf(r.uniform(-0.5, 1.0));
        (add(p, scale(towards, distance)), p, r.uniform(5.0, 60.0))
    };
    let view = unit(add(look, scale(camera, -1.0)));
    let mut up = direction(r);
    while dot(up, view).abs() > 0.9 {
        up = direction(r);
    }
    // One to three lights, one channel each, grazing the point or another facing the camera.
    let mut lights = String::new();
    let count = [1, 1, 2, 3][r.below(4)];
    for (i, colour) in ["[1.0, 0.0, 0.0]", "[0.0, 1.0, 0.0]", "[0.0, 0.0, 1.0]"]
        .iter()
        .take(count)
        .enumerate()
    {
        let (mut q, mut nq) = (p, n);
        if i > 0 && r.chance(0.5) {
            let (p1, n1) = sample(r);
            let (q1, nq1) = (apply(&m, p1), normal_to_world(&m, n1));
            if dot(nq1, add(camera, scale(q1, -1.0))) > 0.0 {
                (q, nq) = (q1, nq1);
            }
        }
        let tq = unit(cross(nq, direction(r)));
        let angle = 10f64.powf(r.uniform(-2.0, 2f64.log10())).to_radians();
        let distance = largest * 10f64.powf(r.uniform(0.2, 2.0));
        let at = add(
            q,
            scale(
                add(scale(tq, angle.cos()), scale(nq, angle.sin())),
                distance,
            ),
        );
        let intensity = (r.uniform(1.0, 100.0) / angle.sin()).min(1e17);
        let _ = write!(
            lights,
            "[[lights]]\nposition = {}\ncolor = {colour}\nintensity = {intensity:?}\n",
            v3(at)
        );
    }
    let (traversal, mesh) = if kind == "mesh" {
        (
            format!(
                "traversal = \"{}\"\n",
                ["software", "hardware", "auto"][r.below(3)]
            ),
            format!("[meshes.ico]\nicosphere = {}\n", [3, 5, 6, 6][r.below(4)]),
        )
    } else {
        (String::new(), String::new())
    };
    let text = format!(
        "# traco-harness acne, seed {seed}: {kind}\n[render]\nwidth = 160\nheight = 120\n\
         sampler = \"grid\"\nshadows = SHADOWS\n{traversal}\n[camera]\nposition = {}\n\
         look_at = {}\nup = {}\nfov = {fov:?}\n\n{mesh}[[objects]]\n{object}transform = [ {steps} ]\n\n\
         {lights}",
        v3(camera),
        v3(look),
        v3(up)
    );
    (kind, text)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cpu(text: &str) -> Film {
        let s = load(text).unwrap();
        render(&s, Backend::Cpu, &RenderOptions::default(), &|_| {})
            .unwrap()
            .film
    }

    #[test]
    fn every_seed_gives_a_scene_that_loads_and_the_same_one_each_time() {
        for seed in 0..64 {
            let (kind, text) = scene_text(seed);
            assert_eq!(scene_text(seed).1, text);
            assert!(text.contains(&format!("type = \"{kind}\"")));
            for shadows in [false, true] {
                load(&with(&text, shadows)).unwrap_or_else(|e| panic!("seed {seed}: {e}\n{text}"));
            }
        }
        assert_ne!(scene_text(0).1, scene_text(1).1);
    }

    /// The count sees a real shadow: a second sphere between the shape and its first light.
    #[test]
    fn the_count_sees_a_shadow_cast_on_the_shape() {
        let text = "[render]\nwidth = 128\nheight = 96\nshadows = SHADOWS\n[camera]\n\
                    position = [4.0, 0.0, 3.0]\nlook_at = [0.0, 0.0, 0.0]\n\
                    [[objects]]\ntype = \"sphere\"\ncenter = [0.0, 0.0, 0.0]\nradius = 1.0\n\
                    [[objects]]\ntype = \"sphere\"\ncenter = [0.0, 0.0, 2.0]\nradius = 0.3\n\
                    [[lights]]\nposition = [0.0, 0.0, 4.0]\nintensity = 20.0\n";
        let (lit, shadowed) = (cpu(&with(text, false)), cpu(&with(text, true)));
        assert!(darker_pixels(&lit, &shadowed) > 50);
        assert_eq!(darker_pixels(&lit, &cpu(&with(text, false))), 0);
        assert_eq!(darker_pixels(&shadowed, &lit), 0, "lighter is not darker");
    }

    #[test]
    fn seeds_are_read_as_a_range() {
        assert_eq!(seeds("3..10"), Ok(3..10));
        assert!(seeds("10..3").is_err());
        assert!(seeds("7").is_err());
    }
}
