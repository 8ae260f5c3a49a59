//! Camera rays: the CPU port of `shaders/camera.wgsl`.

use super::Ray;
use crate::scene::{Camera, FovAxis};
use glam::DVec3;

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

impl CameraFrame {
    pub fn new(camera: &Camera, width: u32, height: u32) -> Self {
        let forward = (camera.look_at - camera.position).normalize();
        let right = forward.cross(camera.up).normalize();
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

/// The primary ray through image position (x + u, y + v), y growing downwards.
pub fn camera_ray(frame: &CameraFrame, x: u32, y: u32, offset: [f32; 2]) -> Ray {
    let sx = 2.0 * (x as f64 + offset[0] as f64) / frame.width - 1.0;
    let sy = 1.0 - 2.0 * (y as f64 + offset[1] as f64) / frame.height;
    let dir = (frame.forward + sx * frame.right + sy * frame.up).normalize();
    Ray {
        origin: frame.origin,
        dir,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn centre_ray_looks_forward_and_right_is_forward_cross_up() {
        let cam = Camera {
            position: DVec3::ZERO,
            look_at: DVec3::NEG_Z,
            up: DVec3::Y,
            fov: 90.0,
            fov_axis: FovAxis::Vertical,
        };
        let f = CameraFrame::new(&cam, 2, 2);
        let r = camera_ray(&f, 1, 1, [0.0, 0.0]);
        assert!((r.dir - DVec3::NEG_Z).length() < 1e-15);
        assert!((f.right.normalize() - DVec3::X).length() < 1e-15);
        // The top-right corner of a 90° vertical field of view.
        let corner = camera_ray(&f, 2, 0, [0.0, 0.0]);
        assert!((corner.dir - DVec3::new(1.0, 1.0, -1.0).normalize()).length() < 1e-15);
    }
}
