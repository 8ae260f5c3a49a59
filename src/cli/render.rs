//! `traco render`: load, override, render, write, summarise.

use super::progress::{self, Mode, Reporter};
use super::{Failure, RenderArgs};
use std::path::{Path, PathBuf};
use std::sync::mpsc::{self, RecvTimeoutError};
use std::time::Duration;
use traco::film::Framing;
use traco::merge;
use traco::options::{RenderOptions, RenderOutput};
use traco::piece::{self, Crop};
use traco::scene::{self, Scene};

pub fn run(args: RenderArgs) -> Result<(), Failure> {
    let output = args
        .output
        .clone()
        .unwrap_or_else(|| args.scene.with_extension("png"));
    // Before any work: an output we cannot write is a usage error, not the end of a long render.
    super::check_writable_image(&output)?;
    // An adapter the user named and that is not there is their mistake to fix, not a reason to
    // render on another renderer (a farm's pieces would then not merge).
    // Named with the CPU path, it would be ignored, and a mistyped name go unseen.
    // The GPU path's own options, likewise: a CPU piece recording one would not merge with one
    // rendered without it.
    let cpu = args.backend == traco::options::Backend::Cpu;
    if let (true, Some(flag)) = (
        cpu,
        super::gpu_flag(args.traversal.is_some(), args.no_specialize),
    ) {
        return Err(Failure::Input(format!(
            "{flag}: it is the GPU path's, and --backend cpu takes the CPU path (leave out one of the two)"
        )));
    }
    if let Some(name) = &args.adapter {
        if cpu {
            return Err(Failure::Input(format!(
                "--adapter {name}: --backend cpu uses no GPU adapter (leave out one of the two)"
            )));
        }
        traco::gpu::device::select_adapter(Some(name))
            .map_err(|e| Failure::Input(format!("--adapter {name}: {e}")))?;
    }
    // The command line against the file's settings before the scene is built: on a farm a
    // mistyped crop or sample count fails at once, not after every task has loaded the scene.
    if let Some(mut settings) = scene::settings_file(&args.scene) {
        override_settings(&mut settings, &args)?;
        piece_of(&args, settings.width, settings.height)?;
    }
    let mut scene = scene::load_file(&args.scene).map_err(|e| Failure::Input(e.to_string()))?;
    // Not over a file the scene reads (its texture, say).
    super::not_over(
        "-o",
        &output,
        scene.inputs.iter().map(PathBuf::as_path),
        "the files the scene reads",
    )?;
    override_settings(&mut scene.render, &args)?;
    let mode = log_mode(&args);
    let say = |kind: &str, message: &str| progress::say(mode, kind, message);
    progress::say_loaded(mode, &args.scene, &scene);
    for w in args.settings.ignored(&scene.render) {
        say("warning", &w);
    }
    let r = &scene.render;
    let (w, h) = (r.width, r.height);
    let piece = piece_of(&args, w, h)?;
    // Before any work, the coarse pass below included: a render that cannot finish is said to
    // be one (for a tile, its share of the frame).
    let pixels = match piece {
        Piece::Crop(c) => c.pixels(),
        Piece::Tile(_, n) => (w as u64 * h as u64).div_ceil(n as u64),
        Piece::Whole => w as u64 * h as u64,
    };
    let worst = traco::scene::WorstCase::of(&scene).for_pixels(pixels);
    if let Some(w) =
        super::check::unbounded_work(&scene, worst, args.threads, None, scene::Remedy::Flags)
    {
        say("warning", &w);
    }
    // The film and its encoded copy (f32 RGB each, at most), asked of the allocator first: a
    // machine that cannot hold them gets one line, not an abort in the middle of the render.
    let film_bytes = traco::film::Film::bytes_for(pixels);
    if !traco::files::can_allocate(film_bytes) {
        return Err(Failure::Other(anyhow::anyhow!(
            "{}: a {pixels}-pixel image needs about {} for its film, which this machine \
             cannot allocate (--tile renders it in pieces, each needing its share)",
            args.scene.display(),
            traco::files::gib(film_bytes)
        )));
    }
    // What each row costs (a coarse pass, 1/64 of the pixels at one sample), once: `--tile`
    // splits by it and the progress weighs finished rows by it (a crop's, over the crop alone).
    // On the cores the render may use.
    let weights = if !mode.shows_progress() && args.tile.is_none() {
        vec![1.0; h as usize]
    } else {
        let within = match piece {
            Piece::Crop(c) => Some(c),
            _ => None,
        };
        match args.threads {
            Some(n) => rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map_err(|e| Failure::Other(e.into()))?
                .install(|| piece::row_weights(&scene, within)),
            None => piece::row_weights(&scene, within),
        }
    };
    let crop = match piece {
        Piece::Crop(c) => Some(c),
        Piece::Tile(i, n) => {
            let crop = piece::split(&weights, w, n)
                .map_err(|e| Failure::Input(format!("--tile {i}/{n}: {e}")))?[i as usize];
            if mode.shows_progress() {
                say("piece", &format!(
                    "tile {i}/{n} is rows {}..{} of {h}: bands of whole rows, each holding about 1/{n} of a coarse render's rays",
                    crop.y0, crop.y1
                ));
            }
            Some(crop)
        }
        Piece::Whole => None,
    };
    let options = RenderOptions {
        threads: args.threads,
        adapter: args.adapter.clone(),
        specialize: !args.no_specialize,
        crop,
        ..Default::default()
    };
    let frame = Crop::whole(r.width, r.height);
    let reporter = Reporter::new(mode, crop.unwrap_or(frame), r.samples, weights);
    let notice = |n: &str| reporter.say("notice", n);
    // Beside the render, a line whenever none came for a while: a first piece of work can take
    // minutes (a deep tree, a cold shader cache), and a log should still say the render runs.
    let out = std::thread::scope(|s| {
        let (done, wait) = mpsc::channel::<()>();
        let ticking = &reporter;
        s.spawn(move || {
            // A quarter of the shortest interval, so that lines come within it of being due.
            let beat = Duration::from_millis(250);
            while let Err(RecvTimeoutError::Timeout) = wait.recv_timeout(beat) {
                ticking.tick();
            }
        });
        let out = traco::backend::render_noting(
            &scene,
            args.backend,
            &options,
            &|n| reporter.advance(n),
            &notice,
        );
        drop(done);
        out
    });
    let out = match out {
        Ok(out) => {
            reporter.finish();
            out
        }
        Err(e) => {
            reporter.abandon();
            return Err(Failure::of_render(&args.scene, e, "--backend cpu"));
        }
    };
    if out.near_loop_limit > 0 {
        say("warning", &format!(
            "{} pixel batch(es) came near lavapipe's limit of 65535 loop iterations and may be incomplete",
            out.near_loop_limit
        ));
    }
    // Every input is bounded, but their products are not: a light 1e18 bright on a colour of
    // 1e18, or a point light nearly touching a surface, overflows. Such an image is refused
    // whole rather than written with pixels no viewer shows.
    let bad = out.film.non_finite_count();
    if bad > 0 {
        let first = out.film.first_non_finite().unwrap_or(0);
        let (x, y) = out.crop.pixel(first as u32);
        // Both paths' films are f32: that is the range the light overflows.
        return Err(Failure::Input(format!(
            "{}: {bad} pixel(s) are not finite, the first at ({x}, {y}): the scene's light \
             overflows the image's f32 range; lower the exposure, the lights' intensity or the \
             materials' colours and weights (nothing written)",
            args.scene.display()
        )));
    }
    let framing = Framing {
        frame: (r.width, r.height),
        crop: out.crop,
        provenance: Some(merge::provenance(&scene, &out.renderer, &out.crop)),
    };
    out.film.write_framed(&output, &framing)?;
    match mode {
        Mode::None | Mode::QuietJson => {}
        Mode::Json => super::print_log(&summary_json(&scene, &out, &output).to_string()),
        _ => super::print_log(&progress::shown(&summary_line(&scene, &out, &output))),
    }
    Ok(())
}

