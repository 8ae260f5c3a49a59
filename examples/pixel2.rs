fn main() -> anyhow::Result<()> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let f = traco::film::Film::read(a[0].as_ref())?;
    let (x, y): (u32, u32) = (a[1].parse()?, a[2].parse()?);
    println!("{:?}", f.get(x, y));
    Ok(())
}
