//! Progress of a render: a bar on a terminal; plain lines at a bounded rate where stderr is a
//! file or a pipe (a farm's log); one JSON object per line with `--progress json`
//! (docs/FARM.md lists the fields).

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::{Duration, Instant};

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Mode {
    /// A bar on a terminal; elsewhere a plain line every few seconds.
    Auto,
    /// A plain line every few seconds, terminal or not.
    Plain,
    /// One JSON object per line, then a summary object.
    Json,
    /// Nothing.
    None,
}

/// At most one plain line per this long; JSON lines at most once a second.
const PLAIN_EVERY: Duration = Duration::from_secs(5);
const JSON_EVERY: Duration = Duration::from_secs(1);

pub struct Reporter {
    mode: Mode,
    bar: Option<ProgressBar>,
    total: u64,
    start: Instant,
    /// Pixel samples done, and when the last line was written.
    state: Mutex<(u64, Instant)>,
}

impl Reporter {
    /// For a render of `total` pixel samples.
    pub fn new(mode: Mode, total: u64) -> Reporter {
        let start = Instant::now();
        let mode = match mode {
            Mode::Auto if !std::io::stderr().is_terminal() => Mode::Plain,
            m => m,
        };
        let bar = (mode == Mode::Auto && total > 1 << 20).then(|| {
            let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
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
            start,
            state: Mutex::new((0, start)),
        }
    }

    /// `n` more pixel samples are done.
    pub fn advance(&self, n: u64) {
        if let Some(bar) = &self.bar {
            bar.inc(n);
            return;
        }
        let every = match self.mode {
            Mode::Plain => PLAIN_EVERY,
            Mode::Json => JSON_EVERY,
            _ => return,
        };
        let mut state = self.state.lock().unwrap();
        state.0 += n;
        let now = Instant::now();
        if now - state.1 >= every && state.0 < self.total {
            state.1 = now;
            self.line(state.0);
        }
    }

    /// The render is done: the bar goes, and in JSON a last progress line says 100 %.
    pub fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        } else if self.mode == Mode::Json {
            self.line(self.total);
        }
    }

    /// The render failed: the bar goes, and no line claims it finished.
    pub fn abandon(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }

    pub fn is_json(&self) -> bool {
        self.mode == Mode::Json
    }

    fn line(&self, done: u64) {
        let fraction = done as f64 / self.total as f64;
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
