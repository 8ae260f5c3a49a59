//! The tile and batch loop: each tile's samples dispatched in batches, accumulated on the GPU,
//! and read back into the film when the tile is done.

use super::batching::{first_timed_batch, timed_batch, LavapipeBatches, Step};
use super::device::Gpu;
use super::interface::{Counter, ACCUM_ELEMENT, BLOCK, COUNTER_WORDS, TILE_COUNTER_BYTES};
use super::layout::Params;
use super::plan::{Batching, Plan, Tile};
use super::readback::{read_back, read_back_range};
use super::upload::UploadedScene;
use super::zorder::z_ordered;
use crate::film::Film;
use crate::geometry::{Crop, RayCounts};
use crate::options::Done;
use anyhow::{Context, Result};
use std::ops::Range;
use std::time::{Duration, Instant};

/// What the tile loop found besides the image.
pub struct TileOutput {
    pub film: Film,
    pub counts: RayCounts,
    pub first_pixel: Duration,
    /// Pixels whose loops came near lavapipe's budget (counted only where the kernel counts
    /// loops: `KernelConfig::count_loops`, lavapipe before Mesa 25).
    pub near_loop_limit: u64,
    /// The most loop iterations one sample took, as the kernel counted them: 0 where it counts
    /// none (the tests check which kernels count).
    pub most_iterations: u32,
    pub rerendered_batches: u64,
}

/// The batch loop's state across tiles: what it has dispatched, and what a timed dispatch took.
pub struct Batches<'a> {
    pub gpu: &'a Gpu,
    pub scene: &'a UploadedScene,
    pub plan: &'a Plan,
    start: Instant,
    progress: crate::options::Progress<'a>,
    first_pixel: Option<Duration>,
    dispatched: u64,
    rerendered: u64,
    /// Batches sized by measured time start from one sample per pixel, and carry on from tile
    /// to tile as the seconds one pixel sample took; a pixel's bits do not depend on them.
    seconds_per_pixel_sample: Option<f64>,
    /// Where set, a refining pass also keeps each entry's colours, in sample order (the
    /// adaptive sampler's second level, whose decision compares a pixel's own samples): entry
    /// e's colour of the pass's `i`th sample at `e * n + i`, n the pass's samples.
    pub kept: Option<Vec<[f32; 3]>>,
}

impl<'a> Batches<'a> {
    pub fn new(
        gpu: &'a Gpu,
        scene: &'a UploadedScene,
        plan: &'a Plan,
        start: Instant,
        progress: crate::options::Progress<'a>,
    ) -> Self {
        Batches {
            gpu,
            scene,
            plan,
            start,
            progress,
            first_pixel: None,
            dispatched: 0,
            rerendered: 0,
            seconds_per_pixel_sample: None,
            kept: None,
        }
    }

