//! Z-order (Morton order) of a region's pixels: the order in which the GPU path hands pixels to
//! one-invocation-per-sample passes, so that neighbouring entries, which share a SIMD group, lie
//! near each other in the image and take like paths. Each entry carries its pixel's place, so
//! the order changes no bit.

use crate::geometry::Crop;
use rayon::prelude::*;

/// The pixels of `region` (row-major places) for which `go` holds, in Z-order (row-major order
/// cost the instancing scene's refining passes a quarter more). Z-order is the order of
/// Z_BLOCK-sided blocks, each block's pixels in its own Z-order, so the blocks are sorted and
/// each is walked through one table.
pub fn z_ordered(region: &Crop, go: impl Fn(u32) -> bool + Sync) -> Vec<u32> {
    let (w, h) = (region.width(), region.height());
    let mut blocks: Vec<(u32, u32)> = (0..h.div_ceil(Z_BLOCK))
        .flat_map(|by| (0..w.div_ceil(Z_BLOCK)).map(move |bx| (bx, by)))
        .collect();
    blocks.sort_unstable_by_key(|&(bx, by)| z_order(bx, by));
    let mut within: Vec<(u32, u32)> = (0..Z_BLOCK)
        .flat_map(|y| (0..Z_BLOCK).map(move |x| (x, y)))
        .collect();
    within.sort_unstable_by_key(|&(x, y)| z_order(x, y));
    blocks
        .par_iter()
        .flat_map_iter(|&(bx, by)| {
            within.iter().filter_map(move |&(x, y)| {
                let (x, y) = (bx * Z_BLOCK + x, by * Z_BLOCK + y);
                (x < w && y < h).then_some(y * w + x)
            })
        })
        .filter(|&p| go(p))
        .collect()
}

/// The side of `z_ordered`'s blocks: a power of two, so that a block's Z-order is a run of the
/// whole region's.
const Z_BLOCK: u32 = 16;

/// The bits of `x` and `y` interleaved: the place of (x, y) along a Z-order curve.
fn z_order(x: u32, y: u32) -> u64 {
    let spread = |v: u32| {
        let mut v = v as u64;
        v = (v | (v << 16)) & 0x0000_ffff_0000_ffff;
        v = (v | (v << 8)) & 0x00ff_00ff_00ff_00ff;
        v = (v | (v << 4)) & 0x0f0f_0f0f_0f0f_0f0f;
        v = (v | (v << 2)) & 0x3333_3333_3333_3333;
        v = (v | (v << 1)) & 0x5555_5555_5555_5555;
        v
    };
    spread(x) | (spread(y) << 1)
}

#[cfg(test)]
mod tests {
    use super::{z_order, z_ordered};
    use crate::geometry::Crop;

    #[test]
    fn z_order_visits_each_two_by_two_square_in_turn() {
        let mut cells: Vec<(u32, u32)> = (0..4).flat_map(|y| (0..4).map(move |x| (x, y))).collect();
        cells.sort_by_key(|&(x, y)| z_order(x, y));
        assert_eq!(&cells[..4], &[(0, 0), (1, 0), (0, 1), (1, 1)]);
        assert_eq!(&cells[4..8], &[(2, 0), (3, 0), (2, 1), (3, 1)]);
        assert_eq!(cells[15], (3, 3));
        assert_eq!(z_order(u32::MAX, 0), 0x5555_5555_5555_5555);
    }

    #[test]
    fn z_ordered_gives_the_chosen_pixels_sorted_by_z_order() {
        // A region of partial blocks on both sides, and a choice with holes.
        let region = Crop {
            x0: 3,
            y0: 5,
            x1: 3 + 41,
            y1: 5 + 35,
        };
        let w = region.width();
        let go = |p: u32| !p.is_multiple_of(3) || p.is_multiple_of(7);
        let mut expected: Vec<u32> = (0..region.pixels() as u32).filter(|&p| go(p)).collect();
        expected.sort_by_key(|&p| z_order(p % w, p / w));
        assert_eq!(z_ordered(&region, go), expected);
        // Row-major order is not Z-order: the comparison can fail.
        let rows: Vec<u32> = (0..region.pixels() as u32).filter(|&p| go(p)).collect();
        assert_ne!(z_ordered(&region, go), rows);
    }
}
