//! `traco bench`: medians of warm runs for each backend and sample count, as a Markdown table.

use super::Failure;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use traco::backend::{render, render_noting};
use traco::flags::{twice, whole, MAX_RUNS};
use traco::measure::{machine, median};
use traco::options::{Backend, RenderOptions};
use traco::scene::{self, MAX_IMAGE_SIDE, MAX_SAMPLES};

const DEFAULT_SCENE: &str = "scenes/showcase.toml";

#[derive(clap::Args)]
pub struct BenchArgs {
    /// The scene to time.
    #[arg(default_value = DEFAULT_SCENE)]
    pub scene: PathBuf,
    /// Image width in pixels, 1..=16384.
    #[arg(long, default_value_t = 1280, allow_negative_numbers = true, value_parser = whole::<u32>(1, MAX_IMAGE_SIDE))]
    pub width: u32,
    /// Image height in pixels, 1..=16384.
    #[arg(long, default_value_t = 720, allow_negative_numbers = true, value_parser = whole::<u32>(1, MAX_IMAGE_SIDE))]
    pub height: u32,
    /// Sample counts to time, comma-separated, each 1..=65536. One the scene's sampler cannot take (every
    /// sampler but uniform needs a square, the adaptive one an even number's square) is timed
    /// with the uniform sampler, as a notice and its row say.
    #[arg(long, value_delimiter = ',', default_value = "1,9,16", allow_negative_numbers = true, value_parser = whole::<u32>(1, MAX_SAMPLES))]
    pub samples: Vec<u32>,
    /// Backends to time, comma-separated (cpu, gpu, auto).
    #[arg(long, value_delimiter = ',', default_value = "cpu,gpu")]
    pub backends: Vec<Backend>,
    /// Timed runs after one warm-up run, 1..=1000 (at least 5 for a meaningful median).
    #[arg(long, default_value_t = 5, allow_negative_numbers = true, value_parser = whole::<usize>(1, MAX_RUNS))]
    pub runs: usize,
    /// How the GPU path traces meshes, each timed on its own row, comma-separated (auto,
    /// software, hardware).
    #[arg(long, value_delimiter = ',', default_value = "auto")]
    pub traversal: Vec<scene::Traversal>,
    /// Time the generic GPU kernel instead of the one specialised to the scene.
    #[arg(long)]
    pub no_specialize: bool,
    /// Also write the table to this Markdown file (not an image: `render -o` writes those).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// One row's warm runs: wall seconds, seconds to the first pixel, and M rays/s.
#[derive(Default)]
struct Times {
    wall: Vec<f64>,
    first: Vec<f64>,
    rays: Vec<f64>,
}

pub fn run(args: BenchArgs) -> Result<(), Failure> {
    if let Some(path) = &args.out {
        // An image's name is a mix-up with `render -o`: the table would be text under it.
        if traco::film::OutputFormat::of(path).is_ok() {
            return Err(Failure::Input(format!(
                "--out {}: the table is Markdown text, not an image: name a .md file",
                path.display()
            )));
        }
        super::check_writable(path)?;
    }
    // The CPU path has one traversal and no kernel: asked of it alone, either would be timed
    // as something it is not.
    let cpu_only = args.backends.iter().all(|&b| b == Backend::Cpu);
    let gpu_flag = super::gpu_flag(
        args.traversal != [scene::Traversal::Auto],
        args.no_specialize,
    );
    if let (true, Some(flag)) = (cpu_only, gpu_flag) {
        return Err(Failure::Input(format!(
            "{flag} is the GPU path's, and --backends cpu times the CPU path alone"
        )));
    }
    // A list naming one thing twice would time it twice, as two rows.
    if let Some(twice) = twice(&args.samples)
        .map(|s| format!("--samples names {s} twice"))
        .or_else(|| twice(&args.backends).map(|b| format!("--backends names {} twice", b.name())))
        .or_else(|| twice(&args.traversal).map(|t| format!("--traversal names {} twice", t.name())))
    {
        return Err(Failure::Input(twice));
    }
    let mut base = scene::load_file(&args.scene).map_err(|e| {
        // The default is the repository's showcase, relative to where traco runs.
        let default = !args.scene.exists() && args.scene == Path::new(DEFAULT_SCENE);
        let hint = if default {
            " (the default scene: run from traco's repository, or name a scene)"
        } else {
            ""
        };
        Failure::Input(format!("{e}{hint}"))
    })?;
    // Not over the scene, or a file it reads.
    if let Some(path) = &args.out {
        let inputs = base.inputs.iter().map(PathBuf::as_path);
        super::not_over("--out", path, inputs, "the files the scene reads")?;
    }
    base.render.width = args.width;
    base.render.height = args.height;
    let kernel = if args.no_specialize {
        ", the generic GPU kernel"
    } else {
        ""
    };
    let mut table = format!(
        "Scene `{}` at {}x{}, {} ({}{kernel}); median of {} after one cold run, in rounds over the rows of each sample count.\n\n\
         | backend | device | traversal | spp | median wall (s) | min / max (s) | Mrays/s | first pixel, cold (s) | first pixel, warm (s) |\n\
         |---|---|---|---:|---:|---:|---:|---:|---:|\n",
        args.scene.display(),
        args.width,
        args.height,
        base.render.sampler.name(),
        machine(),
        super::counted(args.runs as u64, "warm run")
    );
    // The CPU path has one traversal: its row is timed once.
    let setups: Vec<(Backend, scene::Traversal)> = args
        .backends
        .iter()
        .flat_map(|&b| match b {
            Backend::Cpu => vec![(b, scene::Traversal::Software)],
            _ => args.traversal.iter().map(|&t| (b, t)).collect(),
        })
        .collect();
    let options = RenderOptions {
        specialize: !args.no_specialize,
        ..RenderOptions::default()
    };
    let mut rows = vec![vec![String::new(); args.samples.len()]; setups.len()];
    let failed = |e| Failure::of_render(&args.scene, e, "--backends cpu");
    // Every sample count is checked before anything is timed. One that the scene's sampler
    // cannot take is timed with the uniform sampler; any other bad setting is the user's to fix.
    let scenes = args
        .samples
        .iter()
        .map(|&samples| {
            let mut s = base.clone();
            s.render.samples = samples;
            let Err(why) = scene::check_settings(&s.render) else {
                return Ok(s);
            };
            s.render.sampler = scene::SamplerKind::Uniform;
            scene::check_settings(&s.render)
                .map_err(|e| Failure::of_command_line(&args.scene, e))?;
            super::progress::say(
                super::progress::Mode::Plain,
                "notice",
                &format!("{samples} samples timed with the uniform sampler: {why}"),
            );
            Ok(s)
        })
        .collect::<Result<Vec<_>, Failure>>()?;
    // Each sample count's runs go in rounds over its rows, so that the machine's drift, which
    // moves whole minutes of runs on shared cores, stays out of the rows' ratios.
    for (column, (&samples, at)) in args.samples.iter().zip(&scenes).enumerate() {
        // A count the scene's sampler cannot take says which sampler timed it.
        let spp = if at.render.sampler == base.render.sampler {
            samples.to_string()
        } else {
            format!("{samples} ({})", at.render.sampler.name())
        };
        let mut timed = Vec::new();
        for &(backend, traversal) in &setups {
            let mut s = at.clone();
            s.render.traversal = traversal;
            // `auto` says which backend it took in the cold run of each row, not at every run.
            let cold = render(&s, backend, &options, &|_| {}).map_err(failed)?;
            timed.push((s, backend, traversal, cold, Times::default()));
        }
        for _ in 0..args.runs {
            for (s, backend, _, _, times) in &mut timed {
                let out = render_noting(s, *backend, &options, &|_| {}, &|_| {}).map_err(failed)?;
                let seconds = out.elapsed.as_secs_f64();
                times.wall.push(seconds);
                times.first.push(out.first_pixel.as_secs_f64());
                times.rays.push(out.counts.total() as f64 / seconds / 1e6);
            }
        }
        for (line, (_, backend, traversal, cold, mut times)) in timed.into_iter().enumerate() {
            let (lo, hi) = (
                times.wall.iter().cloned().fold(f64::INFINITY, f64::min),
                times.wall.iter().cloned().fold(0.0, f64::max),
            );
            // A row of `auto` that took the CPU path has no traversal to name; `auto` on the
            // GPU path names what it took, which depends on the host (plan::hardware_traversal).
            let traversal = match (cold.device.starts_with("cpu"), traversal) {
                (true, _) => "–",
                (false, scene::Traversal::Auto) if cold.ray_queries => "auto: hardware",
                (false, scene::Traversal::Auto) => "auto: software",
                (false, t) => t.name(),
            };
            let row = format!(
                "| {} | {} | {} | {} | {:.3} | {:.3} / {:.3} | {:.2} | {:.3} | {:.3} |",
                backend.name(),
                cold.device,
                traversal,
                spp,
                median(&mut times.wall),
                lo,
                hi,
                median(&mut times.rays),
                cold.first_pixel.as_secs_f64(),
                median(&mut times.first)
            );
            super::print_log(&super::progress::shown(&row));
            rows[line][column] = row;
        }
    }
    for row in rows.iter().flatten() {
        let _ = writeln!(table, "{row}");
    }
    super::print_out(&table);
    if let Some(path) = &args.out {
        traco::outputs::write_whole(path, |out| Ok(out.write_all(table.as_bytes())?))
            .map_err(Failure::Other)?;
    }
    Ok(())
}
