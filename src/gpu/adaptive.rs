//! The adaptive sampler on the GPU: the CPU path's sampler (`cpu/adaptive.rs`) in passes of the
//! kernel with the host's decisions between them. The first pass traces the four base samples
//! of every pixel of the crop and a one-pixel halo, keeping each sample's colour; the host
//! decides which pixels to refine by the CPU path's own rule (`cpu::adaptive::refine`); each
//! later pass continues the chosen pixels' sums with the next level's strata, in the same order
//! as the CPU path, and the host decides again (`cpu::adaptive::further`).

use super::interface::TILE;
use super::plan::Tile;
use super::readback::read_back_range;
use super::tiles::{region, Batches, TileOutput};
use crate::cpu::adaptive::{further, refine, Base};
use crate::film::Film;
use anyhow::Result;
use glam::DVec3;

/// The first pass tile by tile over the halo's tiles (counter slots after the crop's), then each
/// later level's pass over the crop's pixels that go on.
pub fn render(mut batches: Batches) -> Result<TileOutput> {
    let (gpu, scene, plan) = (batches.gpu, batches.scene, batches.plan);
    let crop = plan.crop;
    let halo = plan.halo;
    let exposure = plan.exposure;
    let all = plan.samples;
    // Each halo pixel's four colours, in its row-major place in the halo.
    let mut colors = vec![[[0f32; 3]; 4]; halo.pixels() as usize];
    // Pixel p, row-major in a region of `width` from `origin`, as its index in the halo.
    let in_halo = |origin: [u32; 2], width: u32, p: u32| {
        let (x, y) = (origin[0] + p % width, origin[1] + p / width);
        ((y - halo.y0) * halo.width() + (x - halo.x0)) as usize
    };
    for (i, tile) in plan.halo_tiles.iter().enumerate() {
        let slot = plan.tiles.len() + i;
        let shown = region(tile).intersection(&crop);
        batches.tile(slot, tile, 0..4, None, shown)?;
        let samples: Vec<[f32; 4]> = read_back_range(gpu, &scene.accum, 0, tile.pixels() * 4 * 16)?;
        for (p, four) in samples.chunks_exact(4).enumerate() {
            colors[in_halo(tile.origin, tile.size[0], p as u32)] =
                std::array::from_fn(|n| [four[n][0], four[n][1], four[n][2]]);
        }
    }
    let base: Vec<Base> = colors
        .iter()
        .map(|c| Base::of(c.map(|c| DVec3::from_array(c.map(f64::from))), exposure))
        .collect();
    let flags = refine(
        &base,
        halo.width() as usize,
        plan.adaptive_threshold,
        exposure,
    );
    // Each crop pixel's sum as the first pass would have left it (the four colours summed in
    // order, in f32), and its samples so far.
    let in_crop = |p: u32| in_halo([crop.x0, crop.y0], crop.width(), p);
    let mut sums: Vec<[f32; 4]> = (0..crop.pixels() as u32)
        .map(|p| {
            let mut sum = [0f32; 4];
            for c in &colors[in_crop(p)] {
                for i in 0..3 {
                    sum[i] += c[i];
                }
            }
            sum
        })
        .collect();
    let mut counts = vec![4u32; sums.len()];
    // The crop pixels that go on, in Z-order: neighbouring entries share a SIMD group, and
    // pixels near each other take like paths (row-major order cost the instancing scene's
    // refining passes a quarter more). Each entry carries its index, so the order changes no bit.
    let mut go: Vec<u32> = (0..crop.pixels() as u32)
        .filter(|&p| flags[in_crop(p)])
        .collect();
    go.sort_by_key(|&p| z_order(p % crop.width(), p / crop.width()));
    // Later passes run over the whole crop at once, in chunks of a tile's pixels: few pixels go
    // on, and a dispatch per tile would leave most of the device idle.
    let whole = Tile {
        origin: [crop.x0, crop.y0],
        size: [crop.width(), crop.height()],
    };
    let mean = |s: &[f32; 4], n: u32| DVec3::new(s[0] as f64, s[1] as f64, s[2] as f64) / n as f64;
    for (pass, level) in plan.levels.windows(2).enumerate() {
        let (n, next) = (level[0], level[1]);
        let mut still = Vec::new();
        for (chunk, pixels) in go.chunks(TILE as usize * TILE as usize).enumerate() {
            // Each entry a pixel's sum so far and, in w, its index's bits (`Batches::tile`).
            let mut entries: Vec<[f32; 4]> = pixels
                .iter()
                .map(|&p| {
                    let s = sums[p as usize];
                    [s[0], s[1], s[2], f32::from_bits(p)]
                })
                .collect();
            let slot = plan.refine_slot(pass + 1, chunk);
            batches.tile(slot, &whole, n..next, Some(&mut entries), None)?;
            for (&p, a) in pixels.iter().zip(&entries) {
                let p = p as usize;
                let before = mean(&sums[p], n);
                sums[p] = *a;
                counts[p] = next;
                // After the last level there is nothing to decide.
                if next < all && further(before, mean(a, next), plan.adaptive_threshold, exposure) {
                    still.push(p as u32);
                }
            }
        }
        batches.report(Some(crop), next - n);
        go = still;
    }
    let mut film = Film::new(crop.width(), crop.height());
    for ((out, s), n) in film.pixels.iter_mut().zip(&sums).zip(&counts) {
        let inv = 1.0 / *n as f32;
        *out = [s[0] * inv, s[1] * inv, s[2] * inv];
    }
    batches.finish(film)
}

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
    use super::z_order;

    #[test]
    fn z_order_visits_each_two_by_two_square_in_turn() {
        let mut cells: Vec<(u32, u32)> = (0..4).flat_map(|y| (0..4).map(move |x| (x, y))).collect();
        cells.sort_by_key(|&(x, y)| z_order(x, y));
        assert_eq!(&cells[..4], &[(0, 0), (1, 0), (0, 1), (1, 1)]);
        assert_eq!(&cells[4..8], &[(2, 0), (3, 0), (2, 1), (3, 1)]);
        assert_eq!(cells[15], (3, 3));
        assert_eq!(z_order(u32::MAX, 0), 0x5555_5555_5555_5555);
    }
}
