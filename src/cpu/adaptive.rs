//! The adaptive sampler (`sampler = "adaptive"`): four stratified samples in every pixel, then
//! the rest of its k×k strata only where samples disagree, within the pixel or with a
//! neighbour, by more than `adaptive_threshold` after sRGB encoding. Deterministic: the decision
//! depends only on the first pass, which depends only on the scene. CPU path only: the kernel
//! traces one sample range for every pixel of a dispatch.

use super::camera::camera_ray;
use super::rows::for_each_row;
use super::sampler::{random_u32, sample_offset, SamplerSettings};
use super::trace::{trace_ray, Workspace};
use crate::film::{linear_to_srgb, Film};
use crate::geometry::Crop;
use crate::geometry::RayCounts;
use crate::options::{Done, Progress};
use crate::scene::Scene;
use glam::DVec3;

/// The strata traced first: one in each quadrant of the k×k pattern (k even), picked by hash,
/// so that the four are a 2×2 stratification whose jitter covers each quadrant uniformly.
pub fn base_samples(pixel: u32, seed: u32, k: u32) -> [u32; 4] {
    let half = k / 2;
    std::array::from_fn(|q| {
        let (qx, qy) = (q as u32 % 2, q as u32 / 2);
        let r = random_u32(pixel, q as u32, seed, 2);
        let (i, j) = (r % half, r / half % half);
        (qy * half + j) * k + qx * half + i
    })
}

/// A pixel after the first pass: the sum of its four samples and the range of their encoded
/// values per channel.
#[derive(Clone, Copy)]
struct Base {
    sum: DVec3,
    lo: [f32; 3],
    hi: [f32; 3],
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
fn refine(base: &[Base], w: usize, threshold: f32, exposure: f64) -> Vec<bool> {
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
    let empty = Base {
        sum: DVec3::ZERO,
        lo: [0.0; 3],
        hi: [0.0; 3],
    };
    let halo = crop.grown(1, w, h);
    let mut base = vec![empty; halo.pixels() as usize];
    let mut counts = for_each_row(scene, &halo, &mut base, |ws, y, row, counts| {
        for (x, out) in (halo.x0..).zip(row.iter_mut()) {
            let index = y * w + x;
            let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
            let mut sum = DVec3::ZERO;
            for s in base_samples(index, sampler.seed, k) {
                let c = trace(index, x, y, s, ws, counts);
                sum += c;
                let e = encoded(c, scene.render.exposure);
                for i in 0..3 {
                    lo[i] = lo[i].min(e[i]);
                    hi[i] = hi[i].max(e[i]);
                }
            }
            *out = Base { sum, lo, hi };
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
                let first = base_samples(index, sampler.seed, k);
                let mut sum = b.sum;
                for s in (0..all).filter(|s| !first.contains(s)) {
                    sum += trace(index, x, y, s, ws, counts);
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
