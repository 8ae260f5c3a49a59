//! What a render costs, measured by the rays a few camera rays' trees hold: each row's cost, for
//! splitting a frame into pieces of about equal cost (`piece::bands`), and a probe of the whole
//! frame under a budget, for the warning of a render that cannot finish. CPU only.

use super::camera::camera_ray;
use super::rows::for_each_row;
use super::sampler::{sample_offset, SamplerSettings};
use super::trace::{trace_ray, trace_task, Workspace};
use crate::geometry::Crop;
use crate::geometry::RayCounts;
use crate::scene::{Probed, SamplerKind, Scene};
use rayon::prelude::*;

/// The probe's pixels: a grid of at most this many a side, spread evenly over the frame.
pub const PROBE_SIDE: u32 = 32;

/// The rays a probe may trace in all, about 0.1 s on two cores: enough for a thousand trees of
/// the shipped scenes' size many times over, and a bound where one tree has no end.
pub const PROBE_BUDGET: u64 = 1_000_000;

/// The cost of each row of a `width` × `height` render of `scene` at one sample per pixel, in
/// units of a camera ray that meets nothing: each shadow or secondary ray counts 8 (measured on
/// the showcase: docs/FARM.md).
pub fn row_costs(scene: &Scene, width: u32, height: u32) -> Vec<u64> {
    let mut coarse = scene.clone();
    coarse.render.width = width;
    coarse.render.height = height;
    coarse.render.samples = 1;
    coarse.render.sampler = SamplerKind::Uniform;
    let frame = coarse.camera.frame(width, height);
    let sampler = SamplerSettings::of(&coarse.render);
    let crop = Crop::whole(width, height);
    let mut rays = vec![0u64; crop.pixels() as usize];
    for_each_row(&coarse, &crop, &mut rays, |ws, y, row, _| {
        for (x, out) in (0u32..).zip(row.iter_mut()) {
            let mut counts = RayCounts::default();
            let ray = camera_ray(&frame, x, y, sample_offset(y * width + x, 0, &sampler));
            trace_ray(&coarse, ray, ws, &mut counts);
            // A camera ray that meets nothing is nearly free; one that meets a surface pays
            // for the hit and spawns the shadow and secondary rays, each a traversal of its own.
            *out = 1 + 8 * (counts.shadow + counts.secondary);
        }
    });
    rays.chunks_exact(width as usize)
        .map(|row| row.iter().sum())
        .collect()
}

/// Sample 0 of a grid of pixels spread over `scene`'s frame, each ray tree traced whole unless
/// the budget runs out first. Each grid row has its share of `budget` and stops when it is
/// spent, so that what the probe finds does not depend on the threads.
pub fn probe(scene: &Scene, budget: u64) -> Probed {
    let (w, h) = (scene.render.width, scene.render.height);
    let (side_x, side_y) = (w.min(PROBE_SIDE), h.min(PROBE_SIDE));
    let frame = scene.camera.frame(w, h);
    let sampler = SamplerSettings::of(&scene.render);
    let share = (budget / side_y as u64).max(1);
    let rows: Vec<Probed> = (0..side_y)
        .into_par_iter()
        .map_init(
            || Workspace::new(scene.render.max_depth),
            |ws, j| {
                let y = ((2 * j + 1) as u64 * h as u64 / (2 * side_y as u64)) as u32;
                let mut row = Probed {
                    pixels: side_x as u64,
                    budget: share,
                    samples: 0,
                    rays: 0,
                    complete: true,
                };
                for i in 0..side_x {
                    let x = ((2 * i + 1) as u64 * w as u64 / (2 * side_x as u64)) as u32;
                    let offset = sample_offset(y * w + x, 0, &sampler);
                    ws.start(camera_ray(&frame, x, y, offset));
                    let mut counts = RayCounts::default();
                    let mut rays = 1;
                    while let Some(task) = ws.tasks.pop() {
                        trace_task(scene, task, ws, &mut counts);
                        rays = 1 + counts.shadow + counts.secondary;
                        if row.rays + rays > share {
                            row.complete = false;
                            return row;
                        }
                    }
                    row.samples += 1;
                    row.rays += rays;
                }
                row
            },
        )
        .collect();
    rows.iter().fold(
        Probed {
            pixels: 0,
            budget: 0,
            samples: 0,
            rays: 0,
            complete: true,
        },
        |a, r| Probed {
            pixels: a.pixels + r.pixels,
            budget: a.budget + r.budget,
            samples: a.samples + r.samples,
            rays: a.rays + r.rays,
            complete: a.complete && r.complete,
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{load_file, WorstCase};
    use std::path::Path;

    fn on_threads(n: usize, scene: &Scene, budget: u64) -> Probed {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap();
        pool.install(|| probe(scene, budget))
    }

    #[test]
    fn the_probe_clears_an_adversarial_scene_and_stops_an_endless_one() {
        // Mirrors at depth 64 with energy-adding materials: hours by the worst case, a fraction
        // of a second rendered.
        let mirrors = load_file(Path::new("scenes/stress/mirrors.toml")).unwrap();
        let worst = WorstCase::of(&mirrors);
        assert!(worst.warning(2, None).is_some());
        let p = on_threads(2, &mirrors, PROBE_BUDGET);
        assert!(p.complete && p.pixels == 1024 && p.samples == 1024, "{p:?}");
        let per_sample = p.rays as f64 / p.samples as f64;
        assert!(per_sample > 2.0 && per_sample < 100.0, "{p:?}");
        assert_eq!(worst.warning(2, Some(&p)), None);
        // The same trees over a frame a million times larger are warned of.
        let mut huge = mirrors.clone();
        huge.render.samples = 1 << 20;
        let big = WorstCase::of(&huge).warning(2, Some(&p)).unwrap();
        assert!(big.contains("a probe of 1024 pixels traced"), "{big}");
        // Glass that splits every ray down to depth 64: the budget runs out, the same way on
        // one thread and on two.
        let mut deep = load_file(Path::new("scenes/stress/nested-glass.toml")).unwrap();
        deep.render.max_depth = 64;
        deep.render.min_weight = 0.0;
        let cut = on_threads(2, &deep, 100_000);
        assert!(!cut.complete && cut.samples < 1024, "{cut:?}");
        assert!(cut.rays <= 100_000, "{cut:?}");
        assert_eq!(on_threads(1, &deep, 100_000), cut);
        assert_eq!(on_threads(1, &mirrors, PROBE_BUDGET), p);
        let said = WorstCase::of(&deep).warning(2, Some(&cut)).unwrap();
        assert!(said.contains("ran out of its"), "{said}");
    }

    #[test]
    fn the_probe_counts_the_rays_a_render_traces() {
        // Sample 0 of every pixel of a frame no wider than the grid: the probe is the render.
        let mut small = load_file(Path::new("scenes/showcase.toml")).unwrap();
        small.render.width = 24;
        small.render.height = 16;
        small.render.samples = 1;
        let p = probe(&small, PROBE_BUDGET);
        let crop = Crop::whole(24, 16);
        let (_, counts) = crate::cpu::render(&small, &crop, &|_| {});
        assert_eq!((p.pixels, p.samples), (24 * 16, 24 * 16));
        assert_eq!(p.rays, counts.camera + counts.shadow + counts.secondary);
    }
}
