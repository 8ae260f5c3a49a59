//! `traco-harness tradeoff`: run time against error. For each scene and configuration (backend,
//! sampler, samples per pixel, kernel specialisation, pruning, the adaptive sampler's threshold),
//! the median wall time of warm runs, its median ratio to its path's stratified 16 samples within
//! each round, and the error against a high-quality reference: RMSE and PSNR of the linear values
//! and mean FLIP of the sRGB images; and each path's cheapest adaptive point at that yardstick's
//! error. Writes a Markdown table, a CSV file and a plot of error against time (log-log, SVG and
//! PNG).

use crate::input;
use anyhow::Context;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use traco::backend::render;
use traco::compare::{flip_mean, psnr, rmse};
use traco::film::Film;
use traco::flags::{number_in, whole, MAX_RUNS};
use traco::measure::{machine, median};
use traco::options::{Backend, RenderOptions};
use traco::scene::{self, SamplerKind, Scene, MAX_IMAGE_SIDE, MAX_SAMPLES};

#[derive(clap::Args)]
pub struct TradeoffArgs {
    /// Scenes to measure.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "scenes/showcase.toml,scenes/seed-room.toml,scenes/refraction.toml,scenes/instancing.toml"
    )]
    pub scenes: Vec<PathBuf>,
    /// Image width, 1..=16384; the height keeps each scene's aspect ratio.
    #[arg(long, default_value_t = 160, allow_negative_numbers = true, value_parser = whole::<u32>(1, MAX_IMAGE_SIDE))]
    pub width: u32,
    /// Samples per pixel along each line, comma-separated (perfect squares).
    #[arg(long, value_delimiter = ',', default_value = "1,4,16,64", allow_negative_numbers = true, value_parser = whole::<u32>(1, MAX_SAMPLES))]
    pub samples: Vec<u32>,
    /// Timed runs after one warm-up run, 1..=1000.
    #[arg(long, default_value_t = 5, allow_negative_numbers = true, value_parser = whole::<usize>(1, MAX_RUNS))]
    pub runs: usize,
    /// Samples of the reference (grid sampler, CPU path, f64): a perfect square.
    #[arg(long, default_value_t = 256, allow_negative_numbers = true, value_parser = whole::<u32>(1, MAX_SAMPLES))]
    pub reference_samples: u32,
    /// Where the references are cached, under a hash of the scene and settings.
    #[arg(long, default_value = "target/traco-references")]
    pub cache: PathBuf,
    /// Only these configurations (by name, as the table gives them, comma-separated; a name's
    /// own comma, as in "cpu stratified, no pruning", is read as part of it); all without.
    #[arg(long)]
    pub configs: Option<String>,
    /// The adaptive sampler's thresholds (`[render] adaptive_threshold`), comma-separated: the
    /// adaptive configurations run at each; without, at each scene's own.
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true, value_parser = number_in(scene::FRACTION))]
    pub adaptive_threshold: Vec<f64>,
    /// Directory for tradeoff.md, tradeoff.csv, tradeoff.svg and tradeoff.png.
    #[arg(long, default_value = "docs/tradeoff")]
    pub out: PathBuf,
}

/// The adaptive sampler's yardstick: its path's stratified sampler at this many samples.
const YARDSTICK_SAMPLES: u32 = 16;

/// One line of the plot: a way of rendering, measured at every sample count.
#[derive(Clone, Copy)]
struct Config {
    name: &'static str,
    backend: Backend,
    sampler: SamplerKind,
    specialize: bool,
    min_weight: f64,
    bvh: bool,
}

