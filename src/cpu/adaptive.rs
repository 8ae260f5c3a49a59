//! The adaptive sampler (`sampler = "adaptive"`): four stratified samples in every pixel, then
//! more in levels (16, 64, … up to the k×k strata, `sampler::levels`). A pixel goes to the
//! second level where its samples, or its mean and a neighbour's, differ by more than
//! `adaptive_threshold` after sRGB encoding; to each later one where the last level moved its
//! mean by more than that. Deterministic: every decision depends only on samples already traced.
//! The GPU path runs the same sampler in passes of the kernel around the same decisions
//! (`gpu/adaptive.rs`, which reads `Base`, `refine` and `further` from here).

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

/// A pixel after the first pass: the sum of its four samples and the range of their encoded
/// values per channel.
#[derive(Clone, Copy)]
pub struct Base {
    sum: DVec3,
    lo: [f32; 3],
    hi: [f32; 3],
}

impl Base {
    /// Of the four base samples' colours, in order.
    pub fn of(colors: [DVec3; 4], exposure: f64) -> Base {
        let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
        let mut sum = DVec3::ZERO;
        for c in colors {
            sum += c;
            let e = encoded(c, exposure);
            for i in 0..3 {
                lo[i] = lo[i].min(e[i]);
                hi[i] = hi[i].max(e[i]);
            }
        }
        Base { sum, lo, hi }
    }
}

/// As the image will show it: after the exposure, sRGB-encoded.
fn encoded(c: DVec3, exposure: f64) -> [f32; 3] {
    (c * exposure).as_vec3().to_array().map(linear_to_srgb)
}

fn differ(a: [f32; 3], b: [f32; 3], threshold: f32) -> bool {
    (0..3).any(|i| (a[i] - b[i]).abs() > threshold)
}

/// Which pixels get the rest of their strata: those whose own samples disagree, and both
/// pixels of every horizontally or vertically adjacent pair whose means disagree.
pub fn refine(base: &[Base], w: usize, threshold: f32, exposure: f64) -> Vec<bool> {
    // Encoded once: each mean is compared with up to four neighbours.
    let means: Vec<[f32; 3]> = base
        .iter()
        .map(|b| encoded(b.sum / 4.0, exposure))
        .collect();
    let mut flags: Vec<bool> = base.iter().map(|b| differ(b.lo, b.hi, threshold)).collect();
    for p in 0..base.len() {
        for q in [p + 1, p + w] {
            let same_row = q != p + 1 || q % w != 0;
            if q < base.len() && same_row && differ(means[p], means[q], threshold) {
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
/// of the most samples. The first pass also covers a one-pixel halo around the crop, so that
/// every decision sees the same neighbours as in the whole image.
pub fn render(scene: &Scene, crop: &Crop, progress: Progress) -> (Film, RayCounts) {
    let (w, h) = (scene.render.width, scene.render.height);
    let frame = scene.camera.frame(w, h);
    let sampler = SamplerSettings::of(&scene.render);
    let levels = levels(sampler.grid_side);
    let all = sampler.grid_side.pow(2);
    let trace = |index: u32, x: u32, y: u32, s: u32, ws: &mut Workspace, counts: &mut RayCounts| {
        counts.camera += 1;
        let ray = camera_ray(&frame, x, y, sample_offset(index, s, &sampler));
        trace_ray(scene, ray, ws, counts)
    };
    let empty = Base::of([DVec3::ZERO; 4], 1.0);
    let halo = crop.grown(1, w, h);
    let mut base = vec![empty; halo.pixels() as usize];
    let mut counts = for_each_row(scene, &halo, &mut base, |ws, y, row, counts| {
        for (x, out) in (halo.x0..).zip(row.iter_mut()) {
            let index = y * w + x;
            let colors: [DVec3; 4] = std::array::from_fn(|n| {
                let s = adaptive_stratum(index, n as u32, &sampler);
                trace(index, x, y, s, ws, counts)
            });
            *out = Base::of(colors, scene.render.exposure);
        }
        if (crop.y0..crop.y1).contains(&y) {
            progress(Done::row(crop, y, 4));
        }
    });
    let threshold = scene.render.adaptive_threshold as f32;
    let flags = refine(
        &base,
        halo.width() as usize,
        threshold,
        scene.render.exposure,
    );
    let at = |x: u32, y: u32| ((y - halo.y0) * halo.width() + (x - halo.x0)) as usize;
    let mut film = Film::new(crop.width(), crop.height());
    let refined = for_each_row(scene, crop, &mut film.pixels, |ws, y, row, counts| {
        for (x, out) in (crop.x0..).zip(row.iter_mut()) {
            let index = y * w + x;
            let b = &base[at(x, y)];
            let (mut sum, mut n) = (b.sum, 4u32);
            let mut go = flags[at(x, y)];
            for &next in &levels[1..] {
                if !go {
                    break;
                }
                let before = sum / n as f64;
                for s in level_strata(index, n.isqrt(), &sampler) {
                    sum += trace(index, x, y, s, ws, counts);
                }
                n = next;
                // After the last level there is nothing to decide.
                go = n < all && further(before, sum / n as f64, threshold, scene.render.exposure);
            }
            let value = sum / n as f64;
            *out = value.as_vec3().to_array();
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
        let flat = Base {
            sum: DVec3::splat(2.0),
            lo: [0.73; 3],
            hi: [0.73; 3],
        };
        let bright = Base {
            sum: DVec3::splat(4.0),
            ..flat
        };
        // A 3×2 image: one bright pixel at (2, 0).
        let base = [flat, flat, bright, flat, flat, flat];
        let flags = refine(&base, 3, 0.02, 1.0);
        assert_eq!(flags, [false, true, true, false, false, true]);
        // The end of a row is not the start of the next one's neighbour.
        let base = [flat, flat, flat, bright, flat, flat];
        assert_eq!(
            refine(&base, 3, 0.02, 1.0),
            [true, false, false, true, true, false]
        );
    }
}
