//! Pixel sample positions from a counter-based hash: the CPU port of `shaders/sampler.wgsl`.
//!
//! Positions are computed in f32 with operations WGSL has too, so both paths place every sample at
//! the same bits; the f64 tracer then starts from those exact values.

use crate::scene::{RenderSettings, SamplerKind};

/// Chris Wellons' lowbias32: a cheap integer hash with good avalanche.
pub fn hash_u32(mut x: u32) -> u32 {
    x ^= x >> 16;
    x = x.wrapping_mul(0x7feb_352d);
    x ^= x >> 15;
    x = x.wrapping_mul(0x846c_a68b);
    x ^= x >> 16;
    x
}

/// A random word for (pixel, sample, seed, dimension): no state, so any thread order gives the same.
pub fn random_u32(pixel: u32, sample: u32, seed: u32, dim: u32) -> u32 {
    hash_u32(hash_u32(hash_u32(hash_u32(seed) ^ pixel) ^ sample) ^ dim)
}

/// The top 24 bits as a float in [0, 1): exact in f32 and f64.
pub fn unit_f32(h: u32) -> f32 {
    (h >> 8) as f32 * (1.0 / 16_777_216.0)
}

/// Sample `sample` of pixel `pixel` (row-major index), as an offset in [0, 1)² from the pixel corner.
pub fn sample_offset(pixel: u32, sample: u32, settings: &SamplerSettings) -> [f32; 2] {
    let k = settings.grid_side;
    match settings.kind {
        SamplerKind::Uniform => [
            unit_f32(random_u32(pixel, sample, settings.seed, 0)),
            unit_f32(random_u32(pixel, sample, settings.seed, 1)),
        ],
        // The adaptive sampler picks which strata to trace; each is placed as stratified.
        SamplerKind::Stratified | SamplerKind::Adaptive => {
            let (i, j) = (sample % k, sample / k);
            let jitter = [
                unit_f32(random_u32(pixel, sample, settings.seed, 0)),
                unit_f32(random_u32(pixel, sample, settings.seed, 1)),
            ];
            [
                (i as f32 + jitter[0]) / k as f32,
                (j as f32 + jitter[1]) / k as f32,
            ]
        }
        SamplerKind::Grid => {
            let (i, j) = (sample % k, sample / k);
            [(i as f32 + 0.5) / k as f32, (j as f32 + 0.5) / k as f32]
        }
    }
}

/// The side after `m` of the adaptive sampler's levels on a k×k grid (k even): the levels are
/// 1, then each double that still divides k, then k (1, 4, 16, 64 samples for k = 8). A level
/// of side m traces one stratum in each of its m×m blocks of cells, keeping the previous level's.
pub fn next_side(m: u32, k: u32) -> u32 {
    if k.is_multiple_of(2 * m) {
        2 * m
    } else {
        k
    }
}

/// The samples a pixel has after each of the adaptive sampler's levels on a k×k grid: 1, 4, 16,
/// 64 for k = 8; 1, 4, 36 for k = 6.
pub fn levels(k: u32) -> Vec<u32> {
    let mut sides = vec![1];
    while let Some(&m) = sides.last().filter(|&&m| m < k) {
        sides.push(next_side(m, k));
    }
    sides.iter().map(|m| m * m).collect()
}

/// A cell picked by hash in block (bx, by) of level `level` (1 for the whole pixel), whose
/// blocks are b×b cells: a stratification whose jitter covers each block uniformly.
fn hashed_cell(pixel: u32, seed: u32, level: u32, side: u32, b: u32, block: [u32; 2]) -> [u32; 2] {
    let r = random_u32(pixel, block[1] * side + block[0], seed, 1 + level);
    [block[0] * b + r % b, block[1] * b + r / b % b]
}

/// The cell the adaptive sampler traces in block `block` of the level of side `side`: the
/// previous level's cell where it lies in this block, else one by hash.
fn chosen_cell(pixel: u32, seed: u32, k: u32, side: u32, block: [u32; 2]) -> [u32; 2] {
    let (mut m, mut level) = (1, 1);
    let mut cell = hashed_cell(pixel, seed, 1, 1, k, [0, 0]);
    while m < side {
        m = next_side(m, k);
        level += 1;
        let (b, ancestor) = (k / m, block.map(|c| c / (side / m)));
        if cell[0] / b != ancestor[0] || cell[1] / b != ancestor[1] {
            cell = hashed_cell(pixel, seed, level, m, b, ancestor);
        }
    }
    cell
}

/// The stratum of the adaptive sampler's `n`-th sample of a pixel: level by level, one stratum
/// of the whole grid first, then at each level the new blocks' strata, parent block by parent
/// block, so that the first side² samples are a stratification at every level's side.
pub fn adaptive_stratum(pixel: u32, n: u32, settings: &SamplerSettings) -> u32 {
    let (k, seed) = (settings.grid_side, settings.seed);
    if n == 0 {
        let [x, y] = chosen_cell(pixel, seed, k, 1, [0, 0]);
        return y * k + x;
    }
    let (mut prev, mut level) = (1, 1);
    loop {
        let side = next_side(prev, k);
        level += 1;
        if n < side * side {
            let (r, t) = (side / prev, n - prev * prev);
            let (parent, mut child) = (t / (r * r - 1), t % (r * r - 1));
            let parent = [parent % prev, parent / prev];
            // The child block that holds the parent's cell is skipped: it has its stratum.
            let b = k / side;
            let [x, y] = chosen_cell(pixel, seed, k, prev, parent);
            let own = (y / b - parent[1] * r) * r + (x / b - parent[0] * r);
            child += (child >= own) as u32;
            let block = [parent[0] * r + child % r, parent[1] * r + child / r];
            let [x, y] = hashed_cell(pixel, seed, level, side, b, block);
            return y * k + x;
        }
        prev = side;
    }
}