const CONFIGS: [Config; 10] = [
    Config {
        name: "cpu stratified",
        backend: Backend::Cpu,
        sampler: SamplerKind::Stratified,
        specialize: true,
        min_weight: scene::DEFAULT_MIN_WEIGHT,
        bvh: true,
    },
    Config {
        name: "cpu uniform",
        backend: Backend::Cpu,
        sampler: SamplerKind::Uniform,
        specialize: true,
        min_weight: scene::DEFAULT_MIN_WEIGHT,
        bvh: true,
    },
    Config {
        name: "cpu adaptive",
        backend: Backend::Cpu,
        sampler: SamplerKind::Adaptive,
        specialize: true,
        min_weight: scene::DEFAULT_MIN_WEIGHT,
        bvh: true,
    },
    Config {
        name: "cpu stratified, no pruning",
        backend: Backend::Cpu,
        sampler: SamplerKind::Stratified,
        specialize: true,
        min_weight: 0.0,
        bvh: true,
    },
    Config {
        name: "cpu stratified, pruning 0.01",
        backend: Backend::Cpu,
        sampler: SamplerKind::Stratified,
        specialize: true,
        min_weight: 0.01,
        bvh: true,
    },
    Config {
        name: "cpu stratified, no BVH",
        backend: Backend::Cpu,
        sampler: SamplerKind::Stratified,
        specialize: true,
        min_weight: scene::DEFAULT_MIN_WEIGHT,
        bvh: false,
    },
    Config {
        name: "gpu stratified",
        backend: Backend::Gpu,
        sampler: SamplerKind::Stratified,
        specialize: true,
        min_weight: scene::DEFAULT_MIN_WEIGHT,
        bvh: true,
    },
    Config {
        name: "gpu uniform",
        backend: Backend::Gpu,
        sampler: SamplerKind::Uniform,
        specialize: true,
        min_weight: scene::DEFAULT_MIN_WEIGHT,
        bvh: true,
    },
    Config {
        name: "gpu adaptive",
        backend: Backend::Gpu,
        sampler: SamplerKind::Adaptive,
        specialize: true,
        min_weight: scene::DEFAULT_MIN_WEIGHT,
        bvh: true,
    },
    Config {
        name: "gpu stratified, generic kernel",
        backend: Backend::Gpu,
        sampler: SamplerKind::Stratified,
        specialize: false,
        min_weight: scene::DEFAULT_MIN_WEIGHT,
        bvh: true,
    },
];

struct Point {
    scene: String,
    config: Config,
    /// The adaptive sampler's threshold where `--adaptive-threshold` gave several.
    threshold: Option<f64>,
    samples: u32,
    seconds: f64,
    /// The median over rounds of its time over its path's stratified 16 samples' time in the
    /// same round (the adaptive sampler's yardstick), where both were timed: a round's two
    /// renders are seconds apart, so the machine's drift over minutes cancels.
    per_round: Option<f64>,
    rmse: f64,
    psnr: f64,
    flip: f32,
}

impl Point {
    /// The configuration's name, and its threshold where several were run.
    fn label(&self) -> String {
        match self.threshold {
            Some(t) => format!("{}, threshold {t}", self.config.name),
            None => self.config.name.to_string(),
        }
    }

    /// Its line in the plot: a configuration over its sample counts, or, where several
    /// thresholds were run, the adaptive sampler at one sample count over its thresholds.
    fn series(&self) -> String {
        match self.threshold {
            Some(_) => format!("{}, thresholds, at most {}", self.config.name, self.samples),
            None => self.config.name.to_string(),
        }
    }

    /// Its path's stratified 16 samples with every default: the adaptive sampler's yardstick.
    fn is_yardstick(&self) -> bool {
        let c = &self.config;
        c.sampler == SamplerKind::Stratified
            && c.specialize
            && c.min_weight == scene::DEFAULT_MIN_WEIGHT
            && c.bvh
            && self.samples == YARDSTICK_SAMPLES
    }
}

/// A path's adaptive sampler at its yardstick's error on one scene: of its points (every
/// threshold and sample count) whose RMSE is at most the yardstick's, the one that took the
/// least time per round; `None` where none got there.
struct EqualError<'a> {
    yardstick: &'a Point,
    adaptive: Option<&'a Point>,
}

fn equal_error(points: &[Point]) -> Vec<EqualError<'_>> {
    points
        .iter()
        .filter(|y| y.is_yardstick())
        .filter_map(|yardstick| {
            let mine: Vec<&Point> = points
                .iter()
                .filter(|p| {
                    p.scene == yardstick.scene
                        && p.config.backend == yardstick.config.backend
                        && p.config.sampler == SamplerKind::Adaptive
                })
                .collect();
            if mine.is_empty() {
                return None;
            }
            let adaptive = mine
                .into_iter()
                .filter(|p| p.rmse <= yardstick.rmse)
                .filter_map(|p| Some((p, p.per_round?)))
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .map(|(p, _)| p);
            Some(EqualError {
                yardstick,
                adaptive,
            })
        })
        .collect()
}