    /// Samples `samples` of every pixel of `tile` (counter slot `slot`), in batches, the
    /// accumulator zeroed first; or, with `entries` (the adaptive sampler's refining passes:
    /// each a pixel's sum and, in w, its index's bits), of the pixels those entries name, one
    /// sample per invocation (`shaders/render.wgsl`), their sums carried on in place.
    /// `report`: the pixels whose progress the samples advance.
    pub fn tile(
        &mut self,
        slot: usize,
        tile: &Tile,
        samples: Range<u32>,
        mut entries: Option<&mut [[f32; 4]]>,
        report: Option<Crop>,
    ) -> Result<()> {
        let (gpu, scene, plan) = (self.gpu, self.scene, self.plan);
        let slot_bytes = TILE_COUNTER_BYTES;
        let slot_offset = slot as u64 * slot_bytes;
        // The pixels that trace each sample: lavapipe's check that none was cut short.
        let traced_per_sample = entries.as_ref().map_or(tile.pixels(), |e| e.len() as u64);
        // A dispatch's slots over entries (entries × its samples) fit the accumulator (entries
        // are at most a tile's pixels, one of each pixel's SAMPLE_SLOTS_PER_PIXEL slots).
        let slots = plan.accum_bytes() / ACCUM_ELEMENT;
        let max_span = entries.as_ref().map_or(samples.len() as u32, |e| {
            debug_assert!(e.len() as u64 <= slots);
            (slots / e.len().max(1) as u64) as u32
        });
        let mut lavapipe = LavapipeBatches::new(samples.len() as u32);
        let mut timed = first_timed_batch(
            self.seconds_per_pixel_sample,
            traced_per_sample,
            samples.len() as u32,
        );
        clear(gpu, scene, entries.is_none(), None);
        let mut begin = samples.start;
        // Samples of this tile already reported: a tile rendered again reports none twice.
        let mut reported = begin;
        while begin < samples.end {
            let batch = self.batch(entries.is_some(), &mut lavapipe, timed, max_span);
            let end = (begin + batch.min(max_span)).min(samples.end);
            if let Some(sums) = &entries {
                seed_samples(gpu, scene, sums, end - begin);
            }
            let dispatch_start = Instant::now();
            let count = entries.as_ref().map(|e| e.len() as u32);
            dispatch(gpu, scene, plan, slot, tile, count, begin..end).with_context(|| {
                format!(
                    "dispatch {} (tile {slot}, samples {begin}..{end})",
                    self.dispatched
                )
            })?;
            let seconds = dispatch_start.elapsed().as_secs_f64();
            timed = timed_batch(end - begin, seconds, samples.end);
            let pixel_samples = traced_per_sample.max(1) as f64 * (end - begin) as f64;
            self.seconds_per_pixel_sample = Some(seconds / pixel_samples);
            self.dispatched += 1;
            self.first_pixel.get_or_insert_with(|| self.start.elapsed());
            if end > reported {
                self.report(report, end - reported);
                reported = end;
            }
            if plan.batching == Batching::Lavapipe && entries.is_none() {
                let expected = traced_per_sample * (end - samples.start) as u64;
                let first = begin == samples.start;
                if self.budget_step(&mut lavapipe, slot, first, expected)? == Step::Restart {
                    self.rerendered += 1;
                    begin = samples.start;
                    clear(gpu, scene, true, Some((slot_offset, slot_bytes)));
                    continue;
                }
            }
            if let Some(sums) = &mut entries {
                let kept = self.kept.as_deref_mut().map(|k| Kept {
                    colours: k,
                    stride: samples.len(),
                    offset: (begin - samples.start) as usize,
                });
                add_samples(gpu, scene, sums, end - begin, kept)?;
            }
            begin = end;
        }
        Ok(())
    }

    /// The next dispatch's samples a pixel, before the accumulator's bound (`max_span`). A pass
    /// over entries (`refining`) traces one sample per invocation: lavapipe's loop budget, which
    /// is per invocation, does not grow with its batch, and a CPU has no watchdog, so there only
    /// the accumulator bounds it.
    fn batch(
        &self,
        refining: bool,
        lavapipe: &mut LavapipeBatches,
        timed: u32,
        max_span: u32,
    ) -> u32 {
        match (self.plan.batching, refining) {
            // The render's first dispatch (a tile's, on a CPU-based adapter) takes one sample a
            // pixel, so that its first pixels show soon.
            (Batching::Cpu, true) if self.dispatched == 0 => 1,
            (Batching::Lavapipe | Batching::Cpu, true) => max_span,
            (Batching::Lavapipe, false) => lavapipe.batch(),
            (Batching::Cpu | Batching::Timed, _) => timed,
        }
    }

    /// Whether a tile's batch must be rendered again from the tile's start: lavapipe's loop
    /// budget is only estimated from the kernel's own count, which misses the loops the compiler
    /// unrolls, so a batch whose tile (counter slot `slot`) traced fewer camera rays than
    /// `expected` lost some.
    fn budget_step(
        &self,
        lavapipe: &mut LavapipeBatches,
        slot: usize,
        first: bool,
        expected: u64,
    ) -> Result<Step> {
        let offset = slot as u64 * TILE_COUNTER_BYTES;
        let words: Vec<u32> =
            read_back_range(self.gpu, &self.scene.counters, offset, TILE_COUNTER_BYTES)?;
        let slots = words.chunks_exact(COUNTER_WORDS);
        let traced: u64 = slots.clone().map(|c| Counter::Camera.wide(c)).sum();
        let most = slots
            .map(|c| Counter::MostIterations.of(c))
            .max()
            .unwrap_or(0);
        Ok(lavapipe.after(first, traced, expected, most))
    }

