//! The whole image: rows in parallel with rayon, samples averaged with a box filter.

use super::camera::camera_ray;
use super::rows::for_each_row;
use super::sampler::{sample_offset, SamplerSettings};
use super::trace::{trace_ray, Workspace};
use crate::film::Film;
use crate::geometry::Crop;
use crate::geometry::RayCounts;
use crate::options::{Done, Progress};
use crate::scene::CameraFrame;
use crate::scene::Scene;
use glam::DVec3;

/// The average of every sample of pixel (x, y), in f64.
pub fn render_pixel(scene: &Scene, x: u32, y: u32) -> DVec3 {
    let frame = scene.camera.frame(scene.render.width, scene.render.height);
    let mut ws = Workspace::new(scene.render.max_depth);
    pixel(
        scene,
        &frame,
        &SamplerSettings::of(&scene.render),
        x,
        y,
        &mut ws,
        &mut RayCounts::default(),
    )
}

fn pixel(
    scene: &Scene,
    frame: &CameraFrame,
    sampler: &SamplerSettings,
    x: u32,
    y: u32,
    ws: &mut Workspace,
    counts: &mut RayCounts,
) -> DVec3 {
    let index = y * scene.render.width + x;
    let samples = scene.render.samples;
    let mut sum = DVec3::ZERO;
    for s in 0..samples {
        let ray = camera_ray(frame, x, y, sample_offset(index, s, sampler));
        sum += trace_ray(scene, ray, ws, counts);
    }
    counts.camera += samples as u64;
    sum / samples as f64
}

/// Renders the pixels of `crop` on the current rayon pool, each with its coordinates in the full
/// image; `progress` is told each finished row's pixel samples.
pub fn render(scene: &Scene, crop: &Crop, progress: Progress) -> (Film, RayCounts) {
    if scene.render.sampler == crate::scene::SamplerKind::Adaptive {
        return super::adaptive::render(scene, crop, progress);
    }
    let frame = scene.camera.frame(scene.render.width, scene.render.height);
    let sampler = SamplerSettings::of(&scene.render);
    let mut film = Film::new(crop.width(), crop.height());
    let counts = for_each_row(scene, crop, &mut film.pixels, |ws, y, row, counts| {
        for (x, out) in (crop.x0..).zip(row.iter_mut()) {
            let c = pixel(scene, &frame, &sampler, x, y, ws, counts);
            *out = c.as_vec3().to_array();
        }
        progress(Done::row(crop, y, scene.render.samples));
    });
    (film, counts)
}
