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

/// The adaptive sampler's base stratum in quadrant `q` of the k×k pattern (k even), picked by
/// hash: the four are a 2×2 stratification whose jitter covers each quadrant uniformly.
pub fn base_sample(pixel: u32, seed: u32, k: u32, q: u32) -> u32 {
    let half = k / 2;
    let r = random_u32(pixel, q, seed, 2);
    let (i, j) = (r % half, r / half % half);
    (q / 2 * half + j) * k + q % 2 * half + i
}

/// The stratum of the adaptive sampler's `n`-th sample of a pixel: the four base strata first,
/// then the others in ascending order.
pub fn adaptive_stratum(pixel: u32, n: u32, settings: &SamplerSettings) -> u32 {
    let (k, seed) = (settings.grid_side, settings.seed);
    if n < 4 {
        return base_sample(pixel, seed, k, n);
    }
    let mut b: [u32; 4] = std::array::from_fn(|q| base_sample(pixel, seed, k, q as u32));
    // Sorted, so that each base stratum at or below the running index pushes it one further.
    b.sort_unstable();
    let mut s = n - 4;
    for q in b {
        if q <= s {
            s += 1;
        }
    }
    s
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

    #[test]
    fn the_adaptive_order_is_the_base_strata_then_every_other_once_ascending() {
        for k in [2, 4, 8] {
            let s = SamplerSettings {
                kind: SamplerKind::Adaptive,
                seed: 5,
                grid_side: k,
            };
            for pixel in 0..50 {
                let order: Vec<u32> = (0..k * k).map(|n| adaptive_stratum(pixel, n, &s)).collect();
                let mut sorted = order.clone();
                sorted.sort_unstable();
                assert_eq!(sorted, (0..k * k).collect::<Vec<_>>(), "a permutation");
                assert!(
                    order[4..].windows(2).all(|w| w[0] < w[1]),
                    "ascending after the base"
                );
                // One base stratum in each quadrant.
                let half = k / 2;
                let mut quadrants: Vec<u32> = order[..4]
                    .iter()
                    .map(|&t| (t / k / half) * 2 + t % k / half)
                    .collect();
                quadrants.sort_unstable();
                assert_eq!(quadrants, [0, 1, 2, 3]);
            }
        }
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
