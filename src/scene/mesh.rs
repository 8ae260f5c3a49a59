//! Triangle meshes from inline arrays, OBJ files (`obj.rs`) or procedures, cleaned of zero-area
//! triangles and zero normals.

use super::Mesh;
use crate::geometry::Aabb;
use glam::{DVec2, DVec3};

/// What to do with triangles too small for f64's products, said wherever they are refused.
pub const UNDERFLOW_HINT: &str =
    "edges below about 1e-154: scale the positions up and the transform down";

/// What `build` changed in a mesh, for the loader's warnings.
#[derive(Debug, Default, PartialEq, Eq)]
pub struct Cleaned {
    /// Zero-area triangles dropped.
    pub dropped: usize,
    /// Triangles dropped because their area overflows f64 (vertices near 1e154 apart).
    pub overflowed: usize,
    /// Triangles dropped because their area underflows f64's normal numbers (edges below about
    /// 1e-154): the intersection's products would be subnormal, its hits wrong.
    pub underflowed: usize,
    /// Zero-length vertex normals replaced by their faces' normal.
    pub repaired_normals: usize,
}

impl Cleaned {
    /// One line for each kind of change made to the mesh `name`.
    pub fn warnings(&self, name: &str) -> Vec<String> {
        let mut out = Vec::new();
        if self.dropped > 0 {
            out.push(format!(
                "mesh {name:?}: dropped {} zero-area triangle(s)",
                self.dropped
            ));
        }
        if self.overflowed > 0 {
            out.push(format!(
                "mesh {name:?}: dropped {} triangle(s) whose area overflows f64",
                self.overflowed
            ));
        }
        if self.underflowed > 0 {
            out.push(format!(
                "mesh {name:?}: dropped {} triangle(s) too small for f64's products ({UNDERFLOW_HINT})",
                self.underflowed
            ));
        }
        if self.repaired_normals > 0 {
            out.push(format!(
                "mesh {name:?}: {} zero-length vertex normal(s) replaced by their faces' normal",
                self.repaired_normals
            ));
        }
        out
    }
}

/// Builds a mesh from validated arrays (normals finite, any length); returns it with what was
/// cleaned. `triangles` must index `positions` (checked by the caller, which knows the spans).
pub fn build(
    name: &str,
    positions: Vec<DVec3>,
    normals: Option<Vec<DVec3>>,
    uvs: Option<Vec<DVec2>>,
    triangles: Vec<[u32; 3]>,
) -> (Mesh, Cleaned) {
    let (mut dropped, mut overflowed, mut underflowed) = (0, 0, 0);
    let triangles: Vec<[u32; 3]> = triangles
        .into_iter()
        .filter(|t| {
            let [a, b, c] = t.map(|i| positions[i as usize]);
            let n = (b - a).cross(c - a);
            // Its square may underflow (a mesh 1e-150 across renders as at unit size), but not
            // the product itself: a subnormal one is zero area where the edges scaled up
            // still make none, else too small for the intersection's products.
            if !n.is_finite() {
                overflowed += 1;
            } else if n.abs().max_element() >= f64::MIN_POSITIVE {
                return true;
            } else if crate::geometry::cross_direction(b - a, c - a) == DVec3::ZERO {
                dropped += 1;
            } else {
                underflowed += 1;
            }
            false
        })
        .collect();
    let (normals, repaired_normals) = match normals {
        Some(mut n) => {
            // A normal whose squared length overflows or underflows is its direction: shading
            // could not interpolate it (other normals keep their lengths, and their bits).
            for v in &mut n {
                if !crate::geometry::square_holds(v.length_squared()) {
                    *v = crate::geometry::unit(*v).unwrap_or(DVec3::ZERO);
                }
            }
            let (n, repaired) = repaired_normals(&positions, &triangles, n);
            (Some(n), repaired)
        }
        None => (None, 0),
    };
    let tri_bounds = Aabb::of_triangles(&positions, &triangles);
    let (bvh, order) = crate::bvh::build(&tri_bounds, crate::bvh::TRIANGLE_LEAVES);
    // Stored in BVH order, so that each leaf is a contiguous run of triangles.
    let triangles: Vec<[u32; 3]> = order.iter().map(|&i| triangles[i as usize]).collect();
    let mesh = Mesh {
        name: name.to_string(),
        place: None,
        positions,
        normals,
        uvs,
        triangles,
        bvh,
    };
    (
        mesh,
        Cleaned {
            dropped,
            overflowed,
            underflowed,
            repaired_normals,
        },
    )
}