    /// Samples `samples` of the pixels `places` of `tile` (row-major places in it, and in
    /// `sums`, whose f32 sums it carries on), an invocation per pixel and sample: each entry a
    /// pixel's sum so far and, in w, its place's bits (`Batches::tile`).
    pub fn places(
        &mut self,
        slot: usize,
        tile: &Tile,
        places: &[u32],
        sums: &mut [[f32; 4]],
        samples: Range<u32>,
        report: Option<Crop>,
    ) -> Result<()> {
        let mut entries: Vec<[f32; 4]> = places
            .iter()
            .map(|&p| {
                let s = sums[p as usize];
                [s[0], s[1], s[2], f32::from_bits(p)]
            })
            .collect();
        self.tile(slot, tile, samples, Some(&mut entries), report)?;
        for (&p, e) in places.iter().zip(&entries) {
            sums[p as usize] = *e;
        }
        Ok(())
    }

    /// `samples` more of every pixel of `region`, told to the progress callback.
    pub fn report(&self, region: Option<Crop>, samples: u32) {
        if let Some(region) = region.filter(|r| r.pixels() > 0) {
            (self.progress)(Done { region, samples });
        }
    }

    /// The ray counts of every slot, with what the loop found on the way.
    pub fn finish(self, film: Film) -> Result<TileOutput> {
        let words: Vec<u32> = read_back(self.gpu, &self.scene.counters)?;
        let mut counts = RayCounts::default();
        let mut near_loop_limit = 0u64;
        let mut most_iterations = 0;
        for c in words.chunks_exact(COUNTER_WORDS) {
            most_iterations = most_iterations.max(Counter::MostIterations.of(c));
            counts.add(&RayCounts {
                camera: Counter::Camera.wide(c),
                shadow: Counter::Shadow.wide(c),
                secondary: Counter::Secondary.wide(c),
            });
            near_loop_limit += Counter::NearLoopLimit.of(c) as u64;
        }
        Ok(TileOutput {
            film,
            counts,
            first_pixel: self.first_pixel.unwrap_or_default(),
            near_loop_limit,
            most_iterations,
            rerendered_batches: self.rerendered,
        })
    }
}

/// A tile's pixels as a crop of the image.
pub fn region(tile: &Tile) -> Crop {
    Crop {
        x0: tile.origin[0],
        y0: tile.origin[1],
        x1: tile.origin[0] + tile.size[0],
        y1: tile.origin[1] + tile.size[1],
    }
}

/// Renders every tile of `plan`; `progress` is told each dispatch's pixel samples.
pub fn render(
    gpu: &Gpu,
    scene: &UploadedScene,
    plan: &Plan,
    start: Instant,
    progress: crate::options::Progress,
) -> Result<TileOutput> {
    let crop = plan.crop;
    let mut film = Film::new(crop.width(), crop.height());
    let mut batches = Batches::new(gpu, scene, plan, start, progress);
    for (slot, tile) in plan.tiles.iter().enumerate() {
        let all = 0..plan.samples;
        let area = region(tile);
        let report = Some(area);
        let sums = if plan.per_sample() {
            // The tile's pixels in Z-order, so that a SIMD group holds one pixel's samples and
            // then its neighbour's; their sums from 0.
            let places = z_ordered(&area, |_| true);
            let mut sums = vec![[0f32; 4]; tile.pixels() as usize];
            batches.places(slot, tile, &places, &mut sums, all, report)?;
            sums
        } else {
            batches.tile(slot, tile, all, None, report)?;
            read_back_range(gpu, &scene.accum, 0, tile.pixels() * ACCUM_ELEMENT)?
        };
        let inv = 1.0 / plan.samples as f32;
        put_tile(&mut film, &crop, tile, &sums, |_, s| {
            [s[0] * inv, s[1] * inv, s[2] * inv]
        });
    }
    batches.finish(film)
}

/// A tile's sums into the film, each pixel's through `value(index in the tile, sum)`.
fn put_tile(
    film: &mut Film,
    crop: &Crop,
    tile: &Tile,
    sums: &[[f32; 4]],
    value: impl Fn(usize, &[f32; 4]) -> [f32; 3],
) {
    for (row, line) in sums.chunks_exact(tile.size[0] as usize).enumerate() {
        let first = (tile.origin[1] - crop.y0) as usize * crop.width() as usize
            + row * crop.width() as usize
            + (tile.origin[0] - crop.x0) as usize;
        let pixels = &mut film.pixels[first..first + line.len()];
        for (i, (p, s)) in pixels.iter_mut().zip(line).enumerate() {
            *p = value(row * tile.size[0] as usize + i, s);
        }
    }
}

