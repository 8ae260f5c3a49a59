//! The top-level BVH over instances: built once per scene, traversed alike by both paths.

use super::Scene;
use crate::geometry::Aabb;
use glam::DVec3;

/// With fewer bounded instances than this a tree saves the CPU path nothing over a loop; from 4
/// on it was as fast or up to 1.8× faster on every shipped scene (docs/BENCHMARKS.md, "What each
/// CPU change bought").
pub const TLAS_MIN_INSTANCES: usize = 4;

impl Scene {
    /// Builds the TLAS when it pays, reordering the instances (and sets `offset_size`): unbounded
    /// ones (planes, or bounds that overflow) first, then the bounded ones in leaf order, so that every leaf covers a
    /// contiguous run of instances and a left-first walk visits them in index order. Loading
    /// calls it; code that changes `instances` afterwards must call it again.
    pub fn build_tlas(&mut self) {
        self.tlas.clear();
        self.unbounded = 0;
        let bounds: Vec<Option<Aabb>> = self
            .instances
            .iter()
            .map(|i| self.world_bounds(i).filter(is_finite).map(padded))
            .collect();
        let (unbounded, bounded): (Vec<usize>, Vec<usize>) =
            (0..self.instances.len()).partition(|&i| bounds[i].is_none());
        // 2⁻⁹⁷⁷ at least, so that the offsets' absolute step (2⁻⁴⁵ of it) is a normal number.
        let reach = self
            .instances
            .iter()
            .map(|i| self.reach(i))
            .fold(0.0, f64::max);
        self.offset_size = if reach > 0.0 && reach < 1.0 {
            crate::geometry::power_of_two_near(reach).max((-977.0f64).exp2())
        } else {
            1.0
        };
        if bounded.len() < TLAS_MIN_INSTANCES {
            return;
        }
        let boxes: Vec<Aabb> = bounded.iter().map(|&i| bounds[i].unwrap()).collect();
        let (mut nodes, order) = crate::bvh::build(&boxes, crate::bvh::INSTANCE_LEAVES);
        let first = unbounded.len() as u32;
        for node in nodes.iter_mut().filter(|n| n.count > 0) {
            node.start += first;
        }
        let old = std::mem::take(&mut self.instances);
        self.instances = unbounded
            .iter()
            .copied()
            .chain(order.iter().map(|&k| bounded[k as usize]))
            .map(|i| old[i])
            .collect();
        self.unbounded = first;
        self.tlas = nodes;
    }
}

fn is_finite(b: &Aabb) -> bool {
    b.min.is_finite() && b.max.is_finite()
}

/// World bounds come from transformed corners, rounded: a margin far above that rounding keeps
/// every hit the object test can find inside its box.
fn padded(b: Aabb) -> Aabb {
    let m = b.min.abs().max(b.max.abs()).max_element();
    let pad = DVec3::splat(m * TLAS_PAD);
    Aabb {
        min: b.min - pad,
        max: b.max + pad,
    }
}

/// Relative to the box's magnitude: 2^-40, some 4,000 f64 ulps.
const TLAS_PAD: f64 = 1.0 / (1u64 << 40) as f64;

#[cfg(test)]
mod tests {
    use crate::scene::load_str;
    use std::path::Path;

    fn scene(spheres: usize, planes: usize) -> crate::scene::Scene {
        let mut text =
            String::from("[camera]\nposition = [0.0, 0.0, 50.0]\nlook_at = [0.0, 0.0, 0.0]\n");
        for i in 0..spheres {
            text += &format!(
                "[[objects]]\ntype = \"sphere\"\ncenter = [{}.0, {}.0, 0.0]\nradius = 0.4\n",
                i % 7,
                i / 7
            );
        }
        for _ in 0..planes {
            text += "[[objects]]\ntype = \"plane\"\npoint = [0.0, -1.0, 0.0]\nnormal = [0.0, 1.0, 0.0]\n";
        }
        load_str(&text, Path::new("t.toml"), Path::new(".")).unwrap()
    }

    #[test]
    fn only_a_scene_within_1_of_the_origin_scales_its_offsets() {
        assert_eq!(scene(3, 1).offset_size(), 1.0);
        assert_eq!(scene(100, 0).offset_size(), 1.0);
        // A tiny sphere whose centre is 1 away, moved back to the origin: its points err by f64's
        // rounding at 1, which only the unscaled step covers.
        let back = "[camera]\nposition = [0.0, 0.0, 1e-12]\nlook_at = [0.0, 0.0, 0.0]\n\
            [[objects]]\ntype = \"sphere\"\ncenter = [1.0, 0.0, 0.0]\nradius = 1e-13\n\
            transform = [{ translate = [-1.0, 0.0, 0.0] }]\n";
        let s = load_str(back, Path::new("t.toml"), Path::new(".")).unwrap();
        assert_eq!(s.offset_size(), 1.0);
        let tiny = "[camera]\nposition = [0.0, 0.0, 1e-12]\nlook_at = [0.0, 0.0, 0.0]\n\
            [[objects]]\ntype = \"sphere\"\ncenter = [0.0, 0.0, 0.0]\nradius = 1e-13\n";
        let s = load_str(tiny, Path::new("t.toml"), Path::new(".")).unwrap();
        // Reaching 1e-13 from the origin: 2⁻⁴³ is the power of two nearest to it.
        assert_eq!(s.offset_size(), (-43.0f64).exp2());
    }

    #[test]
    fn small_scenes_keep_their_order_and_get_no_tree() {
        let s = scene(super::TLAS_MIN_INSTANCES - 1, 1);
        assert!(s.tlas.is_empty() && !s.uses_tlas());
        assert_eq!(s.unbounded, 0);
    }

    #[test]
    fn leaves_cover_the_bounded_instances_once_and_in_order() {
        let s = scene(100, 2);
        assert!(s.uses_tlas());
        assert_eq!(s.unbounded, 2);
        assert!(s.instances[..2]
            .iter()
            .all(|i| matches!(i.shape, crate::scene::Shape::Plane { .. })));
        // A left-first walk must meet the leaves in index order, covering 2..102 once.
        let mut next = 2;
        let mut stack = vec![0usize];
        while let Some(n) = stack.pop() {
            let node = s.tlas[n];
            if node.count > 0 {
                assert_eq!(node.start, next);
                // One instance to a leaf (`INSTANCE_LEAVES`).
                assert_eq!(node.count, 1);
                for i in node.start..node.start + node.count {
                    let b = s.world_bounds(&s.instances[i as usize]).unwrap();
                    assert!(b.min.cmpge(node.min).all() && b.max.cmple(node.max).all());
                }
                next += node.count;
            } else {
                stack.push(node.start as usize + 1);
                stack.push(node.start as usize);
            }
        }
        assert_eq!(next, 102);
    }
}
