//! Compares two images with traco's comparator: `cargo run --release --example compare -- A B`.
fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    anyhow::ensure!(args.len() == 2, "usage: compare REFERENCE TEST");
    let a = traco::film::Film::read(args[0].as_ref())?;
    let b = traco::film::Film::read(args[1].as_ref())?;
    println!("{}", traco::compare::compare(&a, &b));
    Ok(())
}
