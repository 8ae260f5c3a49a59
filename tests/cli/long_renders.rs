//! Renders that cannot finish: warned of before they start, and shown to run.

use crate::common::{self, stderr, temp_dir, traco};
use std::path::Path;
use std::process::Command;

/// A render killed however the test that started it ends: the render itself never does.
struct Killed(std::process::Child);

impl Drop for Killed {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Nested glass at depth 64 without pruning, on the CPU path, to `out`, its stderr piped.
fn endless_render(out: &Path, args: &[&str]) -> Killed {
    let scene = common::repo().join("scenes/stress/nested-glass.toml");
    let base = [
        "render",
        scene.to_str().unwrap(),
        "--max-depth",
        "64",
        "--min-weight",
        "0",
    ];
    let child = Command::new(env!("CARGO_BIN_EXE_traco"))
        .args(base)
        .args(["--backend", "cpu", "-o", out.to_str().unwrap()])
        .args(args)
        .stderr(std::process::Stdio::piped())
        .stdout(std::process::Stdio::null())
        .spawn()
        .expect("run traco");
    Killed(child)
}

/// A render whose ray tree has no bound (nested glass, depth 64, no pruning: up to 2⁶⁵ rays per
/// sample) is warned of before it starts; the warning names what bounds it. The render itself
/// is stopped as soon as the warning is read.
#[test]
fn a_render_that_cannot_finish_is_warned_of_before_it_starts() {
    use std::io::{BufRead, BufReader};
    let scene = common::repo().join("scenes/stress/nested-glass.toml");
    let mut child = endless_render(&temp_dir("never").join("never.png"), &[]);
    let first = BufReader::new(child.0.stderr.take().unwrap())
        .lines()
        .next()
        .and_then(Result::ok)
        .unwrap_or_default();
    drop(child);
    assert!(
        first.starts_with("warning: ") && first.contains("may not finish"),
        "{first}"
    );
    assert!(
        first.contains("--max-depth") && first.contains("years"),
        "{first}"
    );
    // `check` says it too, and the shipped scene as it is gets no warning.
    let o = traco(&["check", scene.to_str().unwrap()]);
    assert!(
        o.status.success() && !stderr(&o).contains("may not finish"),
        "{}",
        stderr(&o)
    );
    assert!(String::from_utf8_lossy(&o.stdout).contains("rays per sample"));
    // The warning names what the probe saw: trees beyond its cap.
    assert!(first.contains("ray trees passed 16384 rays"), "{first}");
    // Mirrors at depth 64 with an energy-adding material: hours by the bound, cleared by the
    // probe, which `check` reports.
    let mirrors = common::repo().join("scenes/stress/mirrors.toml");
    let o = traco(&["check", mirrors.to_str().unwrap()]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success() && !stderr(&o).contains("may not finish"),
        "{}",
        stderr(&o)
    );
    // The bound is the scene's worst case, as the library works it out (its rule is tested
    // beside it, in scene::work); here, that `check` prints it and the probe.
    let worst = traco::scene::WorstCase::of(&traco::scene::load_file(&mirrors).unwrap());
    let bound = format!(
        "{} rays per sample",
        traco::scene::shown_amount(worst.rays_per_sample)
    );
    assert!(worst.rays_per_sample > 1e5, "{bound}");
    assert!(
        out.contains(&bound) && out.contains("a probe of 1024 pixels traced"),
        "{bound}: {out}"
    );
}

/// Where the log is a pipe, the plain line says its share is of the work, beside the count of
/// pixel samples that may lag it (cheap rows of sky): `progress: 0% of the work (19520 of 76800
/// pixel samples), 5.0 s elapsed, eta 1106 s`.
#[test]
fn a_plain_progress_line_names_the_share_of_the_work_and_the_pixel_samples() {
    use std::io::{BufRead, BufReader};
    let out = temp_dir("endless-plain").join("never.png");
    let mut child = endless_render(&out, &["--threads", "1"]);
    let stderr = child.0.stderr.take().unwrap();
    let line = BufReader::new(stderr)
        .lines()
        .map_while(Result::ok)
        .find(|l| l.starts_with("progress: "));
    drop(child);
    let line = line.expect("a progress line");
    let (share, rest) = line["progress: ".len()..]
        .split_once("% of the work (")
        .unwrap();
    let (done, rest) = rest.split_once(" of ").unwrap();
    let (total, rest) = rest.split_once(" pixel samples), ").unwrap();
    share.parse::<u32>().expect(&line);
    assert!(
        done.parse::<u64>().expect(&line) <= total.parse::<u64>().expect(&line),
        "{line}"
    );
    // The scene's 320x240 pixels at one sample.
    assert_eq!(total, "76800", "{line}");
    assert!(rest.contains(" s elapsed, eta "), "{line}");
    assert!(!out.exists());
}

/// The same endless render goes on saying that it runs: its coarse pass for the progress's row
/// weights ends (each tree counted to a cap), and while no piece of work finishes a progress line
/// still comes every second under `--progress json`, the same count of pixel samples with more
/// time elapsed. Killed, it leaves no image.
#[test]
fn an_endless_render_still_shows_that_it_runs() {
    use std::io::{BufRead, BufReader};
    let out = temp_dir("endless").join("never.png");
    let mut child = endless_render(&out, &["--threads", "1", "--progress", "json"]);
    let stderr = child.0.stderr.take().unwrap();
    let (send, lines) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            if send.send(line).is_err() {
                break;
            }
        }
    });
    // Progress lines by their count of pixel samples, until four share one.
    let mut same: std::collections::HashMap<u64, Vec<f64>> = Default::default();
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(90);
    let mut seen = Vec::new();
    while same.values().all(|t| t.len() < 4) {
        let left = deadline.saturating_duration_since(std::time::Instant::now());
        let Ok(line) = lines.recv_timeout(left) else {
            break;
        };
        let v: serde_json::Value = serde_json::from_str(&line).expect("a JSON line");
        if v["event"] == "progress" {
            assert!(v["fraction"].as_f64().unwrap() < 1.0, "{line}");
            let done = v["pixel_samples"].as_u64().unwrap();
            same.entry(done)
                .or_default()
                .push(v["elapsed_s"].as_f64().unwrap());
        }
        seen.push(line);
    }
    drop(child);
    let stalled = same.values().find(|t| t.len() >= 4);
    let Some(times) = stalled else {
        panic!("no four progress lines at one count: {seen:?}");
    };
    assert!(times.windows(2).all(|w| w[1] > w[0] + 0.5), "{times:?}");
    assert!(
        seen.iter().any(|l| l.contains("may not finish")),
        "{seen:?}"
    );
    assert!(!out.exists());
}