/// `--quiet` is `--progress none`, and with `--progress json` keeps its lines JSON.
pub fn log_mode(args: &RenderArgs) -> Mode {
    match (args.quiet, args.progress) {
        (true, Mode::Json) => Mode::QuietJson,
        (true, _) => Mode::None,
        (false, m) => m,
    }
}

/// What `--crop` and `--tile` ask for.
#[derive(Clone, Copy)]
enum Piece {
    Crop(Crop),
    /// The I-th of N bands.
    Tile(u32, u32),
    Whole,
}

/// The piece of the `w`×`h` frame that `--crop` or `--tile` asks for.
fn piece_of(args: &RenderArgs, w: u32, h: u32) -> Result<Piece, Failure> {
    Ok(match (&args.crop, &args.tile) {
        (Some(text), _) => Piece::Crop(Crop::parse(text, w, h).map_err(Failure::Input)?),
        (None, Some(text)) => {
            let (i, n) = piece::parse_tile(text).map_err(Failure::Input)?;
            piece::bands_fit(n, h).map_err(|e| Failure::Input(format!("--tile {text}: {e}")))?;
            Piece::Tile(i, n)
        }
        (None, None) => Piece::Whole,
    })
}

/// The command line's settings over the scene's: `check`'s, then the GPU path's traversal and
/// the BVHs, which no setting's rule reads.
fn override_settings(r: &mut scene::RenderSettings, args: &RenderArgs) -> Result<(), Failure> {
    args.settings.apply_checked(&args.scene, r)?;
    r.traversal = args.traversal.unwrap_or(r.traversal);
    r.bvh &= !args.no_bvh;
    Ok(())
}

fn summary_line(scene: &Scene, out: &RenderOutput, path: &std::path::Path) -> String {
    let r = &scene.render;
    let c = &out.counts;
    let secs = out.elapsed.as_secs_f64();
    // A piece says its own size first: the file holds only it.
    let size = if out.crop.is_whole(r.width, r.height) {
        format!("{}x{}", r.width, r.height)
    } else {
        let k = out.crop;
        format!(
            "{}x{} piece {k} of {}x{}",
            k.width(),
            k.height(),
            r.width,
            r.height
        )
    };
    format!(
        "{}: {size}, {} spp ({}), {}, {:.3} s (first pixel {:.3} s), rays {} camera + {} shadow + {} secondary = {:.2} M/s",
        PathBuf::from(path).display(),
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

/// The summary as one JSON object, the last line of `--progress json`.
fn summary_json(scene: &Scene, out: &RenderOutput, path: &Path) -> String {
    let r = &scene.render;
    let c = &out.counts;
    let secs = out.elapsed.as_secs_f64();
    serde_json::json!({
        "event": "done",
        "file": path.display().to_string(),
        "width": r.width,
        "height": r.height,
        "crop": [out.crop.x0, out.crop.y0, out.crop.x1, out.crop.y1],
        "samples": r.samples,
        "sampler": r.sampler.name(),
        "device": out.device,
        "seconds": secs,
        "rays": { "camera": c.camera, "shadow": c.shadow, "secondary": c.secondary },
        "mrays_per_s": c.total() as f64 / secs.max(1e-9) / 1e6,
    })
    .to_string()
}
