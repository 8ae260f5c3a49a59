//! Modeling transforms: object space to world space and back.

use glam::{DAffine3, DMat3, DVec3};

/// Why a matrix places no object.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Unplaceable {
    /// An entry is not finite: made of finite steps, their product overflowed.
    Overflows,
    /// Singular or near-singular, by the determinant of its rows made unit.
    Singular,
    /// Invertible, but the inverse overflows: it shrinks space below f64's range.
    InverseOverflows,
}

/// An invertible affine placement of an object, with both directions precomputed: made only
/// by `new`, so the two are always each other's inverse.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transform {
    object_to_world: DAffine3,
    world_to_object: DAffine3,
}

impl Transform {
    pub const IDENTITY: Transform = Transform {
        object_to_world: DAffine3::IDENTITY,
        world_to_object: DAffine3::IDENTITY,
    };

    /// The placement `object_to_world` makes, or why it makes none.
    pub fn new(object_to_world: DAffine3) -> Result<Transform, Unplaceable> {
        if !object_to_world.is_finite() {
            return Err(Unplaceable::Overflows);
        }
        let (unit_rows, lengths) = factors(&object_to_world).ok_or(Unplaceable::Singular)?;
        // m = diag(lengths) · unit_rows, inverted factor by factor so that scale alone never
        // trips it.
        let inverse = unit_rows.inverse() * DMat3::from_diagonal(lengths.recip());
        let world_to_object = DAffine3 {
            matrix3: inverse,
            translation: -(inverse * object_to_world.translation),
        };
        if !world_to_object.is_finite() {
            return Err(Unplaceable::InverseOverflows);
        }
        Ok(Transform {
            object_to_world,
            world_to_object,
        })
    }

    pub fn object_to_world(&self) -> DAffine3 {
        self.object_to_world
    }

    pub fn world_to_object(&self) -> DAffine3 {
        self.world_to_object
    }

    /// World point `p` in object space, its offset from the object's origin taken first: near an
    /// object far from the world's origin that difference is exact, where `M⁻¹p + t` rounds its
    /// two large terms by the ULPs of the distance (in every object axis, once turned), more than
    /// a ray offset of the point's own ULPs covers.
    pub fn point_to_object(&self, p: DVec3) -> DVec3 {
        self.world_to_object.matrix3 * (p - self.object_to_world.translation)
    }

    /// Applies `step` after the transforms already in `self`.
    pub fn then(self, step: DAffine3) -> Result<Transform, Unplaceable> {
        Transform::new(step * self.object_to_world)
    }

    /// Normals go through the inverse transpose; the result is not normalised.
    pub fn normal_to_world(&self, n: DVec3) -> DVec3 {
        self.world_to_object.matrix3.transpose() * n
    }

    /// The object-space normal `n` in world space at unit length, or None for a zero or
    /// non-finite one. Where the transformed normal's square overflows or underflows (a mesh
    /// 1e-150 across under a scale of 1e150: its cross products 1e-300, transformed 1e-450), `n`
    /// is taken at unit length first; other normals keep the bits of one normalisation.
    pub fn unit_normal_to_world(&self, n: DVec3) -> Option<DVec3> {
        let world = self.normal_to_world(n);
        if crate::geometry::square_holds(world.length_squared()) {
            Some(world.normalize())
        } else {
            crate::geometry::unit(self.normal_to_world(crate::geometry::unit(n)?))
        }
    }
}

/// The elementary steps of a `transform = [...]` list.
pub fn translate(v: DVec3) -> DAffine3 {
    DAffine3::from_translation(v)
}

/// The matrix as diag(row lengths) · rows made unit, or None where those unit rows are singular
/// or near-singular: relative, so that scale alone (1e-200 even, whose plain determinant
/// underflows) never trips it.
fn factors(m: &DAffine3) -> Option<(DMat3, DVec3)> {
    let m = m.matrix3;
    // Scaled by the largest entry first: the length of (1e-200, 0, 0) must not underflow.
    let length = |r: DVec3| {
        let big = r.abs().max_element();
        if big > 0.0 {
            big * (r / big).length()
        } else {
            0.0
        }
    };
    let lengths = DVec3::new(length(m.row(0)), length(m.row(1)), length(m.row(2)));
    let unit_rows = DMat3::from_cols(
        m.row(0) / lengths.x,
        m.row(1) / lengths.y,
        m.row(2) / lengths.z,
    )
    .transpose();
    let det = unit_rows.determinant();
    (det.is_finite() && det.abs() > 1e-12).then_some((unit_rows, lengths))
}

