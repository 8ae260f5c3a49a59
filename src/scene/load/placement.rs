//! A `transform` list: the steps that place an object, a texture's mapping or an import.

use crate::scene::raw::*;
use crate::scene::transform::{self, Transform, Unplaceable};
use glam::DVec3;
use toml::Spanned;

use super::context::{LoadResult, Loader};

impl Loader<'_> {
    pub(super) fn transform(&self, steps: &[Spanned<RawTransformStep>]) -> LoadResult<Transform> {
        let mut t = Transform::IDENTITY;
        for step in steps {
            let s = step.get_ref();
            let count = [
                s.translate.is_some(),
                s.scale.is_some(),
                s.rotate_x.is_some(),
                s.rotate_y.is_some(),
                s.rotate_z.is_some(),
                s.rotate.is_some(),
                s.matrix.is_some(),
            ]
            .iter()
            .filter(|&&b| b)
            .count();
            if count != 1 {
                return self.err(step.span(), "each transform step must have exactly one key");
            }
            let affine = if let Some(v) = &s.translate {
                transform::translate(self.vec3(v, "translate")?)
            } else if let Some(v) = &s.scale {
                let k = match v.get_ref() {
                    RawScale::Uniform(k) => DVec3::splat(*k),
                    RawScale::PerAxis(k) => DVec3::from_array(k.0),
                };
                if !k.is_finite() {
                    return self.err(v.span(), "scale must be finite");
                }
                transform::scale(k)
            } else if let Some(r) = s
                .rotate_x
                .as_ref()
                .or(s.rotate_y.as_ref())
                .or(s.rotate_z.as_ref())
            {
                let axis = if s.rotate_x.is_some() {
                    DVec3::X
                } else if s.rotate_y.is_some() {
                    DVec3::Y
                } else {
                    DVec3::Z
                };
                transform::rotate(axis, self.finite(r, "rotation angle")?)
            } else if let Some(r) = &s.rotate {
                let RawRotate { axis, degrees } = r.get_ref();
                let axis = DVec3::from_array(axis.0);
                if !axis.is_finite() || !degrees.is_finite() {
                    return self.err(r.span(), "rotate axis and degrees must be finite");
                }
                let Some(axis) = crate::geometry::unit(axis) else {
                    return self.err(r.span(), "rotate axis must be non-zero");
                };
                transform::rotate(axis, *degrees)
            } else {
                let m = s.matrix.as_ref().expect("exactly one key is present");
                let rows = m.get_ref().0.map(|r| r.0);
                if !rows.iter().flatten().all(|x| x.is_finite()) {
                    return self.err(m.span(), "matrix must hold finite numbers");
                }
                if rows[3] != [0.0, 0.0, 0.0, 1.0] {
                    return self.err(
                        m.span(),
                        "matrix must be affine: its last row must be [0, 0, 0, 1]",
                    );
                }
                transform::matrix(rows)
            };
            t = t.then(affine).or_else(|why| {
                let message = match why {
                    // Each step is finite, so a product that is not has overflowed.
                    Unplaceable::Overflows => {
                        "transform overflows f64: with the steps before it, an entry passes 1.8e308"
                    }
                    Unplaceable::InverseOverflows => {
                        "transform's inverse overflows f64: with the steps before it, it shrinks \
                         space below 1e-308"
                    }
                    Unplaceable::Singular => "transform is not invertible",
                };
                self.err(step.span(), message)
            })?;
        }
        Ok(t)
    }
}
