//! Progress of a render: a bar on a terminal; plain lines at a bounded rate where stderr is a
//! file or a pipe (a farm's log); one JSON object per line with `--progress json`
//! (docs/FARM.md lists the fields).

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::{Duration, Instant};
use traco::options::Done;
use traco::piece::Crop;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// A bar on a terminal; elsewhere a plain line every few seconds.
    Auto,
    /// A plain line every few seconds, terminal or not.
    Plain,
    /// One JSON object per line (warnings and notices too), then a summary object.
    Json,
    /// No progress and no summary: only warnings, notices and errors.
    None,
    /// `--quiet` with `--progress json`: only warnings, notices and errors, each an object.
    QuietJson,
}

/// For `--progress`: the modes a user names (QuietJson is `--quiet` with `json`).
impl std::str::FromStr for Mode {
    type Err = String;

    fn from_str(name: &str) -> Result<Mode, String> {
        let all = [Mode::Auto, Mode::Plain, Mode::Json, Mode::None];
        traco::flags::choice("progress mode", &all, Mode::name, name)
    }
}

impl Mode {
    fn name(self) -> &'static str {
        match self {
            Mode::Auto => "auto",
            Mode::Plain => "plain",
            Mode::Json => "json",
            Mode::None => "none",
            Mode::QuietJson => "json, quiet",
        }
    }

    /// Whether the log's lines are JSON objects.
    pub fn json(self) -> bool {
        matches!(self, Mode::Json | Mode::QuietJson)
    }

    /// Whether the log shows progress, a tile's rows and a summary.
    pub fn shows_progress(self) -> bool {
        !matches!(self, Mode::None | Mode::QuietJson)
    }
}

/// A line of a render's log besides its progress (a warning, a notice, a piece's rows, an
/// error): `kind: message`, or under `--progress json` an object, so that every line of a JSON
/// log parses.
pub fn say(mode: Mode, kind: &str, message: &str) {
    let message = shown(message);
    if mode.json() {
        super::print_log(&serde_json::json!({ "event": kind, "message": message }).to_string());
    } else {
        super::print_log(&format!("{kind}: {message}"));
    }
}

/// The most characters of a message a line shows: a scene's 50 MB name is not echoed whole.
const SHOWN_CHARS: usize = 2000;

/// A message as one line of a terminal: control characters escaped (an ESC or a NUL from a
/// scene's names would reach the terminal raw; a newline would split the line), and so are the
/// marks that reorder bidirectional text (a name could show its line's words in another order),
/// and at most `SHOWN_CHARS` characters, the rest counted.
pub fn shown(message: &str) -> String {
    let reorders = |c: char| matches!(c, '\u{61c}' | '\u{200e}' | '\u{200f}' | '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}');
    // Bounded first, as every message the scene's loader words is: the count it adds has no
    // character to escape.
    let mut out = String::new();
    for c in traco::scene::shortened(message, SHOWN_CHARS).chars() {
        if c.is_control() {
            out.extend(c.escape_default());
        } else if reorders(c) {
            out.extend(c.escape_unicode());
        } else {
            out.push(c);
        }
    }
    out
}

