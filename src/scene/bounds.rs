//! Axis-aligned bounds of shapes and instances (planes are unbounded).

use super::{Instance, Scene, Shape};
use crate::geometry::Aabb;

impl Scene {
    /// The bounds of a shape in its object space; None for a plane.
    pub fn object_bounds(&self, shape: &Shape) -> Option<Aabb> {
        match *shape {
            Shape::Sphere { center, radius } => Some(Aabb {
                min: center - radius,
                max: center + radius,
            }),
            Shape::Box { min, max } => Some(Aabb { min, max }),
            Shape::Plane { .. } => None,
            Shape::Mesh { mesh } => {
                let root = &self.meshes[mesh as usize].bvh()[0];
                Some(Aabb {
                    min: root.min,
                    max: root.max,
                })
            }
        }
    }

    /// An instance's world bounds: its object bounds' corners, transformed.
    pub fn world_bounds(&self, inst: &Instance) -> Option<Aabb> {
        let b = self.object_bounds(&inst.shape)?;
        let m = &inst.transform.object_to_world();
        Some(Aabb::of_points(b.corners().map(|c| m.transform_point3(c))))
    }

    /// How far from the origin an instance's numbers reach: its translation, and its object-space
    /// numbers (`object_reach`) times its matrix's largest entry. A world point of it errs by
    /// f64's rounding at about that magnitude.
    pub fn reach(&self, inst: &Instance) -> f64 {
        let m = inst.transform.object_to_world();
        let linear = crate::geometry::largest_entry(&m.matrix3);
        m.translation
            .abs()
            .max_element()
            .max(linear * self.object_reach(&inst.shape))
    }

    /// The largest coordinate of a shape in its own space: a plane's point, else its bounds'.
    pub fn object_reach(&self, shape: &Shape) -> f64 {
        match *shape {
            Shape::Plane { point, .. } => point.abs().max_element(),
            ref shape => self
                .object_bounds(shape)
                .map_or(0.0, |b| b.min.abs().max(b.max.abs()).max_element()),
        }
    }

    /// The bounds of every bounded instance; None when there is none.
    pub fn finite_bounds(&self) -> Option<Aabb> {
        self.instances
            .iter()
            .filter_map(|i| self.world_bounds(i))
            .reduce(|a, b| a.union(&b))
    }
}

#[cfg(test)]
mod tests {
    use crate::scene::load_str;
    use glam::DVec3;
    use std::path::Path;

    #[test]
    fn world_bounds_hold_the_transformed_shape() {
        let s = load_str(
            "[camera]\nposition = [0.0, 0.0, 5.0]\nlook_at = [0.0, 0.0, 0.0]\n\
             [[objects]]\ntype = \"sphere\"\ncenter = [1.0, 0.0, 0.0]\nradius = 0.5\n\
             transform = [ { scale = 2.0 }, { translate = [0.0, 3.0, 0.0] } ]\n\
             [[objects]]\ntype = \"plane\"\npoint = [0.0, 0.0, 0.0]\nnormal = [0.0, 1.0, 0.0]\n",
            Path::new("t.toml"),
            Path::new("."),
        )
        .unwrap();
        let b = s.finite_bounds().unwrap();
        assert_eq!(b.min, DVec3::new(1.0, 2.0, -1.0));
        assert_eq!(b.max, DVec3::new(3.0, 4.0, 1.0));
        assert!(s.world_bounds(&s.instances[1]).is_none());
    }
}
