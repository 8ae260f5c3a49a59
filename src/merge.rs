//! Pieces of a frame back into the frame (`traco merge`), and the provenance that says which
//! pieces belong together: the scene's fingerprint, the resolved settings, the renderer and the
//! piece, written into each EXR piece's header.

use crate::film::{Film, Framing, PROVENANCE_ATTRIBUTE};
use crate::geometry::Crop;
use crate::scene::{RenderSettings, SamplerKind, Scene, Traversal};
use std::path::{Path, PathBuf};

/// The provenance of a render of `crop`: `key: value` lines, the piece last.
pub fn provenance(scene: &Scene, renderer: &str, crop: &Crop) -> String {
    format!(
        "traco: {}\nscene: {:016x}\nsettings: {:?}\nrenderer: {renderer}\npiece: {crop}",
        env!("CARGO_PKG_VERSION"),
        scene.fingerprint,
        deciding(&scene.render)
    )
}

/// The settings that decide a render's pixels: those that change nothing under the others are
/// left at fixed values (the seed under the grid sampler, which draws nothing; the threshold
/// under any sampler but the adaptive one; the traversal, since the renderer line names how
/// meshes were traced), so that pieces rendered with and without them merge.
fn deciding(render: &RenderSettings) -> RenderSettings {
    let mut r = render.clone();
    if r.sampler == SamplerKind::Grid {
        r.seed = 0;
    }
    if r.sampler != SamplerKind::Adaptive {
        r.adaptive_threshold = 0.0;
    }
    r.traversal = Traversal::Auto;
    r
}

/// The provenance without its `piece` line: what every piece of one frame shares.
fn shared(provenance: &str) -> Vec<&str> {
    provenance
        .lines()
        .filter(|l| !l.starts_with("piece: "))
        .collect()
}

/// One piece read back: its pixels, where they lie, and what rendered them.
pub struct Piece {
    pub path: PathBuf,
    pub film: Film,
    pub framing: Framing,
}

/// Reads an EXR piece written by `traco render`.
pub fn read_piece(path: &Path) -> Result<Piece, String> {
    use exr::prelude::*;
    let name = path.display();
    let bytes = crate::files::read_file(path).map_err(|e| format!("{name}: cannot read: {e}"))?;
    crate::files::not_empty(&bytes).map_err(|e| format!("{name}: not an EXR piece: {e}"))?;
    let side = crate::scene::MAX_IMAGE_SIDE as usize;
    let meta = crate::files::exr_within(&bytes, side).map_err(|e| format!("{name}: {e}"))?;
    // Told by the header alone, so that an EXR traco did not write is not decoded twice by
    // `traco compare`, which reads it as an image next.
    let no_provenance =
        || format!("{name}: no `{PROVENANCE_ATTRIBUTE}` attribute: not a piece rendered by traco");
    if let Some(meta) = meta {
        let key = Text::from(PROVENANCE_ATTRIBUTE);
        if !meta
            .headers
            .iter()
            .any(|h| h.own_attributes.other.contains_key(&key))
        {
            return Err(no_provenance());
        }
    }
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .rgb_channels(
            |size, _| (size.width(), vec![[0f32; 3]; size.area()]),
            |(width, pixels): &mut (usize, Vec<[f32; 3]>),
             p: Vec2<usize>,
             (r, g, b): (f32, f32, f32)| {
                pixels[p.y() * *width + p.x()] = [r, g, b];
            },
        )
        .first_valid_layer()
        .all_attributes()
        .from_buffered(std::io::Cursor::new(bytes.as_slice()))
        .map_err(|e| {
            let fault = crate::files::exr_fault(e, &bytes);
            format!("{name}: not a readable EXR piece ({fault})")
        })?;
    // The file's bytes go before its pixels are copied out: a piece under a memory cap holds
    // one copy at a time.
    drop(bytes);
    let layer = &image.layer_data;
    let provenance = match layer
        .attributes
        .other
        .get(&Text::from(PROVENANCE_ATTRIBUTE))
    {
        Some(AttributeValue::Text(t)) => t.to_string(),
        _ => return Err(no_provenance()),
    };
    let display = image.attributes.display_window;
    let position = layer.attributes.layer_position;
    let (w, h) = (layer.size.width() as u32, layer.size.height() as u32);
    if display.position != Vec2(0, 0) || position.x() < 0 || position.y() < 0 {
        return Err(format!(
            "{name}: a display window or data window traco does not write"
        ));
    }
    let side = crate::scene::MAX_IMAGE_SIDE as usize;
    if display.size.width() > side || display.size.height() > side {
        return Err(format!("{name}: a frame beyond {side} pixels a side"));
    }
    let frame = (display.size.width() as u32, display.size.height() as u32);
    let crop = crate::geometry::Crop {
        x0: position.x() as u32,
        y0: position.y() as u32,
        x1: position.x() as u32 + w,
        y1: position.y() as u32 + h,
    };
    if crop.x1 > frame.0 || crop.y1 > frame.1 {
        return Err(format!(
            "{name}: its data window {crop} leaves its {}x{} frame",
            frame.0, frame.1
        ));
    }
    if !provenance.lines().any(|l| l == format!("piece: {crop}")) {
        return Err(format!(
            "{name}: its data window {crop} is not the piece its header names"
        ));
    }
    let film = Film {
        width: w,
        height: h,
        pixels: layer.channel_data.pixels.1.clone(),
    };
    Ok(Piece {
        path: path.to_path_buf(),
        film,
        framing: Framing {
            frame,
            crop,
            provenance: Some(provenance),
        },
    })
}

