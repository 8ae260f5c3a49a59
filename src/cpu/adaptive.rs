//! The adaptive sampler (`sampler = "adaptive"`): one sample in every pixel, then more in levels
//! (4, 16, 64, … up to the k×k strata, `sampler::levels`). A pixel goes to four samples where
//! its sample and a neighbour's differ by more than an eighth of `adaptive_threshold` after
//! sRGB encoding; to the third level where its four samples, or its mean and a neighbour's,
//! differ by more than the threshold; to each later one where the last level moved its mean by
//! more than that. Deterministic: every decision depends only on samples already traced.
//! The GPU path runs the same sampler in passes of the kernel around the same decisions
//! (`gpu/adaptive.rs`, which reads `Base`, `refine`, `further` and `FIRST_SHARE` from here).

use super::camera::camera_ray;
use super::rows::for_each_row;
use super::sampler::{adaptive_stratum, level_strata, levels, sample_offset, SamplerSettings};
use super::trace::{trace_ray, Workspace};
use crate::film::{linear_to_srgb, Film};
use crate::geometry::Crop;
use crate::geometry::RayCounts;
use crate::options::{Done, Progress};
use crate::scene::Scene;
use glam::DVec3;

/// The share of the threshold that two neighbours' single samples may differ by before both go
/// on to four: a lone sample stands for its whole pixel, so the first decision is the finest.
/// Measured on the showcase and the instancing scene (docs/BENCHMARKS.md, "Adaptive sampling").
pub const FIRST_SHARE: f32 = 1.0 / 8.0;

/// A pixel's samples so far: their sum and number, the range of their encoded values per
/// channel, and their mean encoded (each is compared with up to four neighbours).
#[derive(Clone, Copy)]
pub struct Base {
    sum: DVec3,
    n: u32,
    lo: [f32; 3],
    hi: [f32; 3],
    mean: [f32; 3],
}

impl Base {
    /// Of the samples' colours, in order.
    pub fn of(colors: &[DVec3], exposure: f64) -> Base {
        let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
        let mut sum = DVec3::ZERO;
        for &c in colors {
            sum += c;
            let e = encoded(c, exposure);
            for i in 0..3 {
                lo[i] = lo[i].min(e[i]);
                hi[i] = hi[i].max(e[i]);
            }
        }
        let n = colors.len() as u32;
        // One sample is its own mean: its encoding is the range's, to the bit.
        let mean = if n == 1 {
            lo
        } else {
            encoded(sum / n as f64, exposure)
        };
        Base {
            sum,
            n,
            lo,
            hi,
            mean,
        }
    }

    /// Whether the pixel has more than one sample.
    pub fn went_on(&self) -> bool {
        self.n > 1
    }
}

/// As the image will show it: after the exposure, sRGB-encoded.
fn encoded(c: DVec3, exposure: f64) -> [f32; 3] {
    (c * exposure).as_vec3().to_array().map(linear_to_srgb)
}

fn differ(a: [f32; 3], b: [f32; 3], threshold: f32) -> bool {
    (0..3).any(|i| (a[i] - b[i]).abs() > threshold)
}

/// Which pixels go on: those whose own samples disagree, and both pixels of every horizontally
/// or vertically adjacent pair whose means disagree.
pub fn refine(base: &[Base], w: usize, threshold: f32) -> Vec<bool> {
    let mut flags: Vec<bool> = base.iter().map(|b| differ(b.lo, b.hi, threshold)).collect();
    for p in 0..base.len() {
        for q in [p + 1, p + w] {
            let same_row = q != p + 1 || q % w != 0;
            if q < base.len() && same_row && differ(base[p].mean, base[q].mean, threshold) {
                flags[p] = true;
                flags[q] = true;
            }
        }
    }
    flags
}

/// Whether a refined pixel goes on to the next level: its mean moved by more than the threshold
/// (encoded) from the previous level's, which estimates the error that level's mean had.
pub fn further(before: DVec3, after: DVec3, threshold: f32, exposure: f64) -> bool {
    differ(
        encoded(before, exposure),
        encoded(after, exposure),
        threshold,
    )
}

