//! The CPU path's parallel loop over image rows, shared by its samplers and its cost estimate.

use super::trace::Workspace;
use crate::geometry::Crop;
use crate::geometry::RayCounts;
use crate::scene::Scene;
use rayon::prelude::*;
use std::sync::Mutex;

/// Runs `row` on every row of `crop` in parallel, `data` holding the crop's cells row by row,
/// each thread with its own workspace; `row` is told the row's y in the full image. Returns the
/// rays they all counted.
pub fn for_each_row<T: Send>(
    scene: &Scene,
    crop: &Crop,
    data: &mut [T],
    row: impl Fn(&mut Workspace, u32, &mut [T], &mut RayCounts) + Sync + Send,
) -> RayCounts {
    let total = Mutex::new(RayCounts::default());
    data.par_chunks_mut(crop.width() as usize)
        .enumerate()
        .for_each_init(
            || Workspace::new(scene.render.max_depth),
            |ws, (y, cells)| {
                let mut counts = RayCounts::default();
                row(ws, crop.y0 + y as u32, cells, &mut counts);
                total.lock().unwrap().add(&counts);
            },
        );
    total.into_inner().unwrap()
}