/// Of two provenance lines that differ, the top-level fields that do, joined (`samples: 4`
/// against `samples: 16` of the whole settings line), or the lines themselves.
fn fields_that_differ(a: &str, b: &str) -> (String, String) {
    let (fa, fb) = (top_level_fields(a), top_level_fields(b));
    if fa.len() == fb.len() {
        let (x, y): (Vec<&str>, Vec<&str>) = fa.into_iter().zip(fb).filter(|(x, y)| x != y).unzip();
        if !x.is_empty() {
            let worded = |f: Vec<&str>| f.into_iter().map(in_scene_words).collect::<Vec<_>>();
            return (worded(x).join(", "), worded(y).join(", "));
        }
    }
    (a.to_string(), b.to_string())
}

/// The first provenance line of two pieces that differ, matched by key (`settings`, `renderer`)
/// so that a line one piece lacks, or has more than once, is said so, not set against the next
/// line; each said short, as a damaged piece's line may be of any length.
fn first_difference(a: &[&str], b: &[&str]) -> (String, String) {
    let key = |line: &str| line.split_once(": ").map_or(line, |(k, _)| k).to_string();
    let short = |line: &str| crate::scene::shortened(line, 100);
    let of = |lines: &[&str], k: &str| -> Vec<String> {
        lines
            .iter()
            .filter(|l| key(l) == k)
            .map(|l| l.to_string())
            .collect()
    };
    // A key's lines as one piece has them: one line, none, or how many.
    let said = |lines: &[String], k: &str| match lines {
        [] => format!("(no {} line)", short(k)),
        [line] => short(line),
        more => format!("({} {} lines)", more.len(), short(k)),
    };
    for k in a.iter().chain(b).map(|l| key(l)) {
        let (x, y) = (of(a, &k), of(b, &k));
        if x != y {
            return match (&x[..], &y[..]) {
                ([l], [r]) => {
                    let (l, r) = fields_that_differ(l, r);
                    (short(&l), short(&r))
                }
                _ => (said(&x, &k), said(&y, &k)),
            };
        }
    }
    (
        "its lines in one order".into(),
        "the same lines in another".into(),
    )
}

/// A settings field as the scene format writes it, not as Rust's `Debug` (which the provenance
/// keeps, so that every field is in it): `sampler: grid`, not `Grid`; `background: [0.1, 0.1,
/// 0.1]`, not `DVec3(0.1, 0.1, 0.1)`.
fn in_scene_words(field: &str) -> String {
    if let Some((key @ ("sampler" | "traversal"), value)) = field.split_once(": ") {
        return format!("{key}: {}", value.to_lowercase());
    }
    match field.split_once(": DVec3(") {
        Some((key, v)) => format!("{key}: [{}]", v.trim_end_matches(')')),
        None => field.to_string(),
    }
}

