//! The adaptive sampler (`sampler = "adaptive"`): four stratified samples in every pixel, then
//! the rest of its k×k strata only where samples disagree, within the pixel or with a
//! neighbour, by more than `adaptive_threshold` after sRGB encoding. Deterministic: the decision
//! depends only on the first pass, which depends only on the scene. The GPU path runs the same
//! sampler in two passes of the kernel around the same decision (`gpu/adaptive.rs`, which reads
//! `Base` and `refine` from here).

use super::camera::camera_ray;
use super::rows::for_each_row;
use super::sampler::{adaptive_stratum, base_sample, sample_offset, SamplerSettings};
use super::trace::{trace_ray, Workspace};
use crate::film::{linear_to_srgb, Film};
use crate::geometry::Crop;
use crate::geometry::RayCounts;
use crate::options::{Done, Progress};
use crate::scene::Scene;
use glam::DVec3;

/// The strata traced first: one in each quadrant of the k×k pattern (`sampler::base_sample`).
pub fn base_samples(pixel: u32, seed: u32, k: u32) -> [u32; 4] {
    std::array::from_fn(|q| base_sample(pixel, seed, k, q as u32))
}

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
    let mean = |b: &Base| encoded(b.sum / 4.0, exposure);
    let mut flags: Vec<bool> = base.iter().map(|b| differ(b.lo, b.hi, threshold)).collect();
    for p in 0..base.len() {
        for q in [p + 1, p + w] {
            let same_row = q != p + 1 || q % w != 0;
            if q < base.len() && same_row && differ(mean(&base[p]), mean(&base[q]), threshold) {
                flags[p] = true;
                flags[q] = true;
            }
        }
    }
    flags
}

/// Renders the pixels of `crop` with the adaptive sampler; `progress` is told each row's share
/// of the most samples. The first pass also covers a one-pixel halo around the crop, so that
/// every decision sees the same neighbours as in the whole image.
pub fn render(scene: &Scene, crop: &Crop, progress: Progress) -> (Film, RayCounts) {
    let (w, h) = (scene.render.width, scene.render.height);
    let frame = scene.camera.frame(w, h);
    let sampler = SamplerSettings::of(&scene.render);
    let k = sampler.grid_side;
    let all = k * k;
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
            let colors =
                base_samples(index, sampler.seed, k).map(|s| trace(index, x, y, s, ws, counts));
            *out = Base::of(colors, scene.render.exposure);
        }
        if (crop.y0..crop.y1).contains(&y) {
            progress(Done::row(crop, y, 4));
        }
    });
    let flags = refine(
        &base,
        halo.width() as usize,
        scene.render.adaptive_threshold as f32,
        scene.render.exposure,
    );
    let at = |x: u32, y: u32| ((y - halo.y0) * halo.width() + (x - halo.x0)) as usize;
    let mut film = Film::new(crop.width(), crop.height());
    let refined = for_each_row(scene, crop, &mut film.pixels, |ws, y, row, counts| {
        for (x, out) in (crop.x0..).zip(row.iter_mut()) {
            let index = y * w + x;
            let b = &base[at(x, y)];
            let value = if flags[at(x, y)] && all > 4 {
                let mut sum = b.sum;
                for n in 4..all {
                    sum += trace(
                        index,
                        x,
                        y,
                        adaptive_stratum(index, n, &sampler),
                        ws,
                        counts,
                    );
                }
                sum / all as f64
            } else {
                b.sum / 4.0
            };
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
    fn the_base_samples_are_one_stratum_in_each_quadrant() {
        for k in [2, 4, 8] {
            for pixel in 0..200 {
                let s = base_samples(pixel, 3, k);
                let quadrant = |s: u32| ((s % k) / (k / 2), (s / k) / (k / 2));
                assert_eq!(s.map(quadrant), [(0, 0), (1, 0), (0, 1), (1, 1)]);
            }
        }
    }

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
