//! Progress of a render: a bar on a terminal; plain lines at a bounded rate where stderr is a
//! file or a pipe (a farm's log); one JSON object per line with `--progress json`
//! (docs/FARM.md lists the fields).

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::{Duration, Instant};
use traco::options::Done;
use traco::piece::Crop;

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Mode {
    /// A bar on a terminal; elsewhere a plain line every few seconds.
    Auto,
    /// A plain line every few seconds, terminal or not.
    Plain,
    /// One JSON object per line (warnings and notices too), then a summary object.
    Json,
    /// No progress and no summary: only warnings, notices and errors.
    None,
}

/// A line of a render's log besides its progress (a warning, a notice, a piece's rows, an
/// error): `kind: message`, or under `--progress json` an object, so that every line of a JSON
/// log parses.
pub fn say(mode: Mode, kind: &str, message: &str) {
    if mode == Mode::Json {
        eprintln!(
            "{}",
            serde_json::json!({ "event": kind, "message": message })
        );
    } else {
        eprintln!("{kind}: {message}");
    }
}

/// A loaded scene's warnings and notices, each after the path it was loaded from.
pub fn say_loaded(mode: Mode, path: &std::path::Path, scene: &traco::scene::Scene) {
    for w in &scene.warnings {
        say(mode, "warning", &format!("{}: {w}", path.display()));
    }
    for n in &scene.notices {
        say(mode, "notice", &format!("{}: {n}", path.display()));
    }
}

/// At most one plain line per this long; JSON lines at most once a second.
const PLAIN_EVERY: Duration = Duration::from_secs(5);
const JSON_EVERY: Duration = Duration::from_secs(1);

pub struct Reporter {
    mode: Mode,
    bar: Option<ProgressBar>,
    /// Pixel samples of the whole render.
    total: u64,
    /// What a pixel sample costs in each row (`piece::row_weights`), and the render's total.
    weights: Vec<f64>,
    total_cost: f64,
    start: Instant,
    /// Pixel samples and cost done, and when the last line was written.
    state: Mutex<(u64, f64, Instant)>,
}

/// The bar's length: it shows the fraction of the cost done.
const BAR_STEPS: u64 = 10_000;

impl Reporter {
    /// For a render of `crop` × `samples` pixel samples, whose pixel samples cost `weights`
    /// row by row: the fraction done, and so the eta, is of the cost, not of the pixels (a row of
    /// sky is done in a fraction of the time of a row of glass).
    pub fn new(mode: Mode, crop: Crop, samples: u32, weights: Vec<f64>) -> Reporter {
        let total = crop.pixels() * samples as u64;
        let total_cost = cost(&weights, &crop, samples).max(f64::MIN_POSITIVE);
        let start = Instant::now();
        let mode = match mode {
            Mode::Auto if !std::io::stderr().is_terminal() => Mode::Plain,
            m => m,
        };
        let bar = (mode == Mode::Auto && total > 1 << 20).then(|| {
            let bar = ProgressBar::with_draw_target(Some(BAR_STEPS), ProgressDrawTarget::stderr());
            bar.set_style(
                ProgressStyle::with_template("{spinner} [{bar:40}] {percent}% eta {eta}")
                    .expect("template"),
            );
            bar
        });
        Reporter {
            mode,
            bar,
            total: total.max(1),
            weights,
            total_cost,
            start,
            state: Mutex::new((0, 0.0, start)),
        }
    }

    /// A piece of the work is done.
    pub fn advance(&self, done: Done) {
        if self.mode == Mode::None {
            return;
        }
        let mut state = self.state.lock().unwrap();
        state.0 += done.pixel_samples();
        state.1 += cost(&self.weights, &done.region, done.samples);
        let fraction = (state.1 / self.total_cost).min(1.0);
        if let Some(bar) = &self.bar {
            bar.set_position((fraction * BAR_STEPS as f64) as u64);
            return;
        }
        let every = if self.mode == Mode::Json {
            JSON_EVERY
        } else {
            PLAIN_EVERY
        };
        let now = Instant::now();
        if now - state.2 >= every && state.0 < self.total {
            state.2 = now;
            self.line(state.0, fraction);
        }
    }

    /// The render is done: the bar goes, and in JSON a last progress line says 100 %.
    pub fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        } else if self.mode == Mode::Json {
            self.line(self.total, 1.0);
        }
    }

    /// The render failed: the bar goes, and no line claims it finished.
    pub fn abandon(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }

    fn line(&self, done: u64, fraction: f64) {
        let elapsed = self.start.elapsed().as_secs_f64();
        let eta = if fraction > 0.0 {
            elapsed * (1.0 - fraction) / fraction
        } else {
            f64::NAN
        };
        if self.mode == Mode::Json {
            let line = serde_json::json!({
                "event": "progress",
                "fraction": fraction,
                "pixel_samples": done,
                "total_pixel_samples": self.total,
                "elapsed_s": elapsed,
                "eta_s": if eta.is_finite() { Some(eta) } else { None },
            });
            eprintln!("{line}");
        } else {
            eprintln!(
                "progress: {:.0}% ({done} of {} pixel samples), {elapsed:.1} s elapsed, eta {eta:.0} s",
                fraction * 100.0,
                self.total
            );
        }
    }
}

/// The cost of `samples` samples of every pixel of `region`, by the rows' weights.
fn cost(weights: &[f64], region: &Crop, samples: u32) -> f64 {
    let rows = &weights[region.y0 as usize..(region.y1 as usize).min(weights.len())];
    rows.iter().sum::<f64>() * region.width() as f64 * samples as f64
}
