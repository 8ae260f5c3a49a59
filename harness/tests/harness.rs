//! `traco-harness`: each measurement writes its table, CSV and plot, and bad input is exit 2.

use std::path::PathBuf;
use std::process::{Command, Output};

fn harness(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_traco-harness"))
        .args(args)
        .output()
        .expect("run traco-harness")
}

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A tradeoff.csv row's fields after its quoted configuration name, which may hold commas:
/// samples, median seconds, per-round ratio, RMSE, PSNR and FLIP (none for the header).
fn after_name(row: &str) -> Vec<&str> {
    row.split('"')
        .nth(2)
        .map_or(Vec::new(), |rest| rest.split(',').skip(1).collect())
}

/// Field `i` of `after_name` in `config`'s row at `spp` samples.
fn field(csv: &str, config: &str, spp: &str, i: usize) -> f64 {
    let row = csv
        .lines()
        .find(|l| l.contains(&format!(",\"{config}\",{spp},")))
        .unwrap();
    after_name(row)[i].parse().unwrap()
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("traco-harness-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `traco-harness tradeoff` writes its table, CSV and plot, and caches the reference.
#[test]
fn tradeoff_writes_a_table_a_csv_and_a_plot() {
    let dir = temp_dir("tradeoff");
    let scene = repo().join("scenes/showcase.toml");
    let cache = dir.join("cache");
    let args = [
        "tradeoff",
        "--scenes",
        scene.to_str().unwrap(),
        "--width",
        "16",
        "--samples",
        "1,4",
        "--runs",
        "1",
        "--reference-samples",
        "16",
        "--out",
        dir.to_str().unwrap(),
        "--cache",
        cache.to_str().unwrap(),
    ];
    let o = harness(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(dir.join("tradeoff.csv")).unwrap();
    // A header and two sample counts for each of the ten configurations, but the adaptive
    // samplers' first (CPU and GPU), which take 4 samples.
    assert_eq!(csv.lines().count(), 1 + 10 * 2 - 2, "{csv}");
    // Every row has the header's eight fields, however many commas a name holds.
    assert!(
        csv.lines().skip(1).all(|l| after_name(l).len() == 6),
        "{csv}"
    );
    assert!(std::fs::read_to_string(dir.join("tradeoff.md"))
        .unwrap()
        .contains("| showcase | cpu stratified | 4 |"));
    let svg = std::fs::read_to_string(dir.join("tradeoff.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains(">gpu uniform<"));
    let png = image::open(dir.join("tradeoff.png")).expect("tradeoff.png");
    assert!(png.width() > 400 && png.height() > 300);
    assert_eq!(std::fs::read_dir(&cache).unwrap().count(), 1);
    // More samples, less error.
    let rmse = |config: &str, spp: &str| field(&csv, config, spp, 3);
    assert!(rmse("cpu stratified", "4") < rmse("cpu stratified", "1"));
    // Without 16 samples there is no yardstick to time against.
    let timed_against = |l: &str| !after_name(l)[2].is_empty();
    assert!(!csv.lines().skip(1).any(timed_against), "{csv}");

    // Some configurations only, the adaptive sampler at two thresholds of its own.
    let mut some = args.to_vec();
    // Large enough that 4 samples take clearly less time than 16.
    (some[4], some[6], some[8]) = ("64", "4,16", "3");
    some.extend([
        "--configs",
        "cpu stratified,cpu adaptive",
        "--adaptive-threshold",
        "0.0625,0.25",
    ]);
    let o = harness(&some);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(dir.join("tradeoff.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 2 + 2 * 2, "{csv}");
    let coarse = "cpu adaptive, threshold 0.25";
    assert!(
        csv.contains(",\"cpu adaptive, threshold 0.0625\",4,")
            && csv.contains(&format!(",\"{coarse}\",16,"))
            && !csv.contains("gpu"),
        "{csv}"
    );
    // Each time over stratified 16's in its round: 1 for stratified 16 itself, less for 4
    // samples of the same sampler, over the same three rounds.
    let per_round = |config: &str, spp: &str| field(&csv, config, spp, 2);
    assert_eq!(per_round("cpu stratified", "16"), 1.0);
    // Fewer samples are no slower, but on a loaded machine a render of milliseconds may tie.
    let fewer = per_round("cpu stratified", "4");
    assert!(fewer > 0.0 && fewer < 1.5, "{csv}");
    assert!(per_round(coarse, "16") > 0.0, "{csv}");
    // A coarser threshold refines fewer pixels: no more error, no less.
    let rmse = |config: &str| field(&csv, config, "16", 3);
    assert!(
        rmse(coarse) > rmse("cpu adaptive, threshold 0.0625"),
        "{csv}"
    );
    let md = std::fs::read_to_string(dir.join("tradeoff.md")).unwrap();
    assert!(md.contains("adaptive thresholds 0.0625, 0.25"), "{md}");
    // The adaptive point at stratified 16's error with the least time per round, or that none
    // got there, as the CSV's rows say.
    let row = md
        .lines()
        .find(|l| l.starts_with("| showcase | cpu | "))
        .unwrap_or_else(|| panic!("{md}"));
    let best = ["cpu adaptive, threshold 0.0625", coarse]
        .iter()
        .flat_map(|c| ["4", "16"].map(|spp| (*c, spp)))
        .filter(|&(c, spp)| field(&csv, c, spp, 3) <= field(&csv, "cpu stratified", "16", 3))
        .min_by(|a, b| per_round(a.0, a.1).total_cmp(&per_round(b.0, b.1)));
    let want = best.map_or("| none got there |".to_string(), |(c, spp)| {
        format!("| {c} | {spp} |")
    });
    assert!(row.contains(&want), "{want} in {md}");
    // The legend names the configurations timed, and no other.
    let svg = std::fs::read_to_string(dir.join("tradeoff.svg")).unwrap();
    // With several thresholds, a line per sample count over the thresholds.
    assert!(
        svg.contains(">cpu adaptive, thresholds, at most 16<") && !svg.contains(">gpu uniform<"),
        "{svg}"
    );
    assert!(!svg.contains(&format!(">{coarse}<")), "{svg}");
    // And the caption the sample counts timed.
    assert!(svg.contains("(points: 4, 16 samples per pixel)"), "{svg}");
}

#[test]
fn scaling_writes_a_table_a_csv_and_a_plot() {
    let dir = temp_dir("scaling");
    let args = [
        "scaling",
        "--triangles",
        "1000",
        "--instances",
        "1,20",
        "--width",
        "8",
        "--runs",
        "1",
        "--out",
        dir.to_str().unwrap(),
    ];
    let o = harness(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(dir.join("scaling.csv")).unwrap();
    // Three sizes, two backends, BVH and brute force; and the torus through the adapter's
    // ray queries (lavapipe 25 has them).
    assert_eq!(csv.lines().count(), 1 + 3 * 2 * 2 + 1, "{csv}");
    assert!(csv.contains("torus,992,cpu,bvh,") && csv.contains("lattice,20,gpu,brute_force,"));
    assert!(csv.contains("torus,992,gpu,ray_queries,"), "{csv}");
    let md = std::fs::read_to_string(dir.join("scaling.md")).unwrap();
    assert!(
        md.contains("| sphere lattice (instances) | 20 | cpu | BVH |"),
        "{md}"
    );
    assert!(std::fs::read_to_string(dir.join("scaling.svg"))
        .unwrap()
        .starts_with("<svg"));
    assert!(image::open(dir.join("scaling.png")).is_ok());
}

/// Bad input is one line and exit 2, with nothing written; a missing scene names its file.
#[test]
fn bad_input_is_exit_2_with_nothing_written() {
    let dir = temp_dir("bad");
    let out = dir.join("report");
    let scene = repo().join("scenes/seed-room.toml");
    let scene = scene.to_str().unwrap();
    let cases: [&[&str]; 18] = [
        &["acne", "--seeds", "9..3"],
        &["acne", "--seeds", "12"],
        &["acne", "--backends", "tpu"],
        &["acne", "--backends", "cpu,cpu"],
        &["scaling", "--runs", "0"],
        &["scaling", "--backends", "tpu"],
        &["scaling", "--backends", "auto"],
        &["scaling", "--triangles", "99999999999"],
        &["scaling", "--instances", "10,10"],
        &["tradeoff", "--scenes", "no/such/scene.toml"],
        &["tradeoff", "--configs", "cpu stratified,cpu halton"],
        &["tradeoff", "--configs", ""],
        &["tradeoff", "--adaptive-threshold", "2"],
        &["tradeoff", "--adaptive-threshold", "abc"],
        &["tradeoff", "--scenes", scene, "--width", "0"],
        // Refused before the reference, which would fill the cache first.
        &["tradeoff", "--scenes", scene, "--samples", "5"],
        &["tradeoff", "--runs", "-1"],
        &["adapter-facts", "--invocations", "63"],
    ];
    let cache = dir.join("cache");
    let elsewhere = [
        "--out",
        out.to_str().unwrap(),
        "--cache",
        cache.to_str().unwrap(),
    ];
    for args in cases {
        let mut args = args.to_vec();
        args.extend(["--out", out.to_str().unwrap()]);
        if args[0] == "tradeoff" {
            args.extend(["--cache", cache.to_str().unwrap()]);
        }
        let o = harness(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert_eq!(stderr(&o).trim().lines().count(), 1, "{}", stderr(&o));
        assert!(!out.exists(), "{args:?} wrote {}", out.display());
        assert!(!cache.exists(), "{args:?} wrote {}", cache.display());
    }
    let with = |args: &[&str]| harness(&[args, &elsewhere[..]].concat());
    assert!(
        stderr(&with(&["tradeoff", "--scenes", "no/such/scene.toml"]))
            .contains("no/such/scene.toml")
    );
    // Each said by the flag's own rule, in the words `traco` uses.
    for (args, said) in [
        (
            &["tradeoff", "--scenes", scene, "--width", "0"][..],
            "'0' for '--width <WIDTH>': 0 is not in 1..=16384",
        ),
        (
            &["tradeoff", "--runs", "-1"],
            "'-1' for '--runs <RUNS>': -1 is not in 1..=1000",
        ),
        (
            &["tradeoff", "--adaptive-threshold", "abc"],
            "--adaptive-threshold <ADAPTIVE_THRESHOLD>': not a number",
        ),
        (
            &["tradeoff", "--scenes", scene, "--samples", "5"],
            "--samples: sampler \"stratified\" needs a perfect square",
        ),
        (
            &["tradeoff", "--configs", ""],
            "--configs names no configuration",
        ),
        (
            &["scaling", "--triangles", "99999999999"],
            "'99999999999' for '--triangles <TRIANGLES>': 99999999999 is not in 18..=16777216",
        ),
        (
            &["scaling", "--backends", "auto"],
            "\"auto\" is not a path: cpu or gpu",
        ),
        (
            &["scaling", "--instances", "10,10"],
            "--instances names 10 twice",
        ),
        (
            &["acne", "--backends", "cpu,cpu"],
            "--backends names cpu twice",
        ),
        (
            &["adapter-facts", "--invocations", "63"],
            "'63' for '--invocations <INVOCATIONS>': 63 is not in 64..=16777216",
        ),
    ] {
        let mut args = args.to_vec();
        args.extend(["--out", out.to_str().unwrap()]);
        if args[0] == "tradeoff" {
            args.extend(["--cache", cache.to_str().unwrap()]);
        }
        let e = stderr(&harness(&args));
        assert!(e.contains(said), "{args:?}: {e}");
    }
    // An --out that cannot be written is refused before the minutes of measuring, not after:
    // the error is the only line, where a measurement would have said what it renders.
    let file = dir.join("a-file");
    std::fs::write(&file, "x").unwrap();
    let under = file.join("report");
    for command in ["tradeoff", "scaling"] {
        let o = harness(&[command, "--out", under.to_str().unwrap(), "--runs", "1"]);
        assert_eq!(o.status.code(), Some(2), "{command}: {}", stderr(&o));
        assert!(stderr(&o).contains("is not a directory"), "{}", stderr(&o));
        let all = format!("{}{}", String::from_utf8_lossy(&o.stdout), stderr(&o));
        assert_eq!(
            all.trim().lines().count(),
            1,
            "{command} measured first: {all}"
        );
    }
}

/// `traco-harness acne` renders its seeds on both paths and writes its table, a row a shape;
/// none of these scenes has acne, so it writes no scene (`acne::tests` has the count's control).
#[test]
fn acne_writes_its_table() {
    let dir = temp_dir("acne");
    let o = harness(&["acne", "--seeds", "0..12", "--out", dir.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let table = std::fs::read_to_string(dir.join("acne.md")).unwrap();
    // Each shape's row counts its scenes; together they are the seeds.
    let scenes = |shape: &str| -> usize {
        let row = table
            .lines()
            .find(|l| l.starts_with(&format!("| {shape} |")));
        row.and_then(|r| r.split('|').nth(2)?.trim().parse().ok())
            .unwrap_or_else(|| panic!("no row for {shape} in {table}"))
    };
    let each: Vec<usize> = ["sphere", "box", "plane", "mesh"].map(scenes).into();
    assert_eq!(each.iter().sum::<usize>(), 12, "{table}");
    assert!(each.iter().filter(|&&n| n > 0).count() >= 3, "{table}");
    assert!(table.contains("| all | 12 | 0 | 0 | 0 | 0 |"), "{table}");
    // The caption names both renderers, the GPU's by its adapter and driver.
    assert!(table.contains("; renderers: cpu; gpu "), "{table}");
    assert!(!dir.join("scenes").exists());
    // An --out that cannot be written is refused before any render.
    let file = dir.join("a-file");
    std::fs::write(&file, "x").unwrap();
    let o = harness(&["acne", "--out", file.join("report").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(stderr(&o).trim().lines().count(), 1, "{}", stderr(&o));
}

/// `traco-harness adapter-facts` measures every fact on the adapter; each shader pair's results
/// agree, or it fails.
#[test]
fn adapter_facts_measure_each_fact() {
    let dir = temp_dir("facts");
    let out = dir.join("facts.md");
    let o = harness(&[
        "adapter-facts",
        "--runs",
        "1",
        "--invocations",
        "256",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let table = std::fs::read_to_string(&out).unwrap();
    for fact in [
        "| loop budget per invocation |",
        "| NaN in WGSL |",
        "| uniform against storage arrays |",
        "| texels: storage array against texture array |",
    ] {
        assert!(table.contains(fact), "{fact} missing:\n{table}");
    }
    // The verdict this adapter must get: lavapipe before Mesa 25 ends loops after 65,535
    // iterations, Mesa 25's runs every loop to its end.
    let gpu = traco::gpu::Gpu::get(None).expect("an adapter");
    let want = if traco::gpu::adapter::has_loop_budget(&gpu.info) {
        "loops end after"
    } else {
        "no budget: every loop runs to its end"
    };
    assert!(table.contains(want), "{want} missing:\n{table}");
}
