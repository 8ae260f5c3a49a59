//! `traco compare`: the image comparator of the tests, for any two renders.

use super::{progress, Failure};
use std::path::PathBuf;
use traco::compare::{compare, Tolerance};
use traco::film::Film;

#[derive(clap::Args)]
pub struct CompareArgs {
    /// The reference image (PNG, JPEG or EXR; a traco EXR must be a whole frame).
    pub reference: PathBuf,
    /// The image compared with it, of the same size.
    pub test: PathBuf,
    /// Write the reference, dimmed, with every pixel that differs by more than 1/255 in red.
    #[arg(long)]
    pub diff: Option<PathBuf>,
}

/// What a comparison allocates beyond its two films, in bytes a pixel: 88 measured (peak
/// resident memory of two 4096² images that differ everywhere, less the films' 24), with a margin.
const COMPARE_BYTES_PER_PIXEL: u64 = 96;

/// From 16 million pixels a comparison takes long enough (about 20 s on this project's 2-core
/// test machines) to be told before it starts.
const LONG_COMPARE_PIXELS: u64 = 1 << 24;

/// Exit status 0 when the images agree within the CPU-versus-GPU tolerance, 1 when not, 2 when
/// an image cannot be read or the diff or the summary written (`main`).
pub fn run(args: CompareArgs) -> Result<(), Failure> {
    if let Some(path) = &args.diff {
        super::check_writable_image(path)?;
        let compared = [args.reference.as_path(), args.test.as_path()];
        super::not_over("--diff", path, compared, "the images compared")?;
    }
    let a = whole_frame(&args.reference)?;
    let b = whole_frame(&args.test)?;
    if (a.width, a.height) != (b.width, b.height) {
        return Err(Failure::Input(format!(
            "the images differ in size: {} is {}x{}, {} is {}x{}",
            args.reference.display(),
            a.width,
            a.height,
            args.test.display(),
            b.width,
            b.height
        )));
    }
    let pixels = a.width as u64 * a.height as u64;
    // Beyond the two films: FLIP's maps and the list of differing pixels, asked of the
    // allocator first, since FLIP's own allocations are not checked.
    let need = pixels.saturating_mul(COMPARE_BYTES_PER_PIXEL);
    if !traco::files::can_allocate(need) {
        // Exit status 2, as for images that cannot be read: 1 says they differ.
        return Err(Failure::Input(format!(
            "comparing two {}x{} images needs about {} more, which this machine cannot \
             allocate",
            a.width,
            a.height,
            traco::files::gib(need)
        )));
    }
    if pixels >= LONG_COMPARE_PIXELS {
        progress::say(
            progress::Mode::Plain,
            "notice",
            &format!(
                "comparing two {}x{} images: FLIP's error runs on one core, about a second a \
                 million pixels",
                a.width, a.height
            ),
        );
    }
    let c = compare(&a, &b);
    super::print_out(&c.to_string());
    if let Some(path) = &args.diff {
        let mut diff = a.clone();
        for p in &mut diff.pixels {
            *p = p.map(|v| 0.25 * v);
        }
        for d in &c.differences {
            diff.pixels[(d.y * a.width + d.x) as usize] = [1.0, 0.0, 0.0];
        }
        // Exit status 2, as for an image that cannot be read: 1 says the images differ.
        diff.write(path)
            .map_err(|e| Failure::Input(super::one_line(&e)))?;
    }
    // The whole comparison is the output above: the error says what missed.
    let missed = c.missed(Tolerance::CROSS_PRECISION);
    match missed.is_empty() {
        true => Ok(()),
        false => Err(Failure::Other(anyhow::anyhow!(
            "the images differ beyond tolerance: {}",
            missed.join("; ")
        ))),
    }
}

/// The image at `path`. A piece of a frame (`render --crop` or `--tile`) is refused: read as an
/// image it would be the whole frame, black outside the piece. A traco EXR is decoded once, as
/// a piece; any other image as an image.
fn whole_frame(path: &std::path::Path) -> Result<Film, Failure> {
    let Ok(piece) = traco::merge::read_piece(path) else {
        return Film::read(path).map_err(|e| Failure::Input(super::one_line(&e)));
    };
    let (w, h) = piece.framing.frame;
    if !piece.framing.crop.is_whole(w, h) {
        return Err(Failure::Input(format!(
            "{}: a piece ({}) of a {w}x{h} frame, not a whole image: `traco merge` joins pieces",
            path.display(),
            piece.framing.crop
        )));
    }
    Ok(piece.film)
}