/// A provenance line's fields inside its outer braces; commas inside brackets or parentheses
/// separate a field's own parts. A line without braces is one field (a renderer's adapter
/// holds commas of its own).
fn top_level_fields(line: &str) -> Vec<&str> {
    let Some(s) = line.find('{').map(|k| &line[k..]) else {
        return vec![line];
    };
    let mut out = Vec::new();
    let (mut depth, mut start) = (0i32, 0);
    for (i, c) in s.char_indices() {
        match c {
            '{' | '[' | '(' => depth += 1,
            '}' | ']' | ')' => depth -= 1,
            ',' if depth == 1 => {
                out.push(s[start..i].trim_start_matches(['{', ' ']).trim());
                start = i + 1;
            }
            _ => {}
        }
    }
    out.push(s[start..].trim().trim_end_matches('}').trim());
    out
}

/// The frame the pieces make, with its provenance, or why they do not make one: pieces of
/// another scene, settings or renderer, pieces that overlap, or pixels no piece covers.
pub fn merge(pieces: &[Piece]) -> Result<(Film, Framing), String> {
    let Some(first) = pieces.first() else {
        return Err("no pieces to merge".into());
    };
    // traco renders colours, never NaN, infinities or negative values: a piece holding one
    // was written by something else, or damaged.
    for p in pieces {
        if let Some(at) = p
            .film
            .pixels
            .iter()
            .position(|c| !c.iter().all(|v| v.is_finite() && *v >= 0.0))
        {
            let (x, y) = (at as u32 % p.film.width, at as u32 / p.film.width);
            let [r, g, b] = p.film.pixels[at];
            return Err(format!(
                "{}: pixel ({}, {}) of the frame is ({r}, {g}, {b}), not a colour traco renders (finite and not negative)",
                p.path.display(),
                p.framing.crop.x0 + x,
                p.framing.crop.y0 + y
            ));
        }
    }
    let text = |p: &Piece| p.framing.provenance.clone().unwrap_or_default();
    let frame = first.framing.frame;
    for p in &pieces[1..] {
        let (a, b) = (text(first), text(p));
        let (x, y) = (shared(&a), shared(&b));
        if x != y {
            let (x, y) = first_difference(&x, &y);
            return Err(format!(
                "{} and {} are pieces of different renders: `{x}` against `{y}`",
                first.path.display(),
                p.path.display()
            ));
        }
        if p.framing.frame != frame {
            return Err(format!(
                "{} and {} are pieces of frames of different sizes",
                first.path.display(),
                p.path.display()
            ));
        }
    }
    for (i, a) in pieces.iter().enumerate() {
        for b in &pieces[i + 1..] {
            if a.framing.crop.overlaps(&b.framing.crop) {
                return Err(format!(
                    "{} ({}) and {} ({}) overlap",
                    a.path.display(),
                    a.framing.crop,
                    b.path.display(),
                    b.framing.crop
                ));
            }
        }
    }
    // The pieces do not overlap, so their pixels add up to the frame's only where they cover
    // it: told from their rectangles before the frame's film is made.
    let covered: u64 = pieces.iter().map(|p| p.framing.crop.pixels()).sum();
    let frame_pixels = frame.0 as u64 * frame.1 as u64;
    if covered < frame_pixels {
        let rows = 0..frame.1;
        let (first, last) = rows
            .clone()
            .find_map(|y| uncovered_in_row(pieces, frame.0, y).map(|(x, _)| (x, y)))
            .zip(
                rows.rev()
                    .find_map(|y| uncovered_in_row(pieces, frame.0, y).map(|(_, x)| (x, y))),
            )
            .unwrap_or_default();
        return Err(format!(
            "{} pixel(s) of the {}x{} frame are in no piece, from ({}, {}) to ({}, {})",
            frame_pixels - covered,
            frame.0,
            frame.1,
            first.0,
            first.1,
            last.0,
            last.1
        ));
    }
    // The film and its encoded copy, as `render` asks: one line, not an abort.
    let film_bytes = Film::bytes_for(frame_pixels);
    if !crate::files::can_allocate(film_bytes) {
        return Err(format!(
            "the {}x{} frame needs about {} for its film, which this machine cannot allocate",
            frame.0,
            frame.1,
            crate::files::gib(film_bytes)
        ));
    }
    let mut film = Film::new(frame.0, frame.1);
    for p in pieces {
        let c = p.framing.crop;
        let width = c.width() as usize;
        for y in c.y0..c.y1 {
            let row = y as usize * frame.0 as usize + c.x0 as usize;
            let from = (y - c.y0) as usize * width;
            film.pixels[row..row + width].copy_from_slice(&p.film.pixels[from..from + width]);
        }
    }
    let whole = Crop::whole(frame.0, frame.1);
    let provenance = shared(&text(first)).join("\n") + &format!("\npiece: {whole}");
    Ok((
        film,
        Framing {
            frame,
            crop: whole,
            provenance: Some(provenance),
        },
    ))
}

