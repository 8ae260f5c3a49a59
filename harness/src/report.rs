//! A measurement's report on disk: DIR/STEM.md, .csv, .svg and .png, then one line saying so.

use crate::plot::Plot;
use anyhow::Context;
use std::path::Path;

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