/// `normals` with each zero-length one replaced by the area-weighted normal of the triangles
/// that share its vertex, as exporters mean by it (a smooth mesh stays smooth where one vertex
/// lost its normal): turned to agree with the normals given at those triangles' other vertices
/// (whatever the winding) and as long as their mean (shading interpolates them unnormalised).
/// A vertex whose faces' normals cancel takes its first face's; one of no face (never shaded)
/// +z, uncounted. Returns the count replaced.
fn repaired_normals(
    positions: &[DVec3],
    triangles: &[[u32; 3]],
    mut normals: Vec<DVec3>,
) -> (Vec<DVec3>, usize) {
    let zero = |n: DVec3| n.length_squared() == 0.0;
    if !normals.iter().any(|&n| zero(n)) {
        return (normals, 0);
    }
    #[derive(Clone, Copy, Default)]
    struct Around {
        faces: DVec3,
        first: DVec3,
        given: DVec3,
        given_length: f64,
        given_count: u32,
    }
    let mut around = vec![Around::default(); normals.len()];
    for t in triangles {
        let [a, b, c] = t.map(|i| positions[i as usize]);
        // The cross product's length is twice the area: the weight.
        let face = (b - a).cross(c - a);
        for &i in t.iter().filter(|&&i| zero(normals[i as usize])) {
            let r = &mut around[i as usize];
            r.faces += face;
            if r.first == DVec3::ZERO {
                r.first = face;
            }
            for &j in t {
                let n = normals[j as usize];
                if !zero(n) {
                    r.given += n;
                    r.given_length += n.length();
                    r.given_count += 1;
                }
            }
        }
    }
    let mut repaired = 0;
    for (n, r) in normals.iter_mut().zip(&around) {
        if !zero(*n) {
            continue;
        }
        let Some(unit) = [r.faces, r.first]
            .into_iter()
            .map(DVec3::normalize_or_zero)
            .find(|u| !zero(*u))
        else {
            *n = DVec3::Z;
            continue;
        };
        let sign = if unit.dot(r.given) < 0.0 { -1.0 } else { 1.0 };
        let length = if r.given_count > 0 {
            r.given_length / r.given_count as f64
        } else {
            1.0
        };
        *n = sign * length * unit;
        repaired += 1;
    }
    (normals, repaired)
}

impl Mesh {
    /// A mesh with a BVH built elsewhere (to compare builders): the triangles in its leaf order,
    /// checked by `bvh::validate`, and indices checked against the positions.
    pub fn with_bvh(
        name: &str,
        positions: Vec<DVec3>,
        triangles: Vec<[u32; 3]>,
        bvh: Vec<crate::bvh::BvhNode>,
    ) -> Result<Mesh, String> {
        if let Some(t) = triangles
            .iter()
            .flatten()
            .find(|&&i| i as usize >= positions.len())
        {
            return Err(format!("triangle index {t} out of range"));
        }
        let bounds = Aabb::of_triangles(&positions, &triangles);
        crate::bvh::validate(&bvh, &bounds)?;
        Ok(Mesh {
            name: name.to_string(),
            place: None,
            positions,
            normals: None,
            uvs: None,
            triangles,
            bvh,
        })
    }
}