/// The reference's settings: the grid sampler at `samples`, every ray kept; checked.
fn reference_settings(
    render: &scene::RenderSettings,
    samples: u32,
) -> anyhow::Result<scene::RenderSettings> {
    let s = scene::RenderSettings {
        samples,
        sampler: SamplerKind::Grid,
        min_weight: 0.0,
        ..render.clone()
    };
    scene::check_settings(&s).map_err(|e| input(format!("--reference-samples: {e}")))?;
    Ok(s)
}

/// `render` as `config` renders it at `samples` (and `threshold`, if given), checked; None
/// where the adaptive sampler is asked for fewer than the 4 its first pass alone takes.
fn case_settings(
    render: &scene::RenderSettings,
    config: &Config,
    samples: u32,
    threshold: Option<f64>,
) -> anyhow::Result<Option<scene::RenderSettings>> {
    if config.sampler == SamplerKind::Adaptive && samples < 4 {
        return Ok(None);
    }
    let s = scene::RenderSettings {
        samples,
        sampler: config.sampler,
        min_weight: config.min_weight,
        bvh: config.bvh,
        adaptive_threshold: threshold.unwrap_or(render.adaptive_threshold),
        ..render.clone()
    };
    scene::check_settings(&s).map_err(|e| input(format!("--samples: {e}")))?;
    Ok(Some(s))
}

/// The reference image: cached under a hash of the scene file, the settings and traco's version.
fn reference(path: &Path, base: &Scene, args: &TradeoffArgs) -> anyhow::Result<Film> {
    let text = std::fs::read(path).with_context(|| path.display().to_string())?;
    let mut key = text;
    key.extend(
        format!(
            "|{}x{}|{} grid|{}",
            base.render.width,
            base.render.height,
            args.reference_samples,
            env!("CARGO_PKG_VERSION")
        )
        .bytes(),
    );
    let file = args.cache.join(format!(
        "{:016x}.exr",
        traco::scene::fnv1a(traco::scene::FNV_OFFSET, &key)
    ));
    if let Ok(film) = Film::read(&file) {
        return Ok(film);
    }
    let mut s = base.clone();
    s.render = reference_settings(&base.render, args.reference_samples)?;
    eprintln!(
        "tradeoff: rendering the reference of {} ({} spp)",
        path.display(),
        args.reference_samples
    );
    let film = render(&s, Backend::Cpu, &RenderOptions::default(), &|_| {})?.film;
    std::fs::create_dir_all(&args.cache)
        .with_context(|| format!("cannot write {}", args.cache.display()))?;
    film.write(&file)?;
    Ok(film)
}

