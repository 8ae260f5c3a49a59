//! What a render costs, measured by the rays a few camera rays' trees hold: each row's cost, for
//! splitting a frame into pieces of about equal cost (`piece::bands`), and a probe of the whole
//! frame under a budget, for the warning of a render that cannot finish. CPU only.

use super::camera::camera_ray;
use super::rows::for_each_row;
use super::sampler::{sample_offset, SamplerSettings};
use super::trace::{trace_task, Workspace};
use crate::geometry::Crop;
use crate::geometry::{Ray, RayCounts};
use crate::scene::{Probed, SamplerKind, Scene};
use rayon::prelude::*;

/// The probe's pixels: a grid of at most this many a side, spread evenly over the frame.
pub const PROBE_SIDE: u32 = 32;

/// The rays a probe may trace in all, about 0.25 s on two cores: shared out among the grid's
/// rows, each of which stops when its share is spent.
pub const PROBE_BUDGET: u64 = 1 << 21;

/// The rays one probed tree may take before it counts as beyond the probe (a fraction of a row's
/// share, so that a row of heavy trees still probes several): the shipped scenes' trees hold
/// at most a few hundred.
pub const PROBE_TREE_CAP: u64 = 1 << 14;

/// The cost of each row of `crop`, a piece of a `width` × `height` render of `scene` at one
/// sample per pixel (its pixels only), in units of a camera ray that meets nothing: each
/// shadow or secondary ray counts 8 (measured on the showcase: docs/FARM.md). A tree is counted
/// up to `PROBE_TREE_CAP` rays, so that this pass ends, and the render after it shows its
/// progress, where trees do not.
pub fn row_costs(scene: &Scene, width: u32, height: u32, crop: Crop) -> Vec<u64> {
    let mut coarse = scene.clone();
    coarse.render.width = width;
    coarse.render.height = height;
    coarse.render.samples = 1;
    coarse.render.sampler = SamplerKind::Uniform;
    // The probe's own positions, whatever the render's seed: the split of a frame into pieces
    // must not depend on a setting its pixels may not (a grid render's seed).
    coarse.render.seed = 0;
    let frame = coarse.camera.frame(width, height);
    let sampler = SamplerSettings::of(&coarse.render);
    let mut rays = vec![0u64; crop.pixels() as usize];
    for_each_row(&coarse, &crop, &mut rays, |ws, y, row, _| {
        for (x, out) in (crop.x0..).zip(row.iter_mut()) {
            let ray = camera_ray(&frame, x, y, sample_offset(y * width + x, 0, &sampler));
            // A camera ray that meets nothing is nearly free; one that meets a surface pays
            // for the hit and spawns the shadow and secondary rays, each a traversal of its own.
            *out = 1 + 8 * tree_rays(&coarse, ray, ws, PROBE_TREE_CAP);
        }
    });
    rays.chunks_exact(crop.width() as usize)
        .map(|row| row.iter().sum())
        .collect()
}

/// Sample 0 of a grid of pixels spread over `scene`'s frame, each ray tree traced whole or up
/// to `tree_cap` rays. Each grid row has its share of `budget` and stops when it is spent, so
/// that what the probe finds does not depend on the threads.
pub fn probe(scene: &Scene, budget: u64, tree_cap: u64) -> Probed {
    let (w, h) = (scene.render.width, scene.render.height);
    let (side_x, side_y) = (w.min(PROBE_SIDE), h.min(PROBE_SIDE));
    let frame = scene.camera.frame(w, h);
    let sampler = SamplerSettings::of(&scene.render);
    let share = (budget / side_y as u64).max(1);
    let empty = Probed {
        pixels: 0,
        tree_cap,
        finished: 0,
        rays: 0,
        capped: 0,
    };
    let rows: Vec<Probed> = (0..side_y)
        .into_par_iter()
        .map_init(
            || Workspace::new(scene.render.max_depth),
            |ws, j| {
                let y = ((2 * j + 1) as u64 * h as u64 / (2 * side_y as u64)) as u32;
                let mut row = Probed {
                    pixels: side_x as u64,
                    ..empty
                };
                let mut spent = 0;
                for i in 0..side_x {
                    if spent >= share {
                        break;
                    }
                    let x = ((2 * i + 1) as u64 * w as u64 / (2 * side_x as u64)) as u32;
                    let offset = sample_offset(y * w + x, 0, &sampler);
                    let rays = 1 + tree_rays(scene, camera_ray(&frame, x, y, offset), ws, tree_cap);
                    spent += rays;
                    if rays > tree_cap {
                        row.capped += 1;
                    } else {
                        row.finished += 1;
                        row.rays += rays;
                    }
                }
                row
            },
        )
        .collect();
    rows.iter().fold(empty, |a, r| Probed {
        pixels: a.pixels + r.pixels,
        finished: a.finished + r.finished,
        rays: a.rays + r.rays,
        capped: a.capped + r.capped,
        ..a
    })
}

