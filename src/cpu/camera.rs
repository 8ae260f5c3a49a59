//! Camera rays: the CPU port of `shaders/camera.wgsl`.

use crate::geometry::Ray;
use crate::scene::CameraFrame;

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
    use crate::scene::{Camera, FovAxis};
    use glam::DVec3;

    #[test]
    fn centre_ray_looks_forward_and_right_is_forward_cross_up() {
        let cam = Camera {
            position: DVec3::ZERO,
            look_at: DVec3::NEG_Z,
            up: DVec3::Y,
            fov: 90.0,
            fov_axis: FovAxis::Vertical,
        };
        let f = cam.frame(2, 2);
        let r = camera_ray(&f, 1, 1, [0.0, 0.0]);
        assert!((r.dir - DVec3::NEG_Z).length() < 1e-15);
        assert!((f.right.normalize() - DVec3::X).length() < 1e-15);
        // The top-right corner of a 90° vertical field of view.
        let corner = camera_ray(&f, 2, 0, [0.0, 0.0]);
        assert!((corner.dir - DVec3::new(1.0, 1.0, -1.0).normalize()).length() < 1e-15);
    }
}