pub fn run(args: TradeoffArgs) -> anyhow::Result<()> {
    crate::report::check_dir(&args.out, "--out")?;
    crate::once("--samples", &args.samples, u32::to_string)?;
    crate::once(
        "--adaptive-threshold",
        &args.adaptive_threshold,
        f64::to_string,
    )?;
    crate::report::check_dir(&args.cache, "--cache")?;
    for &t in &args.adaptive_threshold {
        let render = scene::RenderSettings {
            adaptive_threshold: t,
            ..Default::default()
        };
        scene::check_settings(&render).map_err(|e| input(format!("--adaptive-threshold: {e}")))?;
    }
    // None: the scene's own threshold.
    let thresholds: Vec<Option<f64>> = if args.adaptive_threshold.is_empty() {
        vec![None]
    } else {
        args.adaptive_threshold.iter().copied().map(Some).collect()
    };
    let named = thresholds.len() > 1;
    let wanted = match &args.configs {
        Some(text) => config_names(text).map_err(|e| input(format!("--configs: {e}")))?,
        None => Vec::new(),
    };
    // Given and empty is not "all": that is leaving the flag out.
    if args.configs.is_some() && wanted.is_empty() {
        return Err(input(
            "--configs names no configuration; leave it out for all of them",
        ));
    }
    let configs: Vec<Config> = CONFIGS
        .into_iter()
        .filter(|k| wanted.is_empty() || wanted.contains(&k.name))
        .collect();
    // The adaptive sampler's first pass alone takes 4 samples: a run of nothing but adaptive
    // configurations below that would time nothing and write an empty report.
    let runs_any = configs
        .iter()
        .any(|c| c.sampler != SamplerKind::Adaptive || args.samples.iter().any(|&s| s >= 4));
    if !runs_any {
        return Err(input(
            "--samples: the adaptive configurations need at least 4 samples, and no other configuration was asked for",
        ));
    }
    // Every sample count each sampler is asked for, and the reference's, before any render:
    // the references take minutes.
    let defaults = scene::RenderSettings::default();
    reference_settings(&defaults, args.reference_samples)?;
    for config in &configs {
        for &samples in &args.samples {
            case_settings(&defaults, config, samples, None)?;
        }
    }
    // Scenes are named by their file's stem in the report: two of one stem would be one.
    for (i, a) in args.scenes.iter().enumerate() {
        if let Some(b) = args.scenes[..i]
            .iter()
            .find(|b| b.file_stem() == a.file_stem())
        {
            return Err(input(format!(
                "--scenes: {} and {} have one name in the report; copy one under another",
                b.display(),
                a.display()
            )));
        }
    }
    let mut points = Vec::new();
    let mut device = String::new();
    for path in &args.scenes {
        let mut base = scene::load_file(path).map_err(|e| input(e.to_string()))?;
        let aspect = base.render.height as f64 / base.render.width as f64;
        base.render.width = args.width;
        base.render.height = ((args.width as f64 * aspect).round() as u32).max(1);
        scene::check_settings(&base.render).map_err(|e| input(format!("--width: {e}")))?;
        let reference = reference(path, &base, &args)?;
        let name = path
            .file_stem()
            .unwrap_or_default()
            .to_string_lossy()
            .into_owned();
        // Every case once cold (its error, and a warm-up), then the timed runs in rounds over
        // all the cases: this machine's speed drifts within minutes, and interleaving keeps
        // the drift out of the ratios between configurations.
        let mut cases = Vec::new();
        let runs = configs.iter().flat_map(|&config| {
            let at: &[Option<f64>] = if config.sampler == SamplerKind::Adaptive {
                &thresholds
            } else {
                &[None]
            };
            at.iter().map(move |&t| (config, t))
        });
        for (config, threshold) in runs {
            for &samples in &args.samples {
                let Some(settings) = case_settings(&base.render, &config, samples, threshold)?
                else {
                    continue;
                };
                let mut s = base.clone();
                s.render = settings;
                let options = RenderOptions {
                    specialize: config.specialize,
                    ..RenderOptions::default()
                };
                let cold = render(&s, config.backend, &options, &|_| {})?;
                if config.backend == Backend::Gpu {
                    device = cold.device.clone();
                }
                let e = rmse(&reference, &cold.film);
                let flip = flip_mean(&reference, &cold.film);
                cases.push((
                    s,
                    options,
                    Point {
                        scene: name.clone(),
                        config,
                        threshold: threshold.filter(|_| named),
                        samples,
                        seconds: 0.0,
                        per_round: None,
                        rmse: e,
                        psnr: psnr(e),
                        flip,
                    },
                ));
            }
        }
        let mut walls = vec![Vec::with_capacity(args.runs); cases.len()];
        for _ in 0..args.runs {
            for ((s, options, p), wall) in cases.iter().zip(&mut walls) {
                let out = render(s, p.config.backend, options, &|_| {})?;
                wall.push(out.elapsed.as_secs_f64());
            }
        }
        let yardstick = |backend: Backend| {
            cases
                .iter()
                .position(|(_, _, p)| p.config.backend == backend && p.is_yardstick())
        };
        let per_round: Vec<Option<f64>> = cases
            .iter()
            .zip(&walls)
            .map(|((_, _, p), wall)| {
                let of = &walls[yardstick(p.config.backend)?];
                let mut ratios: Vec<f64> = wall.iter().zip(of).map(|(a, b)| a / b).collect();
                Some(median(&mut ratios))
            })
            .collect();
        for (((_, _, mut p), mut wall), per_round) in cases.into_iter().zip(walls).zip(per_round) {
            p.per_round = per_round;
            p.seconds = median(&mut wall);
            let name = p.label();
            eprintln!(
                "tradeoff {} | {name} | {} spp: {:.4} s, RMSE {:.5}, PSNR {:.2} dB, FLIP {:.4}",
                p.scene, p.samples, p.seconds, p.rmse, p.psnr, p.flip
            );
            points.push(p);
        }
    }
    let listed: Vec<String> = args.adaptive_threshold.iter().map(f64::to_string).collect();
    let threshold = match listed.len() {
        0 => String::new(),
        1 => format!("; adaptive threshold {}", listed[0]),
        _ => format!("; adaptive thresholds {}", listed.join(", ")),
    };
    let caption = format!(
        "{} px wide; median of {} warm runs, in rounds over the configurations; error against the CPU path's {} spp grid render{}; \
         CPU: {}; GPU: {}",
        args.width,
        args.runs,
        args.reference_samples,
        threshold,
        machine(),
        if device.is_empty() {
            "not measured".into()
        } else {
            device
        }
    );
    let plot = plot(&points, &caption);
    crate::report::write(
        &args.out,
        "tradeoff",
        markdown(&points, &caption),
        csv(&points),
        &plot,
    )
}