/// The strata of the adaptive sampler's samples `prev²..side²` of a pixel, `side` the level
/// after `prev` (`next_side`): `adaptive_stratum` of each in turn, with each parent block's
/// cell found once for all its children rather than once a sample (a tenth of a refining
/// pass's time on the CPU path).
pub fn level_strata(
    pixel: u32,
    prev: u32,
    settings: &SamplerSettings,
) -> impl Iterator<Item = u32> {
    let (k, seed) = (settings.grid_side, settings.seed);
    let side = next_side(prev, k);
    let (mut m, mut level) = (1, 1);
    while m < side {
        m = next_side(m, k);
        level += 1;
    }
    let (r, b) = (side / prev, k / side);
    (0..prev * prev).flat_map(move |p| {
        let parent = [p % prev, p / prev];
        let [x, y] = chosen_cell(pixel, seed, k, prev, parent);
        let own = (y / b - parent[1] * r) * r + (x / b - parent[0] * r);
        (0..r * r - 1).map(move |child| {
            let child = child + (child >= own) as u32;
            let block = [parent[0] * r + child % r, parent[1] * r + child / r];
            let [x, y] = hashed_cell(pixel, seed, level, side, b, block);
            y * k + x
        })
    })
}

/// What the sampler needs of the render settings.
#[derive(Debug, Clone, Copy)]
pub struct SamplerSettings {
    pub kind: SamplerKind,
    pub seed: u32,
    /// k of the k×k grid (1 for the uniform sampler).
    pub grid_side: u32,
}

impl SamplerSettings {
    pub fn of(render: &RenderSettings) -> Self {
        SamplerSettings {
            kind: render.sampler,
            seed: render.seed,
            grid_side: crate::scene::grid_side(render.samples).unwrap_or(1),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_grid_sample_is_the_pixel_centre() {
        let s = SamplerSettings {
            kind: SamplerKind::Grid,
            seed: 0,
            grid_side: 1,
        };
        assert_eq!(sample_offset(7, 0, &s), [0.5, 0.5]);
    }

    #[test]
    fn stratified_samples_stay_in_their_cells() {
        let s = SamplerSettings {
            kind: SamplerKind::Stratified,
            seed: 3,
            grid_side: 4,
        };
        for sample in 0..16 {
            let [u, v] = sample_offset(11, sample, &s);
            assert_eq!((u * 4.0) as u32, sample % 4);
            assert_eq!((v * 4.0) as u32, sample / 4);
        }
    }

    fn adaptive(k: u32, seed: u32) -> SamplerSettings {
        SamplerSettings {
            kind: SamplerKind::Adaptive,
            seed,
            grid_side: k,
        }
    }

    #[test]
    fn a_level_s_strata_are_the_adaptive_order_s() {
        for k in [2, 4, 6, 8, 12, 16] {
            let s = adaptive(k, 9);
            let sides: Vec<u32> = levels(k).iter().map(|&n| n.isqrt()).collect();
            for pixel in [0, 1, 77, 4_000_000] {
                for prev in &sides[..sides.len() - 1] {
                    let batch: Vec<u32> = level_strata(pixel, *prev, &s).collect();
                    let side = next_side(*prev, k);
                    let one_by_one: Vec<u32> = (prev * prev..side * side)
                        .map(|n| adaptive_stratum(pixel, n, &s))
                        .collect();
                    assert_eq!(
                        batch, one_by_one,
                        "k {k}, pixel {pixel}, level after {prev}"
                    );
                }
            }
        }
    }

    #[test]
    fn the_adaptive_order_is_a_permutation_stratified_at_every_level() {
        for k in [2, 4, 6, 8, 12, 16] {
            let s = adaptive(k, 5);
            for pixel in 0..50 {
                let order: Vec<u32> = (0..k * k).map(|n| adaptive_stratum(pixel, n, &s)).collect();
                let mut sorted = order.clone();
                sorted.sort_unstable();
                assert_eq!(
                    sorted,
                    (0..k * k).collect::<Vec<_>>(),
                    "k {k}: a permutation"
                );
                let mut side = 1;
                loop {
                    // The first side² samples: one in each block of side × side.
                    let b = k / side;
                    let mut blocks: Vec<u32> = order[..(side * side) as usize]
                        .iter()
                        .map(|&t| (t / k / b) * side + t % k / b)
                        .collect();
                    blocks.sort_unstable();
                    assert_eq!(
                        blocks,
                        (0..side * side).collect::<Vec<_>>(),
                        "k {k} side {side}"
                    );
                    if side == k {
                        break;
                    }
                    side = next_side(side, k);
                }
            }
        }
    }

    #[test]
    fn the_levels_double_while_they_divide_the_grid() {
        assert_eq!(levels(2), [1, 4]);
        assert_eq!(levels(8), [1, 4, 16, 64]);
        assert_eq!(levels(6), [1, 4, 36]);
        assert_eq!(levels(12), [1, 4, 16, 144]);
    }

    #[test]
    fn uniform_offsets_are_in_the_unit_square_and_depend_on_the_seed() {
        let a = SamplerSettings {
            kind: SamplerKind::Uniform,
            seed: 1,
            grid_side: 1,
        };
        let b = SamplerSettings { seed: 2, ..a };
        let mut differ = 0;
        for p in 0..1000 {
            let (x, y) = (sample_offset(p, 0, &a), sample_offset(p, 0, &b));
            assert!(x.iter().all(|c| (0.0..1.0).contains(c)));
            differ += (x != y) as u32;
        }
        assert!(differ > 990);
    }
}