/// The first and the last column of row `y` (of a frame `width` wide) that no piece covers.
fn uncovered_in_row(pieces: &[Piece], width: u32, y: u32) -> Option<(u32, u32)> {
    let mut spans: Vec<(u32, u32)> = (pieces.iter().map(|p| p.framing.crop))
        .filter(|c| c.y0 <= y && y < c.y1)
        .map(|c| (c.x0, c.x1))
        .collect();
    spans.sort_unstable();
    let mut x = 0;
    let mut first = None;
    let mut last = None;
    for (x0, x1) in spans.into_iter().chain([(width, width)]) {
        if x0 > x {
            first.get_or_insert(x);
            last = Some(x0 - 1);
        }
        x = x.max(x1);
    }
    first.zip(last)
}

#[cfg(test)]
mod tests {
    use super::{deciding, fields_that_differ, first_difference, read_piece};
    use crate::film::{Film, Framing};
    use crate::scene::{RenderSettings, SamplerKind, Traversal};

    /// Provenance lines are matched by key: a damaged piece's missing, extra or repeated line
    /// is named as such, and a long line said short.
    #[test]
    fn the_first_difference_of_two_provenances_is_named_by_key() {
        let full = [
            "traco: 1",
            "scene: 5",
            "settings: S { seed: 0 }",
            "renderer: cpu",
        ];
        let said = |b: &[&str]| first_difference(&full, b);
        // The control: one value changed, named as itself.
        let other = [
            "traco: 1",
            "scene: 6",
            "settings: S { seed: 0 }",
            "renderer: cpu",
        ];
        assert_eq!(said(&other), ("scene: 5".into(), "scene: 6".into()));
        let without = ["traco: 1", "scene: 5", "renderer: cpu"];
        assert_eq!(
            said(&without),
            (
                "settings: S { seed: 0 }".into(),
                "(no settings line)".into()
            )
        );
        let extra = [
            "traco: 1",
            "scene: 5",
            "settings: S { seed: 0 }",
            "renderer: cpu",
            "x: 1",
        ];
        assert_eq!(said(&extra), ("(no x line)".into(), "x: 1".into()));
        let twice = [
            "traco: 1",
            "scene: 5",
            "scene: 5",
            "settings: S { seed: 0 }",
            "renderer: cpu",
        ];
        assert_eq!(said(&twice), ("scene: 5".into(), "(2 scene lines)".into()));
        assert_eq!(
            first_difference(&twice, &full),
            ("(2 scene lines)".into(), "scene: 5".into())
        );
        let two = [
            "traco: 1",
            "scene: 5",
            "scene: 6",
            "settings: S { seed: 0 }",
            "renderer: cpu",
        ];
        assert_eq!(said(&two), ("scene: 5".into(), "(2 scene lines)".into()));
        let turned = [
            "scene: 5",
            "traco: 1",
            "settings: S { seed: 0 }",
            "renderer: cpu",
        ];
        assert_eq!(said(&turned).1, "the same lines in another");
        let long = format!("renderer: {}", "g".repeat(1000));
        let damaged = ["traco: 1", "scene: 5", "settings: S { seed: 0 }", &long];
        let (x, y) = said(&damaged);
        assert_eq!(x, "renderer: cpu");
        assert!(
            y.starts_with("renderer: ggg") && y.ends_with("(910 more characters)"),
            "{y}"
        );
    }