fn markdown(points: &[Point], caption: &str) -> String {
    let mut t = format!(
        "{caption}.\n\n| scene | configuration | spp | median wall (s) | ÷ stratified 16, per round | RMSE | PSNR (dB) | mean FLIP |\n|---|---|---:|---:|---:|---:|---:|---:|\n"
    );
    for p in points {
        let per_round = p.per_round.map_or("–".into(), |r| format!("{r:.3}"));
        let name = p.label();
        let _ = writeln!(
            t,
            "| {} | {name} | {} | {:.4} | {per_round} | {:.5} | {:.2} | {:.4} |",
            p.scene, p.samples, p.seconds, p.rmse, p.psnr, p.flip
        );
    }
    let rows = equal_error(points);
    if !rows.is_empty() {
        t.push_str(
            "\nAt stratified 16's error: of each path's adaptive points (every threshold and sample count) whose RMSE is at most its stratified 16 samples', the one with the least time per round.\n\n\
             | scene | path | stratified 16: RMSE | adaptive | spp | ÷ stratified 16, per round | RMSE ratio |\n|---|---|---:|---|---:|---:|---:|\n",
        );
    }
    for row in rows {
        let y = row.yardstick;
        let path = y.config.name.split(' ').next().unwrap_or_default();
        let _ = match row.adaptive {
            Some(a) => writeln!(
                t,
                "| {} | {path} | {:.5} | {} | {} | {:.3} | {:.3} |",
                y.scene,
                y.rmse,
                a.label(),
                a.samples,
                a.per_round.unwrap_or(f64::NAN),
                a.rmse / y.rmse
            ),
            None => writeln!(
                t,
                "| {} | {path} | {:.5} | none got there | – | – | – |",
                y.scene, y.rmse
            ),
        };
    }
    t
}

fn csv(points: &[Point]) -> String {
    let mut t = String::from(
        "scene,configuration,samples,median_seconds,per_round_over_stratified_16,rmse,psnr_db,mean_flip\n",
    );
    for p in points {
        let per_round = p.per_round.map_or(String::new(), |r| format!("{r:.4}"));
        let name = p.label();
        let _ = writeln!(
            t,
            // Configuration names hold commas: quoted, as RFC 4180 has it.
            "{},\"{name}\",{},{:.6},{per_round},{:.6},{:.3},{:.5}",
            p.scene, p.samples, p.seconds, p.rmse, p.psnr, p.flip
        );
    }
    t
}

/// One log-log panel per scene (RMSE against seconds), a line per configuration.
fn plot(points: &[Point], caption: &str) -> super::plot::Plot {
    use crate::plot::{Panel, Plot, Series};
    let mut scenes: Vec<&str> = points.iter().map(|p| p.scene.as_str()).collect();
    scenes.dedup();
    // Only the configurations this run timed: a legend entry without a line would mislead.
    let mut timed: Vec<String> = Vec::new();
    for p in points {
        if !timed.contains(&p.series()) {
            timed.push(p.series());
        }
    }
    let panels = scenes
        .iter()
        .map(|scene| Panel {
            title: scene.to_string(),
            x_label: "median wall time (s)".into(),
            y_label: "RMSE".into(),
            series: timed
                .iter()
                .map(|name| Series {
                    name: name.clone(),
                    points: points
                        .iter()
                        .filter(|p| p.scene == *scene && p.series() == *name)
                        .map(|p| (p.seconds, p.rmse))
                        .collect(),
                })
                .collect(),
        })
        .collect();
    let mut samples: Vec<u32> = points.iter().map(|p| p.samples).collect();
    samples.sort_unstable();
    samples.dedup();
    let samples: Vec<String> = samples.iter().map(u32::to_string).collect();
    Plot {
        panels,
        legend: timed,
        caption: format!(
            "{caption} (points: {} samples per pixel)",
            samples.join(", ")
        ),
    }
}