pub fn scale(v: DVec3) -> DAffine3 {
    DAffine3::from_scale(v)
}

/// Right-handed: counter-clockwise looking down the axis towards the origin.
pub fn rotate(axis: DVec3, degrees: f64) -> DAffine3 {
    DAffine3::from_axis_angle(axis.normalize(), degrees.to_radians())
}

/// `rows` is row-major; the last row must already have been checked to be 0 0 0 1.
pub fn matrix(rows: [[f64; 4]; 4]) -> DAffine3 {
    DAffine3::from_cols_array(&[
        rows[0][0], rows[1][0], rows[2][0], //
        rows[0][1], rows[1][1], rows[2][1], //
        rows[0][2], rows[1][2], rows[2][2], //
        rows[0][3], rows[1][3], rows[2][3],
    ])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Near an object far from the world's origin, a point comes back to object space off by its
    /// own world coordinates' rounding only; `M⁻¹p + t` rounds its two terms of 2e8 as well.
    #[test]
    fn a_point_near_a_far_object_comes_to_object_space_by_its_offset_first() {
        let m = DAffine3::from_scale_rotation_translation(
            DVec3::new(4e-4, 4.5e-4, 4.4e-4),
            glam::DQuat::from_axis_angle(DVec3::new(0.2, 0.3, 0.9).normalize(), 1.1),
            DVec3::new(-0.056, -83480.1, 1.67),
        );
        let t = Transform::new(m).unwrap();
        let inverse = t.world_to_object().matrix3;
        let ulp = |x: f64| f64::from_bits(x.abs().to_bits() + 1) - x.abs();
        let (mut within, mut affine_within) = (0, 0);
        for k in 0..200 {
            let a = k as f64 * 0.37;
            let p = DVec3::new(a.sin(), (1.7 * a).cos(), (0.3 * a).sin() * 0.9);
            let w = m.transform_point3(p);
            // w's rounding, and its product's, carried back by |M⁻¹|.
            let ulps = |v: DVec3| DVec3::from_array(v.to_array().map(ulp));
            let err = ulps(w) * 0.5 + ulps(m.matrix3 * p);
            let bound = DMat3::from_cols(
                inverse.x_axis.abs(),
                inverse.y_axis.abs(),
                inverse.z_axis.abs(),
            ) * err
                * 1.01;
            let fits = |q: DVec3| (q - p).abs().cmple(bound).all();
            within += fits(t.point_to_object(w)) as usize;
            affine_within += fits(t.world_to_object().transform_point3(w)) as usize;
        }
        assert_eq!(within, 200);
        // The control: the bound is tight enough to see the affine form's error.
        assert!(affine_within < 20, "{affine_within} of 200");
    }

    #[test]
    fn rotation_is_right_handed() {
        // A quarter turn about +z takes +x to +y.
        let r = rotate(DVec3::Z, 90.0);
        assert!((r.transform_vector3(DVec3::X) - DVec3::Y).length() < 1e-15);
    }

    #[test]
    fn steps_apply_first_to_last() {
        let t = Transform::IDENTITY
            .then(scale(DVec3::splat(2.0)))
            .and_then(|t| t.then(translate(DVec3::X)))
            .unwrap();
        assert_eq!(
            t.object_to_world.transform_point3(DVec3::ONE),
            DVec3::new(3.0, 2.0, 2.0)
        );
    }

    #[test]
    fn row_major_matrix_translation_is_last_column() {
        let m = matrix([
            [1.0, 0.0, 0.0, 5.0],
            [0.0, 1.0, 0.0, 6.0],
            [0.0, 0.0, 1.0, 7.0],
            [0.0, 0.0, 0.0, 1.0],
        ]);
        assert_eq!(m.transform_point3(DVec3::ZERO), DVec3::new(5.0, 6.0, 7.0));
    }

    #[test]
    fn singular_is_rejected() {
        assert!(Transform::new(scale(DVec3::new(1.0, 0.0, 1.0))).is_err());
        assert!(Transform::new(scale(DVec3::splat(1e-30))).is_ok());
    }

    #[test]
    fn normals_stay_perpendicular_under_nonuniform_scale() {
        let t = Transform::new(scale(DVec3::new(4.0, 1.0, 1.0))).unwrap();
        let tangent = t
            .object_to_world
            .transform_vector3(DVec3::new(1.0, -1.0, 0.0));
        let normal = t.normal_to_world(DVec3::new(1.0, 1.0, 0.0));
        assert!(tangent.dot(normal).abs() < 1e-15);
    }
}