/// Raw arrays read from an OBJ file: every model of the file merged into one mesh.
pub struct ObjData {
    pub positions: Vec<DVec3>,
    pub normals: Option<Vec<DVec3>>,
    pub uvs: Option<Vec<DVec2>>,
    pub triangles: Vec<[u32; 3]>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_area_triangles_are_dropped_and_counted() {
        let p = vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::X * 2.0];
        let (mesh, cleaned) = build("m", p, None, None, vec![[0, 1, 2], [0, 1, 3], [2, 2, 1]]);
        assert_eq!(cleaned.dropped, 2);
        assert_eq!(cleaned.overflowed, 0);
        assert_eq!(mesh.triangles, vec![[0, 1, 2]]);
        assert_eq!(mesh.bvh.len(), 1);
        assert_eq!(mesh.bvh[0].max, DVec3::new(1.0, 1.0, 0.0));
    }

    #[test]
    fn triangles_whose_area_overflows_are_counted_apart_from_zero_area_ones() {
        let p = vec![
            DVec3::ZERO,
            DVec3::X * 1e200,
            DVec3::Y * 1e200,
            DVec3::X,
            DVec3::Y,
        ];
        let (mesh, cleaned) = build("m", p, None, None, vec![[0, 1, 2], [0, 3, 4], [0, 0, 3]]);
        assert_eq!((cleaned.dropped, cleaned.overflowed), (1, 1));
        assert_eq!(mesh.triangles, vec![[0, 3, 4]]);
        assert_eq!(
            cleaned.warnings("m"),
            [
                "mesh \"m\": dropped 1 zero-area triangle(s)",
                "mesh \"m\": dropped 1 triangle(s) whose area overflows f64"
            ]
        );
    }

    #[test]
    fn normals_whose_squared_length_overflows_or_underflows_are_their_directions() {
        let p = vec![DVec3::ZERO, DVec3::X, DVec3::Y];
        let n = vec![
            DVec3::splat(1e300),
            DVec3::new(1e-300, 0.0, 1e-300),
            DVec3::Z * 2.0,
        ];
        let (mesh, cleaned) = build("m", p, Some(n), None, vec![[0, 1, 2]]);
        let normals = mesh.normals.unwrap();
        assert_eq!(normals[0], DVec3::ONE.normalize());
        assert_eq!(normals[1], DVec3::new(1.0, 0.0, 1.0).normalize());
        // Negative control: an ordinary normal keeps its length, and none was "repaired".
        assert_eq!(normals[2], DVec3::Z * 2.0);
        assert_eq!(cleaned.repaired_normals, 0);
    }

    #[test]
    fn a_zero_normal_takes_its_faces_area_weighted_normal() {
        // Two triangles about vertex 0: one in the z = 0 plane (area 1/2), one in the x = 0
        // plane (area 2); vertex 0's normal is zero, the others given.
        let p = vec![
            DVec3::ZERO,
            DVec3::X,
            DVec3::Y,
            DVec3::Y * 2.0,
            DVec3::Z * 2.0,
        ];
        let n = vec![DVec3::ZERO, DVec3::Z, DVec3::Z, DVec3::X, DVec3::X];
        let (mesh, cleaned) = build("m", p, Some(n), None, vec![[0, 1, 2], [0, 3, 4]]);
        assert_eq!(cleaned.repaired_normals, 1);
        let got = mesh.normals.as_ref().unwrap();
        let want = DVec3::new(4.0, 0.0, 1.0).normalize();
        assert!((got[0] - want).length() < 1e-15, "{}", got[0]);
        // The given normals are untouched, not normalised or averaged.
        assert_eq!(&got[1..], &[DVec3::Z, DVec3::Z, DVec3::X, DVec3::X]);
        // Wound against its given normals, and those of length 3: turned and scaled to them;
        // vertex 3, in no triangle, is +z and not counted.
        let p = vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::ONE];
        let n = vec![DVec3::ZERO, -3.0 * DVec3::Z, -3.0 * DVec3::Z, DVec3::ZERO];
        let (mesh, cleaned) = build("m", p, Some(n), None, vec![[0, 1, 2]]);
        assert_eq!(cleaned.repaired_normals, 1);
        let got = mesh.normals.as_ref().unwrap();
        assert_eq!((got[0], got[3]), (-3.0 * DVec3::Z, DVec3::Z));
        // Negative control: with every normal given nothing is replaced.
        let p = vec![DVec3::ZERO, DVec3::X, DVec3::Y];
        let (_, cleaned) = build("m", p, Some(vec![DVec3::Z; 3]), None, vec![[0, 1, 2]]);
        assert_eq!(cleaned.repaired_normals, 0);
    }
}
