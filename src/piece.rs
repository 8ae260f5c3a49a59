//! Pieces of a frame for render farms: a crop of the full image, and the split of a frame into
//! N tiles of about equal cost. Every pixel of a piece keeps its coordinates in the full image,
//! so its samples, and its bits, are those of the whole render.

pub use crate::geometry::Crop;
use crate::scene::Scene;

/// `I/N`: the I-th (0-based) of N pieces.
pub fn parse_tile(text: &str) -> Result<(u32, u32), String> {
    let bad = || format!("--tile {text}: expected I/N with 0 <= I < N");
    let (i, n) = text.split_once('/').ok_or_else(bad)?;
    // A whole number beyond u32 is said to be one, not to break the rule it may well keep.
    let number = |t: &str| {
        t.trim().parse::<u32>().map_err(|e| match e.kind() {
            std::num::IntErrorKind::PosOverflow => {
                format!("--tile {text}: {} is beyond {}", t.trim(), u32::MAX)
            }
            _ => bad(),
        })
    };
    let (i, n) = (number(i)?, number(n)?);
    if i >= n {
        return Err(bad());
    }
    Ok((i, n))
}

/// The rows of the coarse estimate per coarse row: the cost of each full row is read from a
/// render at 1/8 of the resolution.
const COARSE: u32 = 8;

/// The `n` bands of whole rows covering the image that `--tile I/N` takes one of (see `split`).
pub fn bands(scene: &Scene, n: u32) -> Result<Vec<Crop>, String> {
    split(&row_weights(scene, None), scene.render.width, n)
}

/// Whether an image of `h` rows has `n` bands of whole rows, told before any row is weighed.
pub fn bands_fit(n: u32, h: u32) -> Result<(), String> {
    match n == 0 || n > h {
        true => Err(format!(
            "{n} pieces of an image of {h} rows (bands of whole rows: at most {h})"
        )),
        false => Ok(()),
    }
}

/// `n` bands of whole rows of an image `width` wide whose rows cost `row_cost` (one entry per
/// row, `row_weights`), cut where the cost of the rows above reaches k/n of the whole:
/// deterministic, so every task of a farm computes the same split.
pub fn split(row_cost: &[f64], width: u32, n: u32) -> Result<Vec<Crop>, String> {
    let (w, h) = (width, row_cost.len() as u32);
    bands_fit(n, h)?;
    let total: f64 = row_cost.iter().sum();
    // Cut before row y when the rows above reach the next band's share of the cost, or when
    // every row left must start a band of its own.
    let mut cuts = vec![0u32];
    let mut above = 0.0;
    for (y, cost) in (0u32..).zip(row_cost) {
        let next = cuts.len() as u32;
        let share = next as f64 * total / n as f64;
        if next < n && y > cuts[cuts.len() - 1] && (above >= share || h - y == n - next) {
            cuts.push(y);
        }
        above += cost;
    }
    cuts.push(h);
    Ok(cuts
        .windows(2)
        .map(|b| Crop {
            x0: 0,
            y0: b[0],
            x1: w,
            y1: b[1],
        })
        .collect())
}

