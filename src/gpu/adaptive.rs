//! The adaptive sampler on the GPU: the CPU path's sampler (`cpu/adaptive.rs`) in two passes of
//! the kernel with the host's decision between them. The first pass traces the four base
//! samples of every pixel of the crop and a one-pixel halo, keeping each sample's colour; the
//! host decides which pixels to refine by the CPU path's own rule (`cpu::adaptive::refine`);
//! the second pass continues those pixels' sums with the rest of their strata, in the same
//! order as the CPU path.

use super::readback::read_back_range;
use super::tiles::{put_tile, region, Batches, TileOutput};
use crate::cpu::adaptive::{refine, Base};
use crate::film::Film;
use anyhow::Result;
use glam::DVec3;

/// Both passes, tile by tile: the halo's tiles (counter slots after the crop's), then the crop's.
pub fn render(mut batches: Batches) -> Result<TileOutput> {
    let (gpu, scene, plan) = (batches.gpu, batches.scene, batches.plan);
    let crop = plan.crop;
    let halo = plan.halo;
    let all = plan.samples;
    let exposure = plan.exposure;
    // Each halo pixel's four colours, in its row-major place in the halo.
    let mut colors = vec![[[0f32; 3]; 4]; halo.pixels() as usize];
    // Pixel p of a tile, as its index in the halo.
    let at = |tile: &super::plan::Tile, p: u32| {
        let (x, y) = (
            tile.origin[0] + p % tile.size[0],
            tile.origin[1] + p / tile.size[0],
        );
        ((y - halo.y0) * halo.width() + (x - halo.x0)) as usize
    };
    for (i, tile) in plan.halo_tiles.iter().enumerate() {
        let slot = plan.tiles.len() + i;
        let shown = region(tile).intersection(&crop);
        batches.tile(slot, tile, 0..4, None, tile.pixels(), shown)?;
        let samples: Vec<[f32; 4]> = read_back_range(gpu, &scene.accum, 0, tile.pixels() * 4 * 16)?;
        for (p, four) in samples.chunks_exact(4).enumerate() {
            colors[at(tile, p as u32)] =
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
    let mut film = Film::new(crop.width(), crop.height());
    for (slot, tile) in plan.tiles.iter().enumerate() {
        // The accumulator seeded as the first pass would have left it: the four colours summed
        // in order, in f32, with the decision in w.
        let seed: Vec<[f32; 4]> = (0..tile.pixels() as u32)
            .map(|p| {
                let at = at(tile, p);
                let mut sum = [0f32; 3];
                for c in &colors[at] {
                    for i in 0..3 {
                        sum[i] += c[i];
                    }
                }
                let refined = flags[at] && all > 4;
                [sum[0], sum[1], sum[2], if refined { 1.0 } else { 0.0 }]
            })
            .collect();
        let refined = seed.iter().filter(|s| s[3] != 0.0).count() as u64;
        let sums = if refined > 0 {
            batches.tile(slot, tile, 4..all, Some(&seed), refined, Some(region(tile)))?;
            read_back_range(gpu, &scene.accum, 0, tile.pixels() * 16)?
        } else {
            batches.report(Some(region(tile)), all - 4);
            seed
        };
        let (inv_all, inv_base) = (1.0 / all as f32, 0.25f32);
        put_tile(&mut film, &crop, tile, &sums, |_, s| {
            let inv = if s[3] != 0.0 { inv_all } else { inv_base };
            [s[0] * inv, s[1] * inv, s[2] * inv]
        });
    }
    batches.finish(film)
}
