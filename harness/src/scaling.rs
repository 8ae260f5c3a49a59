//! `traco-harness scaling`: render time against scene size, with the BVHs and by brute force, on both
//! paths. A torus from 1,000 to 1,000,000 triangles at the same screen coverage, and a lattice
//! of 1 to 100,000 spheres filling the same volume. Writes Markdown, CSV and a plot (SVG, PNG).

use crate::input;
use crate::plot::{Panel, Plot, Series};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;
use traco::backend::render;
use traco::flags::{whole, MAX_RUNS};
use traco::measure::{machine, median};
use traco::options::{Backend, RenderOptions};
use traco::scene::procedural::MAX_TORUS_TRIANGLES;
use traco::scene::{self, Scene, MAX_IMAGE_SIDE};

/// The most spheres a lattice may have: its scene's text is some 100 bytes a sphere.
const MAX_LATTICE: u32 = 1_000_000;

#[derive(clap::Args)]
pub struct ScalingArgs {
    /// Triangle counts of the torus, comma-separated, each in 18..=16777216 (each reached to
    /// within a few percent).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "1000,10000,100000,1000000",
        allow_negative_numbers = true,
        value_parser = whole::<u64>(18, MAX_TORUS_TRIANGLES as u32)
    )]
    pub triangles: Vec<u64>,
    /// Sphere counts of the lattice, comma-separated, each in 1..=1000000.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "1,10,100,1000,10000,100000",
        allow_negative_numbers = true,
        value_parser = whole::<u64>(1, MAX_LATTICE)
    )]
    pub instances: Vec<u64>,
    /// Width and height of the (square) image, 1..=16384; one sample per pixel.
    #[arg(long, default_value_t = 96, allow_negative_numbers = true, value_parser = whole::<u32>(1, MAX_IMAGE_SIDE))]
    pub width: u32,
    /// Brute force is not run above this many triangles or instances (at a million it takes
    /// minutes a run here).
    #[arg(long, default_value_t = 100_000, allow_negative_numbers = true, value_parser = whole::<u64>(0, u32::MAX))]
    pub brute_force_limit: u64,
    /// Timed runs after one warm-up run, 1..=1000.
    #[arg(long, default_value_t = 5, allow_negative_numbers = true, value_parser = whole::<usize>(1, MAX_RUNS))]
    pub runs: usize,
    /// Paths to time, comma-separated (cpu, gpu).
    #[arg(long, value_delimiter = ',', default_value = "cpu,gpu", value_parser = crate::path)]
    pub backends: Vec<Backend>,
    /// Directory for scaling.md, scaling.csv, scaling.svg and scaling.png.
    #[arg(long, default_value = "docs/scaling")]
    pub out: PathBuf,
}

/// lavapipe before Mesa 25 ends every loop of an invocation after 65,535 iterations in all:
/// brute force over more than this many triangles or instances per ray (a camera and a shadow
/// ray per pixel) cannot finish there, so it is not run.
const LAVAPIPE_BRUTE_FORCE_LIMIT: u64 = 25_000;

/// How rays find what they hit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Way {
    Bvh,
    BruteForce,
    /// The GPU's meshes through the adapter's ray queries (`--traversal hardware`).
    RayQueries,
}

impl Way {
    fn name(self) -> &'static str {
        ["BVH", "brute force", "ray queries"][self as usize]
    }

    fn csv_name(self) -> &'static str {
        ["bvh", "brute_force", "ray_queries"][self as usize]
    }
}

struct Row {
    series: &'static str,
    size: u64,
    backend: Backend,
    way: Way,
    /// None: not run, for the reason in `note`.
    seconds: Option<f64>,
    build_seconds: f64,
    note: &'static str,
}

fn header(width: u32) -> String {
    format!(
        "[render]\nwidth = {width}\nheight = {width}\nsamples = 1\nmax_depth = 0\n\
         [camera]\nposition = [0.0, -3.0, 2.6]\nlook_at = [0.0, 0.0, 0.0]\nup = [0.0, 0.0, 1.0]\n\
         [[lights]]\nposition = [2.0, -3.0, 5.0]\n"
    )
}

/// A torus of about `n` triangles, twice as many segments around its ring as around its tube.
fn torus(n: u64, width: u32) -> String {
    let tube = ((n as f64 / 4.0).sqrt().round() as u64).max(3);
    let ring = ((n as f64 / (2.0 * tube as f64)).round() as u64).max(3);
    header(width)
        + &format!(
            "[meshes.torus]\ntorus = [{ring}, {tube}]\n[[objects]]\ntype = \"mesh\"\nmesh = \"torus\"\n"
        )
}

