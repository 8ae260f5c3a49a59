//! Compares two images with traco's comparator:
//! `cargo run --release --example compare -- REFERENCE TEST [DIFF.png]`; the optional third
//! image marks every pixel that differs by more than 1/255 in red over a dimmed reference.
fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    anyhow::ensure!(
        args.len() == 2 || args.len() == 3,
        "usage: compare REFERENCE TEST [DIFF.png]"
    );
    let a = traco::film::Film::read(args[0].as_ref())?;
    let b = traco::film::Film::read(args[1].as_ref())?;
    let c = traco::compare::compare(&a, &b);
    println!("{c}");
    if let Some(out) = args.get(2) {
        let mut diff = a.clone();
        for p in &mut diff.pixels {
            *p = p.map(|v| 0.25 * v);
        }
        for d in &c.differences {
            diff.pixels[(d.y * a.width + d.x) as usize] = [1.0, 0.0, 0.0];
        }
        diff.write(out.as_ref())?;
    }
    Ok(())
}