/// The configurations `text` names, comma-separated: at each place the longest name that ends
/// there or at a comma, so that names with a comma of their own are read whole.
fn config_names(text: &str) -> Result<Vec<&'static str>, String> {
    let mut rest = text.trim();
    let mut names = Vec::new();
    while !rest.is_empty() {
        let ends_at = |n: &str| {
            rest.strip_prefix(n).is_some_and(|after| {
                after.trim_start().is_empty() || after.trim_start().starts_with(',')
            })
        };
        let Some(name) = CONFIGS
            .iter()
            .map(|k| k.name)
            .filter(|n| ends_at(n))
            .max_by_key(|n| n.len())
        else {
            let given = rest.split(',').next().unwrap_or(rest).trim();
            let all: Vec<&str> = CONFIGS.iter().map(|k| k.name).collect();
            return Err(format!(
                "no configuration {given:?}; there are: {}",
                all.join("; ")
            ));
        };
        names.push(name);
        rest = rest[name.len()..].trim_start();
        rest = rest.strip_prefix(',').unwrap_or(rest).trim_start();
    }
    Ok(names)
}

#[cfg(test)]
mod tests {

    #[test]
    fn configuration_names_are_read_whole_with_their_own_commas() {
        assert_eq!(
            config_names("cpu stratified, no pruning,gpu adaptive , cpu stratified"),
            Ok(vec![
                "cpu stratified, no pruning",
                "gpu adaptive",
                "cpu stratified"
            ])
        );
        assert_eq!(
            config_names("gpu stratified, generic kernel"),
            Ok(vec!["gpu stratified, generic kernel"])
        );
        // A name that is none, and one cut short, are refused with the names there are.
        for bad in ["cpu bogus", "cpu stratified, no", "gpu adaptive,,"] {
            let e = config_names(bad).unwrap_err();
            assert!(
                e.contains("there are: cpu stratified; cpu uniform"),
                "{bad}: {e}"
            );
        }
    }

    use super::*;

    fn point(name: &str, threshold: Option<f64>, samples: u32, per_round: f64, rmse: f64) -> Point {
        Point {
            scene: "s".into(),
            config: *CONFIGS.iter().find(|c| c.name == name).unwrap(),
            threshold,
            samples,
            seconds: per_round,
            per_round: Some(per_round),
            rmse,
            psnr: psnr(rmse),
            flip: 0.0,
        }
    }

    #[test]
    fn at_equal_error_the_cheapest_adaptive_point_within_the_yardsticks_error() {
        let points = [
            point("cpu stratified", None, 16, 1.0, 0.010),
            point("cpu stratified", None, 64, 4.0, 0.005),
            point("cpu adaptive", Some(0.05), 64, 0.55, 0.0090),
            point("cpu adaptive", Some(0.0625), 64, 0.48, 0.0099),
            // The cheapest, but above the yardstick's error: the control.
            point("cpu adaptive", Some(0.075), 64, 0.40, 0.0105),
            point("gpu stratified", None, 16, 1.0, 0.010),
            point("gpu adaptive", Some(0.05), 16, 0.30, 0.0200),
        ];
        let rows = equal_error(&points);
        assert_eq!(rows.len(), 2);
        assert_eq!(
            rows[0].adaptive.map(Point::label).as_deref(),
            Some("cpu adaptive, threshold 0.0625")
        );
        assert!(rows[1].adaptive.is_none());
        let md = markdown(&points, "c");
        assert!(
            md.contains(
                "| s | cpu | 0.01000 | cpu adaptive, threshold 0.0625 | 64 | 0.480 | 0.990 |"
            ),
            "{md}"
        );
        assert!(
            md.contains("| s | gpu | 0.01000 | none got there |"),
            "{md}"
        );
        // Without adaptive points there is nothing to compare.
        assert!(equal_error(&points[..2]).is_empty());
        assert!(!markdown(&points[..2], "c").contains("stratified 16's error"));
    }
}