/// The shadow and secondary rays of `ray`'s tree, traced whole or until the tree, its camera ray
/// counted, passes `cap` rays. `trace_ray` without the colour and with the cap, which the
/// renderer's own loop does without.
fn tree_rays(scene: &Scene, ray: Ray, ws: &mut Workspace, cap: u64) -> u64 {
    ws.start(ray);
    let mut counts = RayCounts::default();
    while let Some(task) = ws.tasks.pop() {
        trace_task(scene, task, ws, &mut counts);
        if 1 + counts.shadow + counts.secondary > cap {
            break;
        }
    }
    counts.shadow + counts.secondary
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{load_file, Remedy, WorstCase};
    use std::path::Path;

    fn on_threads(n: usize, scene: &Scene, budget: u64) -> Probed {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap();
        pool.install(|| probe(scene, budget, PROBE_TREE_CAP))
    }

    fn nested_at(depth: u32) -> Scene {
        let mut s = load_file(Path::new("scenes/stress/nested-glass.toml")).unwrap();
        s.render.max_depth = depth;
        s.render.min_weight = 0.0;
        s
    }

    #[test]
    fn the_probe_clears_heavy_scenes_and_not_an_endless_one() {
        // Mirrors at depth 64 with energy-adding materials: hours by the worst case, a fraction
        // of a second rendered.
        let mirrors = load_file(Path::new("scenes/stress/mirrors.toml")).unwrap();
        let worst = WorstCase::of(&mirrors);
        assert!(worst.warning(2, None, Remedy::Flags).is_some());
        let p = on_threads(2, &mirrors, PROBE_BUDGET);
        assert!(
            p.pixels == 1024 && p.finished == 1024 && p.capped == 0,
            "{p:?}"
        );
        let per_sample = p.rays as f64 / p.finished as f64;
        assert!(per_sample > 2.0 && per_sample < 100.0, "{p:?}");
        assert_eq!(worst.warning(2, Some(&p), Remedy::Flags), None);
        // The same trees over a frame a million times larger are warned of, by pixels and
        // samples, not by depth.
        let mut huge = mirrors.clone();
        huge.render.samples = 1 << 20;
        let big = WorstCase::of(&huge)
            .warning(2, Some(&p), Remedy::Flags)
            .unwrap();
        assert!(
            big.contains("a probe of 1024 pixels traced") && big.contains("fewer pixels"),
            "{big}"
        );
        // Glass that splits every ray, to depth 20: 2²¹ hits a tree by the bound, and hours;
        // rendered, seconds (a few trees are large).
        let deep = nested_at(20);
        let worst = WorstCase::of(&deep);
        assert!(worst.warning(2, None, Remedy::Flags).is_some());
        let p = on_threads(2, &deep, PROBE_BUDGET);
        assert_eq!(worst.warning(2, Some(&p), Remedy::Flags), None, "{p:?}");
        // To depth 64 the trees beyond the cap count at 2⁶⁵ hits: warned of, the same way on
        // one thread and on two.
        let endless = nested_at(64);
        let cut = on_threads(2, &endless, PROBE_BUDGET);
        assert!(cut.capped > 0, "{cut:?}");
        assert_eq!(on_threads(1, &endless, PROBE_BUDGET), cut);
        let said = WorstCase::of(&endless)
            .warning(2, Some(&cut), Remedy::Flags)
            .unwrap();
        assert!(said.contains("ray trees passed 16384 rays"), "{said}");
        assert!(
            said.contains("years") && said.contains("--max-depth"),
            "{said}"
        );
        // A row stops when its share of the budget is spent.
        let short = on_threads(2, &endless, 32 * 40_000);
        assert!(short.traced() < cut.traced(), "{short:?} {cut:?}");
    }

    #[test]
    fn the_probe_counts_the_rays_a_render_traces() {
        // Sample 0 of every pixel of a frame no wider than the grid: the probe is the render.
        let mut small = load_file(Path::new("scenes/showcase.toml")).unwrap();
        small.render.width = 24;
        small.render.height = 16;
        small.render.samples = 1;
        let p = probe(&small, PROBE_BUDGET, PROBE_TREE_CAP);
        let crop = Crop::whole(24, 16);
        let (_, counts) = crate::cpu::render(&small, &crop, &|_| {});
        assert_eq!((p.pixels, p.finished, p.capped), (24 * 16, 24 * 16, 0));
        assert_eq!(p.rays, counts.camera + counts.shadow + counts.secondary);
        // A cap below the largest tree counts it apart.
        let low = probe(&small, PROBE_BUDGET, 8);
        assert!(low.capped > 0 && low.rays < p.rays, "{low:?}");
    }
}