/// What one sample of one pixel costs in each row of the image, in the units of
/// `cpu::cost::row_costs`: read from a render at 1/8 of the resolution and one sample, so the
/// same on every machine. For splitting a frame into pieces of equal cost, and for progress
/// that weighs each finished row by what it cost. Within `crop` only, where given (a crop's
/// progress needs no other pixel: a 1×1 crop of a 16384² frame took 3 s of coarse pass over the
/// whole frame); its rows outside weigh 0.
pub fn row_weights(scene: &Scene, crop: Option<Crop>) -> Vec<f64> {
    let (w, h) = (scene.render.width, scene.render.height);
    let (cw, ch) = (w.div_ceil(COARSE), h.div_ceil(COARSE));
    let c = crop.unwrap_or(Crop::whole(w, h));
    let coarse = Crop {
        x0: c.x0 / COARSE,
        y0: c.y0 / COARSE,
        x1: c.x1.div_ceil(COARSE),
        y1: c.y1.div_ceil(COARSE),
    };
    let costs = crate::cpu::cost::row_costs(scene, cw, ch, coarse);
    (0..h)
        .map(|y| match (c.y0..c.y1).contains(&y) {
            true => costs[(y / COARSE - coarse.y0) as usize] as f64 / coarse.width() as f64,
            false => 0.0,
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crops_parse_and_refuse_what_is_outside_or_empty() {
        assert_eq!(
            Crop::parse("1,2,30,40", 64, 48),
            Ok(Crop {
                x0: 1,
                y0: 2,
                x1: 30,
                y1: 40
            })
        );
        for bad in [
            "1,2,3",
            "a,b,c,d",
            "5,0,5,10",
            "0,0,65,10",
            "0,0,10,49",
            "1,2,3,4,5",
        ] {
            assert!(Crop::parse(bad, 64, 48).is_err(), "{bad}");
        }
        // Text of the wrong shape is said so; whole numbers out of range, however far, are
        // bounds out of range.
        for (text, said) in [
            ("1,2,3", "expected X0,Y0,X1,Y1"),
            ("1,2,x,4", "expected X0,Y0,X1,Y1"),
            ("1,2,-,4", "expected X0,Y0,X1,Y1"),
            ("0,0,99999999999,9", "needs X0 < X1 <= 64"),
            ("-1,0,10,10", "needs X0 < X1 <= 64"),
            ("0,0,65,10", "needs X0 < X1 <= 64"),
            (
                "0,0,999999999999999999999999999999999999999999,4",
                "needs X0 < X1 <= 64",
            ),
        ] {
            let e = Crop::parse(text, 64, 48).unwrap_err();
            assert!(e.starts_with(&format!("--crop {text}: {said}")), "{e}");
        }
        // A sign is part of a whole number: +1 and -0 are bounds in range.
        assert_eq!(
            Crop::parse("+1,-0,30,40", 64, 48),
            Ok(Crop {
                x0: 1,
                y0: 0,
                x1: 30,
                y1: 40
            })
        );
        assert_eq!(parse_tile("3/8"), Ok((3, 8)));
        for bad in ["8/8", "1", "a/2", "-1/2"] {
            assert!(parse_tile(bad).is_err(), "{bad}");
        }
        // A number beyond u32 is said to be one (the rule 0 <= I < N is kept there).
        assert_eq!(
            parse_tile("0/99999999999"),
            Err("--tile 0/99999999999: 99999999999 is beyond 4294967295".to_string())
        );
        assert_eq!(
            parse_tile("9/8"),
            Err("--tile 9/8: expected I/N with 0 <= I < N".to_string())
        );
    }

    #[test]
    fn the_bands_cover_every_row_once_and_balance_the_rays() {
        let mut scene =
            crate::scene::load_file(std::path::Path::new("scenes/showcase.toml")).unwrap();
        scene.render.width = 320;
        scene.render.height = 180;
        for n in [1, 2, 3, 8, 180] {
            let bands = bands(&scene, n).unwrap();
            assert_eq!(bands.len(), n as usize);
            assert_eq!(bands[0].y0, 0);
            assert_eq!(bands.last().unwrap().y1, 180);
            for pair in bands.windows(2) {
                assert_eq!(pair[0].y1, pair[1].y0);
                assert!(pair[0].height() >= 1);
            }
        }
        assert!(bands(&scene, 181).is_err() && bands(&scene, 0).is_err());
        // The showcase's sky is cheap: equal-cost bands are not equal-height bands.
        let four = bands(&scene, 4).unwrap();
        assert!(four.iter().any(|b| b.height() != 45), "{four:?}");
    }

    #[test]
    fn a_crops_row_weights_are_its_own_pixels_costs() {
        let mut scene =
            crate::scene::load_file(std::path::Path::new("scenes/showcase.toml")).unwrap();
        scene.render.width = 320;
        scene.render.height = 180;
        let whole = row_weights(&scene, None);
        // Whole rows, from one coarse row to another: the whole frame's weights there.
        let rows = Crop::parse("0,40,320,120", 320, 180).unwrap();
        let within = row_weights(&scene, Some(rows));
        assert_eq!(within.len(), 180);
        for y in 0..180 {
            let expected = if (40..120).contains(&y) {
                whole[y]
            } else {
                0.0
            };
            assert_eq!(within[y], expected, "row {y}");
        }
        // The same rows' left and right halves: each weighs its own columns, so one differs
        // from the whole row and their mean is the whole row's.
        let left = row_weights(&scene, Some(Crop::parse("0,40,160,120", 320, 180).unwrap()));
        let right = row_weights(
            &scene,
            Some(Crop::parse("160,40,320,120", 320, 180).unwrap()),
        );
        assert!((40..120).any(|y| left[y] != whole[y]));
        for y in 40..120 {
            let mean = (left[y] + right[y]) / 2.0;
            assert!((mean - whole[y]).abs() <= 1e-12 * whole[y], "row {y}");
        }
        // Crops off the coarse grid: the last row and column (of a partial coarse row: 180 is
        // not a multiple of 8), one pixel, one row. Each row inside weighs something.
        for text in ["317,179,320,180", "5,3,6,4", "0,179,320,180", "1,7,9,9"] {
            let c = Crop::parse(text, 320, 180).unwrap();
            let w = row_weights(&scene, Some(c));
            assert_eq!(w.len(), 180, "{text}");
            for (y, &weight) in (0u32..).zip(&w) {
                assert_eq!(weight > 0.0, (c.y0..c.y1).contains(&y), "{text}: row {y}");
            }
        }
    }
}
