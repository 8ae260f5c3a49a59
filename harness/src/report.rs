//! A measurement's report on disk: DIR/STEM.md, .csv, .svg and .png, then one line saying so.

use crate::plot::Plot;
use anyhow::Context;
use std::path::Path;

/// `dir` can be made and written: its nearest existing folder takes a file. Checked before a
/// measurement of minutes, so that none ends in "cannot write", and without writing anything
/// that stays. A failure is the user's input (exit status 2).
pub fn check_dir(dir: &Path, flag: &str) -> anyhow::Result<()> {
    let Some(existing) = dir
        .ancestors()
        .find(|a| a.exists() || a.as_os_str().is_empty())
    else {
        return Ok(());
    };
    let existing = if existing.as_os_str().is_empty() {
        Path::new(".")
    } else {
        existing
    };
    if !existing.is_dir() {
        return Err(crate::input(format!(
            "{flag} {}: {} is not a directory",
            dir.display(),
            existing.display()
        )));
    }
    let probe = existing.join(format!(".traco-harness-write-test.{}", std::process::id()));
    traco::outputs::can_create(&probe)
        .map_err(|e| crate::input(format!("{flag} {}: cannot write there: {e}", dir.display())))
}

/// `file` can be written: its folder exists and takes a file, and it is no folder itself.
pub fn check_file(file: &Path, flag: &str) -> anyhow::Result<()> {
    traco::files::writable(file).map_err(|e| crate::input(format!("{flag} {e}")))
}

pub fn write(
    dir: &Path,
    stem: &str,
    markdown: String,
    csv: String,
    plot: &Plot,
) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot write {}", dir.display()))?;
    for (ext, text) in [("md", markdown), ("csv", csv), ("svg", plot.svg())] {
        let file = dir.join(format!("{stem}.{ext}"));
        std::fs::write(&file, text).with_context(|| format!("cannot write {}", file.display()))?;
    }
    let png = dir.join(format!("{stem}.png"));
    plot.png()
        .save(&png)
        .with_context(|| format!("cannot write {}", png.display()))?;
    println!("{stem}: wrote {}/{stem}.{{md,csv,svg,png}}", dir.display());
    Ok(())
}