    /// Settings that change no pixel under the others are recorded at fixed values; those
    /// that do are recorded as they are.
    #[test]
    fn only_the_settings_that_decide_pixels_tell_pieces_apart() {
        let differ = |a: RenderSettings, b: RenderSettings| deciding(&a) != deciding(&b);
        let with = |sampler: SamplerKind| RenderSettings {
            sampler,
            ..Default::default()
        };
        let seed = |r: RenderSettings| RenderSettings { seed: 7, ..r };
        let threshold = |r: RenderSettings| RenderSettings {
            adaptive_threshold: 0.1,
            ..r
        };
        let hardware = |r: RenderSettings| RenderSettings {
            traversal: Traversal::Hardware,
            ..r
        };
        let grid = with(SamplerKind::Grid);
        assert!(!differ(grid.clone(), seed(grid.clone())));
        assert!(!differ(grid.clone(), threshold(grid.clone())));
        assert!(!differ(grid.clone(), hardware(grid.clone())));
        // Negative controls: where they decide pixels they are kept.
        for kind in [
            SamplerKind::Uniform,
            SamplerKind::Stratified,
            SamplerKind::Adaptive,
        ] {
            assert!(differ(with(kind), seed(with(kind))), "{kind:?}");
        }
        let adaptive = with(SamplerKind::Adaptive);
        assert!(differ(adaptive.clone(), threshold(adaptive)));
        assert!(differ(
            grid.clone(),
            RenderSettings {
                max_depth: 2,
                ..grid
            }
        ));
    }

