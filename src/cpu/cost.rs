//! What each row of an image costs, estimated by the rays a coarse render traces there: for
//! splitting a frame into pieces of about equal cost (`piece::bands`). CPU only.

use super::camera::camera_ray;
use super::rows::for_each_row;
use super::sampler::{sample_offset, SamplerSettings};
use super::trace::trace_ray;
use crate::geometry::Crop;
use crate::geometry::RayCounts;
use crate::scene::{SamplerKind, Scene};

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