/// A loaded scene's warnings (those of its materials at the render's depth last) and notices,
/// each after the path it was loaded from.
pub fn say_loaded(mode: Mode, path: &std::path::Path, scene: &traco::scene::Scene) {
    for w in scene.warnings.iter().chain(&scene.energy_warnings()) {
        let place = match w.location {
            Some((line, column)) => format!("{}:{line}:{column}", path.display()),
            None => path.display().to_string(),
        };
        say(mode, "warning", &format!("{place}: {}", w.text));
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
    state: Mutex<State>,
}

/// What a render has done so far.
struct State {
    pixel_samples: u64,
    cost: f64,
    /// When the last line was written.
    last_line: Instant,
    /// Seconds from the start and the fraction done when the first piece of work was: the eta
    /// extrapolates the rate since then, so that setting up (opening a device, compiling its
    /// kernel: seconds with a cold shader cache) does not count as rendering.
    first: Option<(f64, f64)>,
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
                ProgressStyle::with_template("{spinner} [{bar:40}] {percent}% {msg}")
                    .expect("template"),
            );
            // The plain lines' eta, not the bar's own (which reads 0 s before any work is done).
            bar.set_message(eta_text(f64::NAN));
            // The spinner turns while a long first piece of work runs.
            bar.enable_steady_tick(Duration::from_millis(250));
            bar
        });
        Reporter {
            mode,
            bar,
            total: total.max(1),
            weights,
            total_cost,
            start,
            state: Mutex::new(State {
                pixel_samples: 0,
                cost: 0.0,
                last_line: start,
                first: None,
            }),
        }
    }

    /// A piece of the work is done.
    pub fn advance(&self, done: Done) {
        if !self.mode.shows_progress() {
            return;
        }
        let mut state = self.state.lock().unwrap();
        state.pixel_samples += done.pixel_samples();
        state.cost += cost(&self.weights, &done.region, done.samples);
        let fraction = (state.cost / self.total_cost).min(1.0);
        let elapsed = self.start.elapsed().as_secs_f64();
        let &mut (started, started_fraction) = state.first.get_or_insert((elapsed, fraction));
        if let Some(bar) = &self.bar {
            bar.set_message(eta_text(eta(elapsed, fraction, started, started_fraction)));
            bar.set_position((fraction * BAR_STEPS as f64) as u64);
            return;
        }
        self.line_if_due(&mut state);
    }

    /// Time has passed: a line is due if none was written for its interval, so that a render
    /// whose first piece of work takes long still shows that it runs, and for how long.
    pub fn tick(&self) {
        if !self.mode.shows_progress() || self.bar.is_some() {
            return;
        }
        self.line_if_due(&mut self.state.lock().unwrap());
    }

    /// A line, if none was written for the mode's interval and the render is not done (its
    /// last line is `finish`'s).
    fn line_if_due(&self, state: &mut State) {
        let every = if self.mode == Mode::Json {
            JSON_EVERY
        } else {
            PLAIN_EVERY
        };
        let now = Instant::now();
        if now - state.last_line >= every && state.pixel_samples < self.total {
            state.last_line = now;
            let fraction = (state.cost / self.total_cost).min(1.0);
            self.line(state.pixel_samples, fraction, state.first);
        }
    }

    /// A notice or warning during the render: above the bar where there is one, not glued to
    /// its line.
    pub fn say(&self, kind: &str, message: &str) {
        match &self.bar {
            Some(bar) => bar.suspend(|| say(self.mode, kind, message)),
            None => say(self.mode, kind, message),
        }
    }

    /// The render is done: the bar goes, and in JSON a last progress line says 100 %.
    pub fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        } else if self.mode == Mode::Json {
            let first = self.state.lock().unwrap().first;
            self.line(self.total, 1.0, first);
        }
    }

    /// The render failed: the bar goes, and no line claims it finished.
    pub fn abandon(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }

    fn line(&self, done: u64, fraction: f64, first: Option<(f64, f64)>) {
        let elapsed = self.start.elapsed().as_secs_f64();
        if self.mode == Mode::Json {
            let line = json_line(done, self.total, fraction, elapsed, first);
            super::print_log(&line.to_string());
        } else {
            let eta = eta_text(first.map_or(f64::NAN, |(t, f)| eta(elapsed, fraction, t, f)));
            super::print_log(&format!(
                "progress: {:.0}% of the work ({done} of {} pixel samples), {elapsed:.1} s \
                 elapsed, {eta}",
                fraction * 100.0,
                self.total
            ));
        }
    }
}

/// "eta 12 s", or "eta not yet known" for an eta that is NaN.
fn eta_text(eta: f64) -> String {
    match eta.is_finite() {
        true => format!("eta {eta:.0} s"),
        false => "eta not yet known".to_string(),
    }
}

/// A JSON progress line: `done` of `total` pixel samples, `fraction` of the work, at `elapsed`
/// seconds, the first piece of work done at `first` (seconds, fraction) if it is. Before it,
/// its time and fraction are null, not work done at 0 s, and so is the eta.
fn json_line(
    done: u64,
    total: u64,
    fraction: f64,
    elapsed: f64,
    first: Option<(f64, f64)>,
) -> serde_json::Value {
    let eta = first.map(|(t, f)| eta(elapsed, fraction, t, f));
    serde_json::json!({
        "event": "progress",
        "fraction": fraction,
        "pixel_samples": done,
        "total_pixel_samples": total,
        "elapsed_s": elapsed,
        "started_s": first.map(|f| f.0),
        "started_fraction": first.map(|f| f.1),
        "eta_s": eta.filter(|e| e.is_finite()),
    })
}