/// Zeroes the accumulator (`accum`) and a counter slot's range (`counters`), when asked.
fn clear(gpu: &Gpu, scene: &UploadedScene, accum: bool, counters: Option<(u64, u64)>) {
    if !accum && counters.is_none() {
        return;
    }
    let mut encoder = gpu.device.create_command_encoder(&Default::default());
    if accum {
        encoder.clear_buffer(&scene.accum, 0, None);
    }
    if let Some((offset, size)) = counters {
        encoder.clear_buffer(&scene.counters, offset, Some(size));
    }
    gpu.queue.submit([encoder.finish()]);
}

/// A refining dispatch's slots: `span` per entry, each empty but for the entry's index bits.
fn seed_samples(gpu: &Gpu, scene: &UploadedScene, entries: &[[f32; 4]], span: u32) {
    let slots: Vec<[f32; 4]> = entries
        .iter()
        .flat_map(|e| std::iter::repeat_n([0.0, 0.0, 0.0, e[3]], span as usize))
        .collect();
    gpu.queue
        .write_buffer(&scene.accum, 0, bytemuck::cast_slice(&slots));
}

/// Where a refining dispatch's colours are kept: entry e's `i`th at `e * stride + offset + i`.
struct Kept<'a> {
    colours: &'a mut [[f32; 3]],
    stride: usize,
    offset: usize,
}

/// A refining dispatch's colours added to the entries' sums, each pixel's in sample order: the
/// same f32 additions, in the same order, as the kernel's own loop over samples makes; and
/// kept where asked.
fn add_samples(
    gpu: &Gpu,
    scene: &UploadedScene,
    sums: &mut [[f32; 4]],
    span: u32,
    mut kept: Option<Kept>,
) -> Result<()> {
    let bytes = sums.len() as u64 * span as u64 * ACCUM_ELEMENT;
    let colours: Vec<[f32; 4]> = read_back_range(gpu, &scene.accum, 0, bytes)?;
    for (e, (sum, samples)) in sums
        .iter_mut()
        .zip(colours.chunks_exact(span as usize))
        .enumerate()
    {
        for (j, c) in samples.iter().enumerate() {
            for i in 0..3 {
                sum[i] += c[i];
            }
            if let Some(k) = kept.as_mut() {
                k.colours[e * k.stride + k.offset + j] = [c[0], c[1], c[2]];
            }
        }
    }
    Ok(())
}

/// One dispatch: `samples` of every pixel of `tile` (or of the first `entries` of a
/// compacted accumulator, a sample per invocation), waited for, so that progress advances per
/// dispatch and a fault surfaces at once.
fn dispatch(
    gpu: &Gpu,
    scene: &UploadedScene,
    plan: &Plan,
    slot: usize,
    tile: &Tile,
    entries: Option<u32>,
    samples: Range<u32>,
) -> Result<()> {
    let blocks_x = tile.size[0].div_ceil(BLOCK);
    let blocks = blocks_x * tile.size[1].div_ceil(BLOCK);
    // A refining pass: an invocation per entry and sample.
    let workgroups = entries.map_or(blocks, |n| {
        (n * samples.len() as u32).div_ceil(BLOCK * BLOCK)
    });
    let p = Params {
        entries: entries.unwrap_or(0),
        // What the kernel scatters: a tile's blocks, or a refining pass's workgroups.
        block_count: workgroups,
        tile_origin: tile.origin,
        tile_size: tile.size,
        sample_begin: samples.start,
        sample_end: samples.end,
        counter_slot: slot as u32,
        blocks_x,
        ..plan.packed.params
    };
    gpu.queue
        .write_buffer(&scene.params, 0, bytemuck::bytes_of(&p));
    let mut encoder = gpu.device.create_command_encoder(&Default::default());
    {
        let mut pass = encoder.begin_compute_pass(&Default::default());
        pass.set_pipeline(&scene.kernel.pipeline);
        pass.set_bind_group(0, &scene.bind_group, &[]);
        pass.dispatch_workgroups(workgroups, 1, 1);
    }
    gpu.queue.submit([encoder.finish()]);
    gpu.wait()
}