/// Renders the pixels of `crop` with the adaptive sampler; `progress` is told each row's share
/// of the most samples. The first level covers a two-pixel halo around the crop and the second
/// a one-pixel one, so that every decision sees the same neighbours as in the whole image.
pub fn render(scene: &Scene, crop: &Crop, progress: Progress) -> (Film, RayCounts) {
    let (w, h) = (scene.render.width, scene.render.height);
    let frame = scene.camera.frame(w, h);
    let sampler = SamplerSettings::of(&scene.render);
    let levels = levels(sampler.grid_side);
    let all = sampler.grid_side.pow(2);
    let (threshold, exposure) = (
        scene.render.adaptive_threshold as f32,
        scene.render.exposure,
    );
    let trace = |index: u32, x: u32, y: u32, s: u32, ws: &mut Workspace, counts: &mut RayCounts| {
        counts.camera += 1;
        let ray = camera_ray(&frame, x, y, sample_offset(index, s, &sampler));
        trace_ray(scene, ray, ws, counts)
    };
    let empty = Base::of(&[DVec3::ZERO], 1.0);
    let halo = crop.grown(2, w, h);
    let mut first = vec![empty; halo.pixels() as usize];
    let mut counts = for_each_row(scene, &halo, &mut first, |ws, y, row, counts| {
        for (x, out) in (halo.x0..).zip(row.iter_mut()) {
            let index = y * w + x;
            let c = trace(
                index,
                x,
                y,
                adaptive_stratum(index, 0, &sampler),
                ws,
                counts,
            );
            *out = Base::of(&[c], exposure);
        }
        if (crop.y0..crop.y1).contains(&y) {
            progress(Done::row(crop, y, 1));
        }
    });
    let go = refine(&first, halo.width() as usize, threshold * FIRST_SHARE);
    let inner = crop.grown(1, w, h);
    let mut second = vec![empty; inner.pixels() as usize];
    let four = for_each_row(scene, &inner, &mut second, |ws, y, row, counts| {
        for (x, out) in (inner.x0..).zip(row.iter_mut()) {
            let (index, p) = (y * w + x, halo.index(x, y));
            *out = first[p];
            if go[p] {
                let mut colors = [first[p].sum; 4];
                for (c, s) in colors[1..].iter_mut().zip(level_strata(index, 1, &sampler)) {
                    *c = trace(index, x, y, s, ws, counts);
                }
                *out = Base::of(&colors, exposure);
            }
        }
        if (crop.y0..crop.y1).contains(&y) {
            progress(Done::row(crop, y, 3));
        }
    });
    counts.add(&four);
    let flags = refine(&second, inner.width() as usize, threshold);
    let mut film = Film::new(crop.width(), crop.height());
    let refined = for_each_row(scene, crop, &mut film.pixels, |ws, y, row, counts| {
        for (x, out) in (crop.x0..).zip(row.iter_mut()) {
            let index = y * w + x;
            let b = &second[inner.index(x, y)];
            let (mut sum, mut n) = (b.sum, b.n);
            // A pixel still at one sample went no further; at four, its neighbours decide.
            let mut go = b.went_on() && flags[inner.index(x, y)];
            for &next in &levels[2..] {
                if !go {
                    break;
                }
                let before = sum / n as f64;
                for s in level_strata(index, n.isqrt(), &sampler) {
                    sum += trace(index, x, y, s, ws, counts);
                }
                n = next;
                // After the last level there is nothing to decide.
                go = n < all && further(before, sum / n as f64, threshold, exposure);
            }
            *out = (sum / n as f64).as_vec3().to_array();
        }
        progress(Done::row(crop, y, all - 4));
    });
    counts.add(&refined);
    (film, counts)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pixels_that_disagree_with_a_neighbour_are_refined_and_flat_ones_are_not() {
        let flat = Base::of(&[DVec3::splat(0.5); 4], 1.0);
        let bright = Base::of(&[DVec3::splat(1.0); 4], 1.0);
        // A 3×2 image: one bright pixel at (2, 0).
        let base = [flat, flat, bright, flat, flat, flat];
        let flags = refine(&base, 3, 0.02);
        assert_eq!(flags, [false, true, true, false, false, true]);
        // The end of a row is not the start of the next one's neighbour.
        let base = [flat, flat, flat, bright, flat, flat];
        assert_eq!(
            refine(&base, 3, 0.02),
            [true, false, false, true, true, false]
        );
    }
}