/// `n` spheres on a cubic lattice filling [-1, 1]³, whatever `n`.
fn lattice(n: u64, width: u32) -> String {
    let side = (n as f64).cbrt().ceil().max(1.0) as u64;
    let spacing = 2.0 / side as f64;
    let mut text = header(width);
    for i in 0..n {
        let c = |k: u64| -1.0 + spacing * (k as f64 + 0.5);
        let _ = write!(
            text,
            "[[objects]]\ntype = \"sphere\"\ncenter = [{:?}, {:?}, {:?}]\nradius = {:?}\n",
            c(i % side),
            c(i / side % side),
            c(i / (side * side)),
            0.35 * spacing
        );
    }
    text
}

/// The median of `runs` calls of `f`, in seconds.
fn timed(runs: usize, mut f: impl FnMut()) -> f64 {
    let mut t: Vec<f64> = (0..runs)
        .map(|_| {
            let start = Instant::now();
            f();
            start.elapsed().as_secs_f64()
        })
        .collect();
    median(&mut t)
}

/// The time to build the scene's BVHs: the torus's mesh BVH or the lattice's top-level one.
fn build_seconds(scene: &Scene, runs: usize) -> f64 {
    match scene.meshes.first() {
        Some(mesh) => {
            let bounds = traco::geometry::Aabb::of_triangles(mesh.positions(), mesh.triangles());
            timed(runs, || {
                drop(traco::bvh::build(&bounds, traco::bvh::TRIANGLE_LEAVES))
            })
        }
        None => {
            let mut s = scene.clone();
            timed(runs, || s.build_tlas())
        }
    }
}

pub fn run(args: ScalingArgs) -> anyhow::Result<()> {
    crate::report::check_dir(&args.out, "--out")?;
    crate::once("--triangles", &args.triangles, u64::to_string)?;
    crate::once("--instances", &args.instances, u64::to_string)?;
    crate::once("--backends", &args.backends, |b| b.name().to_string())?;
    let gpu = args
        .backends
        .contains(&Backend::Gpu)
        .then(|| traco::gpu::Gpu::get(None).ok())
        .flatten();
    let lavapipe = gpu
        .as_ref()
        .is_some_and(|g| traco::gpu::adapter::has_loop_budget(&g.info));
    let ray_queries = gpu.as_ref().is_some_and(|g| g.ray_query);
    let mut device = String::new();
    let mut rows = Vec::new();
    let cases = args
        .triangles
        .iter()
        .map(|&n| ("torus", n))
        .chain(args.instances.iter().map(|&n| ("lattice", n)));
    for (series, n) in cases {
        let text = match series {
            "torus" => torus(n, args.width),
            _ => lattice(n, args.width),
        };
        // The scene is made here, not a file: a fault in it is the flag's that sized it.
        let flag = match series {
            "torus" => "--triangles",
            _ => "--instances",
        };
        let base = scene::load_str(&text, Path::new("scaling.toml"), Path::new("."))
            .map_err(|e| input(format!("{flag} {n}: {}", e.message)))?;
        let size = match series {
            "torus" => base.triangle_count() as u64,
            _ => base.instances.len() as u64,
        };
        let build = build_seconds(&base, args.runs);
        for &backend in &args.backends {
            // Ray queries where the GPU has them, for the torus (the lattice has no mesh).
            let hardware = backend == Backend::Gpu && ray_queries && series == "torus";
            let ways: &[Way] = if hardware {
                &[Way::Bvh, Way::BruteForce, Way::RayQueries]
            } else {
                &[Way::Bvh, Way::BruteForce]
            };
            for &way in ways {
                let bvh = way != Way::BruteForce;
                let mut row = Row {
                    series,
                    size,
                    backend,
                    way,
                    seconds: None,
                    build_seconds: build,
                    note: "",
                };
                if !bvh && size > args.brute_force_limit {
                    row.note = "above --brute-force-limit";
                    rows.push(row);
                    continue;
                }
                if backend == Backend::Gpu && !bvh && lavapipe && size > LAVAPIPE_BRUTE_FORCE_LIMIT
                {
                    row.note = "beyond the loop limit of lavapipe before Mesa 25";
                    rows.push(row);
                    continue;
                }
                let mut s = base.clone();
                s.render.bvh = bvh;
                s.render.traversal = match way {
                    Way::RayQueries => scene::Traversal::Hardware,
                    _ => scene::Traversal::Software,
                };
                let options = RenderOptions::default();
                let cold = render(&s, backend, &options, &|_| {})?;
                if backend == Backend::Gpu {
                    device = cold.device.clone();
                }
                let mut wall: Vec<f64> = (0..args.runs)
                    .map(|_| {
                        render(&s, backend, &options, &|_| {}).map(|o| o.elapsed.as_secs_f64())
                    })
                    .collect::<Result<_, _>>()?;
                row.seconds = Some(median(&mut wall));
                eprintln!(
                    "scaling {series} {size} | {} | {}: {:.4} s (build {:.4} s)",
                    backend.name(),
                    way.name(),
                    row.seconds.unwrap(),
                    build
                );
                rows.push(row);
            }
        }
    }
    let caption = format!(
        "{w}x{w} px, 1 spp, median of {} warm runs; CPU: {}; GPU: {}",
        args.runs,
        machine(),
        if device.is_empty() {
            "not measured".into()
        } else {
            device
        },
        w = args.width
    );
    let plot = plot(&rows, &args.backends, &caption);
    crate::report::write(
        &args.out,
        "scaling",
        markdown(&rows, &caption),
        csv(&rows),
        &plot,
    )
}

