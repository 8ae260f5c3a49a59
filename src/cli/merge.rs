//! `traco merge`: the EXR pieces of a frame into the frame, refused unless they are all of one
//! render, do not overlap and cover it.

use super::Failure;
use std::path::PathBuf;
use traco::merge::{merge, read_piece};

#[derive(clap::Args)]
pub struct MergeArgs {
    /// The pieces: EXR files written by `traco render --tile` or `--crop`.
    #[arg(required = true)]
    pub pieces: Vec<PathBuf>,
    /// The frame, .png or .exr.
    #[arg(short, long)]
    pub output: PathBuf,
}

pub fn run(args: MergeArgs) -> Result<(), Failure> {
    super::check_writable_image(&args.output)?;
    // Not over a piece: it would be lost, and with it the merge's own check of that piece.
    let pieces = args.pieces.iter().map(PathBuf::as_path);
    super::not_over("-o", &args.output, pieces, "the pieces")?;
    named_once(&args.pieces)?;
    let pieces = args
        .pieces
        .iter()
        .map(|p| read_piece(p))
        .collect::<Result<Vec<_>, _>>()
        .map_err(Failure::Input)?;
    let (film, framing) = merge(&pieces).map_err(Failure::Input)?;
    film.write_framed(&args.output, &framing)?;
    super::print_out(&format!(
        "{}: {}x{} from {} piece{}",
        args.output.display(),
        film.width,
        film.height,
        pieces.len(),
        if pieces.len() == 1 { "" } else { "s" }
    ));
    Ok(())
}

/// Each piece named once, told before any is read (a piece named twice would be decoded twice,
/// then refused as overlapping itself): by the file, however it is spelled or linked.
fn named_once(pieces: &[PathBuf]) -> Result<(), Failure> {
    let mut seen = std::collections::HashMap::new();
    for p in pieces {
        let Some(id) = traco::files::file_id(p) else {
            continue;
        };
        if let Some(first) = seen.insert(id, p) {
            return Err(Failure::Input(match first == p {
                true => format!("{} is named twice", p.display()),
                false => format!(
                    "{} and {} are one file, named twice",
                    first.display(),
                    p.display()
                ),
            }));
        }
    }
    Ok(())
}