/// Seconds left at `fraction` done after `elapsed`, by the rate since the first piece of work
/// (`started_fraction` done at `started`); unknown (NaN) while that piece is all there is, since
/// its time holds the setup too (a GPU's first tile with a cold shader cache: 4 s for 0.8 %).
/// Done, nothing is left, whether it took one piece or many.
pub fn eta(elapsed: f64, fraction: f64, started: f64, started_fraction: f64) -> f64 {
    if fraction >= 1.0 {
        0.0
    } else if fraction > started_fraction {
        (elapsed - started) * (1.0 - fraction) / (fraction - started_fraction)
    } else {
        f64::NAN
    }
}

/// The cost of `samples` samples of every pixel of `region`, by the rows' weights.
fn cost(weights: &[f64], region: &Crop, samples: u32) -> f64 {
    let rows = &weights[region.y0 as usize..(region.y1 as usize).min(weights.len())];
    rows.iter().sum::<f64>() * region.width() as f64 * samples as f64
}

#[cfg(test)]
mod tests {
    use super::{eta, eta_text, json_line, shown};

    #[test]
    fn a_message_is_shown_on_one_line_without_control_characters_and_bounded() {
        assert_eq!(shown("x\u{1b}[2J y\nz\0"), "x\\u{1b}[2J y\\nz\\u{0}");
        // A right-to-left override and an isolate, which would reorder what follows them.
        assert_eq!(
            shown("m\u{202e}txt.exe\u{2067}"),
            "m\\u{202e}txt.exe\\u{2067}"
        );
        let long = "r".repeat(5000);
        let line = shown(&format!("unknown material \"{long}\""));
        assert!(
            line.ends_with(" … (3019 more characters)"),
            "{}",
            &line[1900..]
        );
        // Negative control: a plain message, accents included, is shown as it is.
        assert_eq!(shown("café: ok"), "café: ok");
    }

    #[test]
    fn the_eta_leaves_out_the_setup_before_the_first_piece_of_work() {
        // 3 s to set up, then a quarter of the render a second: the first piece done at 3.2 s
        // (5 %), half done at 5 s, 2 s left.
        let left = eta(5.0, 0.5, 3.2, 0.05);
        assert!((left - 2.0).abs() < 1e-12, "{left}");
        // Counted from the start, the setup would make it 5 s.
        assert!((eta(5.0, 0.5, 0.0, 0.0) - 5.0).abs() < 1e-12);
        // Before a second piece the rate is not known.
        assert!(eta(3.2, 0.05, 3.2, 0.05).is_nan());
        assert!(eta(1.0, 0.0, 0.0, 0.0).is_nan());
        // A render done in its first piece has nothing left, as one done in many.
        assert_eq!(eta(0.4, 1.0, 0.4, 1.0), 0.0);
        assert_eq!(eta(9.0, 1.0, 0.4, 0.05), 0.0);
        // The bar and the plain lines say so, rather than a bar's own "0s".
        assert_eq!(eta_text(f64::NAN), "eta not yet known");
        assert_eq!(eta_text(2.4), "eta 2 s");
    }

    #[test]
    fn a_json_line_before_any_work_says_no_start() {
        let before = json_line(0, 100, 0.0, 1.04, None);
        for key in ["started_s", "started_fraction", "eta_s"] {
            assert!(before[key].is_null(), "{key}: {before}");
        }
        // Control: once a piece is done its time is said, and after a second the eta.
        let after = json_line(50, 100, 0.5, 5.0, Some((3.2, 0.05)));
        assert_eq!(after["started_s"].as_f64(), Some(3.2));
        assert_eq!(after["started_fraction"].as_f64(), Some(0.05));
        assert!(
            (after["eta_s"].as_f64().unwrap() - 2.0).abs() < 1e-12,
            "{after}"
        );
    }
}
