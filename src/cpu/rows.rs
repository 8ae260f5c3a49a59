//! The CPU path's parallel loop over image rows, shared by both of its samplers.

use super::trace::Workspace;
use crate::geometry::RayCounts;
use crate::scene::Scene;
use rayon::prelude::*;
use std::sync::Mutex;

/// Runs `row` on every image row of `data` in parallel, each thread with its own workspace,
/// and returns the rays they all counted.
pub fn for_each_row<T: Send>(
    scene: &Scene,
    data: &mut [T],
    row: impl Fn(&mut Workspace, u32, &mut [T], &mut RayCounts) + Sync + Send,
) -> RayCounts {
    let total = Mutex::new(RayCounts::default());
    data.par_chunks_mut(scene.render.width as usize)
        .enumerate()
        .for_each_init(
            || Workspace::new(scene.render.max_depth),
            |ws, (y, cells)| {
                let mut counts = RayCounts::default();
                row(ws, y as u32, cells, &mut counts);
                total.lock().unwrap().add(&counts);
            },
        );
    total.into_inner().unwrap()
}
