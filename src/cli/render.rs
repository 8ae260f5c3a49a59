//! `traco render`: load, override, render, write, summarise.

use super::{Failure, RenderArgs};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::path::PathBuf;
use traco::film::OutputFormat;
use traco::options::{Backend, RenderOptions, RenderOutput};
use traco::scene::{self, Scene};

pub fn run(args: RenderArgs) -> Result<(), Failure> {
    let output = args
        .output
        .clone()
        .unwrap_or_else(|| args.scene.with_extension("png"));
    // Before any work: an output we cannot write is a usage error.
    OutputFormat::of(&output).map_err(|e| Failure::Input(e.to_string()))?;
    let mut scene = scene::load_file(&args.scene).map_err(|e| Failure::Input(e.to_string()))?;
    apply_overrides(&mut scene, &args)?;
    for w in &scene.warnings {
        eprintln!("warning: {}: {w}", args.scene.display());
    }
    let options = RenderOptions {
        threads: args.threads,
        adapter: args.adapter.clone(),
        specialize: !args.no_specialize,
        ..Default::default()
    };
    let out = render_with_progress(&scene, args.backend, &options, !args.quiet)?;
    if out.near_loop_limit > 0 {
        eprintln!(
            "warning: {} pixel dispatch(es) came near lavapipe's limit of 65535 loop iterations and may be incomplete",
            out.near_loop_limit
        );
    }
    let bad = out.film.non_finite_count();
    if bad > 0 {
        eprintln!("warning: {bad} pixel(s) are not finite");
    }
    out.film.write(&output)?;
    eprintln!("{}", summary_line(&scene, &out, &output));
    Ok(())
}

fn apply_overrides(scene: &mut Scene, args: &RenderArgs) -> Result<(), Failure> {
    let r = &mut scene.render;
    r.width = args.width.unwrap_or(r.width);
    r.height = args.height.unwrap_or(r.height);
    r.samples = args.samples.unwrap_or(r.samples);
    r.max_depth = args.max_depth.unwrap_or(r.max_depth);
    r.seed = args.seed.unwrap_or(r.seed);
    r.min_weight = args.min_weight.unwrap_or(r.min_weight);
    r.bvh &= !args.no_bvh;
    r.sampler = args.sampler.unwrap_or(r.sampler);
    if args.threads == Some(0) {
        return Err(Failure::Input("--threads must be at least 1".into()));
    }
    scene::check_settings(r).map_err(|e| Failure::Input(format!("{}: {e}", args.scene.display())))
}

fn render_with_progress(
    scene: &Scene,
    backend: Backend,
    options: &RenderOptions,
    show: bool,
) -> Result<RenderOutput, Failure> {
    let r = &scene.render;
    let work = r.width as u64 * r.height as u64 * r.samples as u64;
    let bar = if show && std::io::stderr().is_terminal() && work > 1 << 20 {
        ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr())
    } else {
        ProgressBar::hidden()
    };
    bar.set_style(
        ProgressStyle::with_template("{spinner} {msg} [{bar:40}] {percent}% eta {eta}")
            .expect("template"),
    );
    let out =
        traco::backend::render(scene, backend, options, &|n| bar.inc(n)).map_err(Failure::Other);
    bar.finish_and_clear();
    out
}

fn summary_line(scene: &Scene, out: &RenderOutput, path: &std::path::Path) -> String {
    let r = &scene.render;
    let c = &out.counts;
    let secs = out.elapsed.as_secs_f64();
    format!(
        "{}: {}x{}, {} spp ({}), {}, {:.3} s (first pixel {:.3} s), rays {} camera + {} shadow + {} secondary = {:.2} M/s",
        PathBuf::from(path).display(),
        r.width,
        r.height,
        r.samples,
        r.sampler.name(),
        out.device,
        secs,
        out.first_pixel.as_secs_f64(),
        c.camera,
        c.shadow,
        c.secondary,
        c.total() as f64 / secs.max(1e-9) / 1e6
    )
}