fn line_name(backend: Backend, way: Way) -> String {
    format!("{}, {}", backend.name(), way.name())
}

fn seconds(rows: &[Row], series: &str, size: u64, backend: Backend, way: Way) -> Option<f64> {
    rows.iter()
        .find(|r| r.series == series && r.size == size && r.backend == backend && r.way == way)
        .and_then(|r| r.seconds)
}

fn markdown(rows: &[Row], caption: &str) -> String {
    let mut t = format!(
        "{caption}.\n\n| scene | size | backend | traversal | median wall (s) | BVH build (s) |\n|---|---:|---|---|---:|---:|\n"
    );
    for r in rows {
        let _ = writeln!(
            t,
            "| {} | {} | {} | {} | {} | {:.4} |",
            if r.series == "torus" {
                "torus (triangles)"
            } else {
                "sphere lattice (instances)"
            },
            r.size,
            r.backend.name(),
            r.way.name(),
            r.seconds
                .map_or(format!("not run: {}", r.note), |s| format!("{s:.4}")),
            r.build_seconds
        );
    }
    // The scaling targets of docs/BENCHMARKS.md, read off the table.
    for backend in [Backend::Cpu, Backend::Gpu] {
        let mut sizes: Vec<u64> = rows
            .iter()
            .filter(|r| r.series == "torus")
            .map(|r| r.size)
            .collect();
        sizes.dedup();
        let (Some(&lo), Some(&hi)) = (sizes.iter().min(), sizes.iter().max()) else {
            continue;
        };
        // Time of (size, way) `slow` over `fast`, where both were run.
        let ratio = |slow: (u64, Way), fast: (u64, Way)| {
            Some(
                seconds(rows, "torus", slow.0, backend, slow.1)?
                    / seconds(rows, "torus", fast.0, backend, fast.1)?,
            )
        };
        let b = backend.name();
        if let Some(r) = ratio((hi, Way::Bvh), (lo, Way::Bvh)) {
            let _ = writeln!(
                t,
                "\n{b}: {hi} triangles take {r:.2}× the time of {lo} (BVH)."
            );
        }
        for &size in sizes.iter().filter(|&&s| (50_000..=200_000).contains(&s)) {
            if let Some(r) = ratio((size, Way::BruteForce), (size, Way::Bvh)) {
                let _ = writeln!(
                    t,
                    "\n{b}: at {size} triangles the BVH is {r:.0}× faster than brute force."
                );
            }
        }
        for &size in &sizes {
            if let Some(r) = ratio((size, Way::RayQueries), (size, Way::Bvh)) {
                let _ = writeln!(
                    t,
                    "\n{b}: at {size} triangles ray queries take {r:.2}× the time of the kernel's BVH walk."
                );
            }
        }
    }
    t
}

fn csv(rows: &[Row]) -> String {
    let mut t = String::from("scene,size,backend,traversal,median_seconds,build_seconds\n");
    for r in rows {
        let _ = writeln!(
            t,
            "{},{},{},{},{},{:.6}",
            r.series,
            r.size,
            r.backend.name(),
            r.way.csv_name(),
            r.seconds.map_or(String::new(), |s| format!("{s:.6}")),
            r.build_seconds
        );
    }
    t
}

fn plot(rows: &[Row], backends: &[Backend], caption: &str) -> Plot {
    let mut lines: Vec<(Backend, Way)> = backends
        .iter()
        .flat_map(|&b| [(b, Way::Bvh), (b, Way::BruteForce)])
        .collect();
    if rows.iter().any(|r| r.way == Way::RayQueries) {
        lines.push((Backend::Gpu, Way::RayQueries));
    }
    let panel = |series: &str, title: &str, x_label: &str| Panel {
        title: title.into(),
        x_label: x_label.into(),
        y_label: "median wall time (s)".into(),
        series: lines
            .iter()
            .map(|&(backend, way)| Series {
                name: line_name(backend, way),
                points: rows
                    .iter()
                    .filter(|r| r.series == series && r.backend == backend && r.way == way)
                    .filter_map(|r| r.seconds.map(|s| (r.size as f64, s)))
                    .collect(),
            })
            .collect(),
    };
    Plot {
        panels: vec![
            panel("torus", "torus: time against triangles", "triangles"),
            panel(
                "lattice",
                "sphere lattice: time against instances",
                "instances",
            ),
        ],
        legend: lines.iter().map(|&(b, way)| line_name(b, way)).collect(),
        caption: caption.into(),
    }
}
