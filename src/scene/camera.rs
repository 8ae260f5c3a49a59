//! The camera: where it is, where it looks, its field of view, and the frame that camera rays
//! are made from (the GPU gets the same numbers as f32).

use glam::DVec3;

#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FovAxis {
    Vertical,
    Horizontal,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Camera {
    pub position: DVec3,
    pub look_at: DVec3,
    pub up: DVec3,
    /// Full field of view in degrees, along `fov_axis`.
    pub fov: f64,
    pub fov_axis: FovAxis,
}

/// The camera reduced to what generating a ray needs; the GPU gets the same numbers as f32.
#[derive(Debug, Clone, Copy)]
pub struct CameraFrame {
    pub origin: DVec3,
    pub forward: DVec3,
    /// Right and up, scaled to the half-extent of the image plane at distance 1.
    pub right: DVec3,
    pub up: DVec3,
    pub width: f64,
    pub height: f64,
}

impl Camera {
    /// The frame of an image of `width` × `height` pixels.
    pub fn frame(&self, width: u32, height: u32) -> CameraFrame {
        let camera = self;
        // `unit` is `normalize` but for vectors whose squared length overflows or underflows.
        let unit = |v: DVec3| crate::geometry::unit(v).unwrap_or(DVec3::ZERO);
        let forward = unit(camera.look_at - camera.position);
        let right = unit(forward.cross(camera.up));
        let up = right.cross(forward);
        let aspect = width as f64 / height as f64;
        let tan_half = (camera.fov.to_radians() * 0.5).tan();
        let (half_w, half_h) = match camera.fov_axis {
            FovAxis::Vertical => (tan_half * aspect, tan_half),
            FovAxis::Horizontal => (tan_half, tan_half / aspect),
        };
        CameraFrame {
            origin: camera.position,
            forward,
            right: right * half_w,
            up: up * half_h,
            width: width as f64,
            height: height as f64,
        }
    }
}