    /// `traco compare` decodes a traco EXR once, as a piece: its pixels must be those the image
    /// decoder gives, to the bit (values no 8-bit or f16 store keeps exactly among them).
    #[test]
    fn a_whole_frame_piece_reads_as_the_image_decoder_reads_it() {
        let mut film = Film::new(5, 3);
        for (i, p) in film.pixels.iter_mut().enumerate() {
            *p = [
                i as f32 * 0.1234567,
                1.0 / (i as f32 + 3.0),
                1e-7 * i as f32 + 2.5,
            ];
        }
        let dir = std::env::temp_dir().join(format!("traco-merge-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("whole.exr");
        let mut framing = Framing::whole(&film);
        framing.provenance = Some(format!("scene: test\npiece: {}", framing.crop));
        film.write_framed(&path, &framing).unwrap();
        let piece = read_piece(&path).unwrap();
        let decoded = Film::read(&path).unwrap();
        let bits =
            |f: &Film| -> Vec<[u32; 3]> { f.pixels.iter().map(|p| p.map(f32::to_bits)).collect() };
        assert_eq!(bits(&piece.film), bits(&film));
        assert_eq!(bits(&decoded), bits(&film));
        // The comparison sees one ulp.
        let mut off = film.clone();
        off.pixels[7][1] = f32::from_bits(off.pixels[7][1].to_bits() + 1);
        assert_ne!(bits(&off), bits(&piece.film));
        std::fs::remove_dir_all(&dir).ok();
    }

    /// A piece with a NaN, an infinity or a negative channel is refused, naming the pixel in
    /// frame coordinates; the same piece with a colour there merges.
    #[test]
    fn a_piece_of_values_traco_never_renders_is_refused() {
        let dir = std::env::temp_dir().join(format!("traco-merge-bad-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("bottom.exr");
        let piece = |value: f32| {
            let mut film = Film::new(4, 2);
            film.pixels[6] = [0.5, value, 0.25];
            let crop = crate::geometry::Crop {
                x0: 0,
                y0: 2,
                x1: 4,
                y1: 4,
            };
            let framing = Framing {
                frame: (4, 4),
                crop,
                provenance: Some(format!("scene: test\npiece: {crop}")),
            };
            film.write_framed(&path, &framing).unwrap();
            super::merge(&[read_piece(&path).unwrap()])
        };
        for bad in [f32::NAN, f32::INFINITY, -1.0] {
            let Err(e) = piece(bad) else {
                panic!("{bad} merged");
            };
            assert!(
                e.contains("bottom.exr: pixel (2, 3) of the frame is (0.5, "),
                "{e}"
            );
        }
        // Negative control: a colour there is no such fault (the frame's top is then uncovered).
        let Err(e) = piece(0.0) else {
            panic!("half a frame merged");
        };
        assert!(!e.contains("not a colour"), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }

    /// Pieces whose provenance differs by a line one of them lacks name that line.
    #[test]
    fn a_line_one_piece_lacks_is_named() {
        let dir = std::env::temp_dir().join(format!("traco-merge-extra-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let piece = |name: &str, y0: u32, extra: &str| {
            let film = Film::new(2, 1);
            let crop = crate::geometry::Crop {
                x0: 0,
                y0,
                x1: 2,
                y1: y0 + 1,
            };
            let framing = Framing {
                frame: (2, 2),
                crop,
                provenance: Some(format!("scene: test\n{extra}piece: {crop}")),
            };
            let path = dir.join(name);
            film.write_framed(&path, &framing).unwrap();
            read_piece(&path).unwrap()
        };
        let (a, b) = (piece("a.exr", 0, ""), piece("b.exr", 1, "note: more\n"));
        let Err(e) = super::merge(&[a, b]) else {
            panic!("pieces of different renders merged");
        };
        assert!(e.contains("`(no note line)` against `note: more`"), "{e}");
        // Negative control: with the same lines they merge.
        let (a, b) = (
            piece("a.exr", 0, "note: more\n"),
            piece("b.exr", 1, "note: more\n"),
        );
        assert!(super::merge(&[a, b]).is_ok());
        std::fs::remove_dir_all(&dir).ok();
    }

    fn pair(x: &str, y: &str) -> (String, String) {
        (x.to_string(), y.to_string())
    }

    #[test]
    fn the_fields_that_differ_are_named_not_the_whole_line() {
        let a = "settings: S { width: 32, background: DVec3(0.1, 0.2, 0.3), samples: 1 }";
        let b = "settings: S { width: 32, background: DVec3(0.1, 0.2, 0.3), samples: 4 }";
        assert_eq!(fields_that_differ(a, b), pair("samples: 1", "samples: 4"));
        let c = "settings: S { width: 32, background: DVec3(0.1, 0.5, 0.3), samples: 1 }";
        assert_eq!(
            fields_that_differ(a, c),
            pair("background: [0.1, 0.2, 0.3]", "background: [0.1, 0.5, 0.3]")
        );
        // In the scene format's words, not Rust's.
        let g = "settings: S { width: 32, sampler: Grid, seed: 0 }";
        let u = "settings: S { width: 32, sampler: Uniform, seed: 5 }";
        assert_eq!(
            fields_that_differ(g, u),
            pair("sampler: grid, seed: 0", "sampler: uniform, seed: 5")
        );
        let d = "settings: S { width: 64, background: DVec3(0.1, 0.2, 0.3), samples: 1 }";
        assert_eq!(fields_that_differ(a, d), pair("width: 32", "width: 64"));
        // Every field that differs, in order.
        let e = "settings: S { width: 64, background: DVec3(0.1, 0.2, 0.3), samples: 4 }";
        assert_eq!(
            fields_that_differ(a, e),
            pair("width: 32, samples: 1", "width: 64, samples: 4")
        );
        // Lines without fields, or of other shapes, are given whole.
        assert_eq!(
            fields_that_differ("renderer: cpu", "renderer: gpu"),
            pair("renderer: cpu", "renderer: gpu")
        );
        let (h, w) = (
            "renderer: gpu llvmpipe (LLVM 15.0.6, 256 bits) (Mesa 25.0.7), meshes by ray queries",
            "renderer: gpu llvmpipe (LLVM 15.0.6, 256 bits) (Mesa 25.0.7), meshes by the kernel's walks",
        );
        assert_eq!(fields_that_differ(h, w), pair(h, w));
    }
}
