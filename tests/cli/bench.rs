//! `traco bench`: every backend and sample count, timed in rounds.

use crate::common::{stderr, temp_dir, traco};
use crate::run::{refused, small, write};

/// `traco bench`'s rows, as (backend, spp, Mrays/s), in the table's order.
fn bench_rows(table: &str) -> Vec<(String, u32, f64)> {
    table
        .lines()
        .filter(|l| l.starts_with("| cpu") || l.starts_with("| gpu"))
        .map(|l| {
            let cells: Vec<&str> = l.split('|').map(str::trim).collect();
            (
                cells[1].to_string(),
                cells[4].parse().unwrap(),
                cells[7].parse().unwrap(),
            )
        })
        .collect()
}

#[test]
fn bench_times_every_backend_and_sample_count_in_rounds() {
    let dir = temp_dir("bench");
    let scene = write(&dir, "s.toml", &small());
    let out = dir.join("bench.md");
    let bench = |args: &[&str]| traco(&[&["bench", scene.to_str().unwrap()], args].concat());
    let o = bench(&[
        "--width",
        "16",
        "--height",
        "12",
        "--samples",
        "1,4",
        "--runs",
        "2",
        "--backends",
        "cpu,gpu",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let table = String::from_utf8_lossy(&o.stdout);
    assert!(table.contains("median of 2 warm runs"), "{table}");
    assert!(table.contains("in rounds"), "{table}");
    let written = std::fs::read_to_string(&out).unwrap();
    assert_eq!(written.trim_end(), table.trim_end());
    let rows = bench_rows(&table);
    let order: Vec<(&str, u32)> = rows.iter().map(|(b, n, _)| (b.as_str(), *n)).collect();
    // Rows stay grouped by backend, though the runs went in rounds over them.
    assert_eq!(order, [("cpu", 1), ("cpu", 4), ("gpu", 1), ("gpu", 4)]);
    // The device is named as the adapter names itself; the CPU path has no traversal.
    for row in table.lines().filter(|l| l.starts_with("| cpu")) {
        assert_eq!(row.split('|').nth(3).map(str::trim), Some("–"), "{row}");
    }
    // `auto` on the GPU path names what it took: without meshes, the kernel's own walks.
    for row in table.lines().filter(|l| l.starts_with("| gpu")) {
        let traversal = row.split('|').nth(3).map(str::trim);
        assert_eq!(traversal, Some("auto: software"), "{row}");
    }
    assert!(
        table.contains("(LLVM ") || !table.contains("llvmpipe"),
        "{table}"
    );
    assert!(rows.iter().all(|r| r.2 > 0.0), "{table}");
    // The parser sees a row out of place (negative control).
    let mut lines: Vec<&str> = table.lines().collect();
    let first = lines.iter().position(|l| l.starts_with("| cpu")).unwrap();
    lines.swap(first, first + 2);
    assert_ne!(bench_rows(&lines.join("\n")), rows);
    assert!(refused(&bench(&["--runs", "0"])).contains("--runs"));
    // Counts are refused by their flags' own rules, negative ones too.
    for (flag, value, rule) in [
        (
            "--samples",
            "1,0",
            "'0' for '--samples <SAMPLES>': 0 is not in 1..=65536",
        ),
        (
            "--height",
            "0",
            "'0' for '--height <HEIGHT>': 0 is not in 1..=16384",
        ),
        ("--width", "-1", "--width <WIDTH>': -1 is not in 1..=16384"),
        ("--runs", "-2", "--runs <RUNS>': -2 is not in 1..=1000"),
    ] {
        let e = refused(&bench(&[flag, value]));
        assert!(e.contains(rule), "{flag} {value}: {e}");
    }
    // A table over the scene would lose it; a traversal asked of the CPU path alone would be
    // timed as another.
    let e = refused(&bench(&["--out", scene.to_str().unwrap()]));
    assert!(e.contains("is one of the files the scene reads"), "{e}");
    assert!(std::fs::read_to_string(&scene)
        .unwrap()
        .starts_with("[render]"));
    // An image's name is refused before any run: the table is text.
    let png = dir.join("table.png");
    let e = refused(&bench(&["--out", png.to_str().unwrap()]));
    assert!(
        e.contains("the table is Markdown text, not an image"),
        "{e}"
    );
    assert!(!png.exists());
    let e = refused(&bench(&["--backends", "cpu", "--traversal", "hardware"]));
    assert!(e.contains("--traversal is the GPU path's"), "{e}");
    let e = refused(&bench(&["--backends", "cpu", "--no-specialize"]));
    assert!(e.contains("--no-specialize is the GPU path's"), "{e}");
    // A scene beyond the GPU path's f32 is the input's fault, said of the scene in bench's own
    // words; the CPU path alone times it (the control).
    let far = write(
        &dir,
        "far.toml",
        &small().replace("[1.0, 2.0, 3.0]", "[1e39, 2.0, 3.0]"),
    );
    let far_bench = |backends: &str| {
        traco(&[
            "bench",
            far.to_str().unwrap(),
            "--width",
            "4",
            "--height",
            "3",
            "--samples",
            "1",
            "--runs",
            "1",
            "--backends",
            backends,
        ])
    };
    let e = refused(&far_bench("cpu,gpu"));
    assert!(e.starts_with(&format!("error: {}: ", far.display())), "{e}");
    assert!(e.trim_end().ends_with("; use --backends cpu"), "{e}");
    let o = far_bench("cpu");
    assert!(o.status.success(), "{}", stderr(&o));
    // A list naming one thing twice would time it twice.
    for (flag, list, what) in [
        ("--samples", "1,4,1", "--samples names 1 twice"),
        ("--backends", "cpu,cpu", "--backends names cpu twice"),
        (
            "--traversal",
            "software,software",
            "--traversal names software twice",
        ),
    ] {
        let e = refused(&bench(&[flag, list]));
        assert!(e.contains(what), "{flag} {list}: {e}");
    }
    // A count the scene's sampler cannot take (the grid's are squares) says which timed it.
    let grid = write(
        &dir,
        "grid.toml",
        &small().replace("height = 12\n", "height = 12\nsampler = \"grid\"\n"),
    );
    let o = traco(&[
        "bench",
        grid.to_str().unwrap(),
        "--width",
        "16",
        "--height",
        "12",
        "--samples",
        "4,5",
        "--backends",
        "cpu",
        "--runs",
        "1",
    ]);
    let table = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        table.contains("| 4 |") && table.contains("| 5 (uniform) |"),
        "{table}"
    );
    // And a notice says so, of that count alone.
    let log = stderr(&o);
    let notices: Vec<&str> = log
        .lines()
        .filter(|l| l.contains("timed with the uniform sampler"))
        .collect();
    assert_eq!(notices.len(), 1, "{log}");
    assert!(
        notices[0].starts_with("notice: 5 samples timed"),
        "{notices:?}"
    );
}
