//! Triangle meshes: inline arrays or OBJ files, cleaned of zero-area triangles.

use super::Mesh;
use crate::geometry::Aabb;
use glam::{DVec2, DVec3};
use std::path::Path;

/// Builds a mesh from validated arrays; returns it with the number of zero-area triangles dropped.
/// `triangles` must index `positions` (checked by the caller, which knows the spans).
pub fn build(
    name: &str,
    positions: Vec<DVec3>,
    normals: Option<Vec<DVec3>>,
    uvs: Option<Vec<DVec2>>,
    triangles: Vec<[u32; 3]>,
) -> (Mesh, usize) {
    let before = triangles.len();
    let triangles: Vec<[u32; 3]> = triangles
        .into_iter()
        .filter(|t| {
            let [a, b, c] = t.map(|i| positions[i as usize]);
            let n = (b - a).cross(c - a);
            n.length_squared() > 0.0 && n.is_finite()
        })
        .collect();
    let dropped = before - triangles.len();
    let tri_bounds: Vec<Aabb> = triangles
        .iter()
        .map(|t| Aabb::of_points(t.iter().map(|&i| positions[i as usize])))
        .collect();
    let (bvh, order) = crate::bvh::build(&tri_bounds, crate::bvh::TRIANGLE_LEAVES);
    // Stored in BVH order, so that each leaf is a contiguous run of triangles.
    let triangles: Vec<[u32; 3]> = order.iter().map(|&i| triangles[i as usize]).collect();
    let mesh = Mesh {
        name: name.to_string(),
        positions,
        normals,
        uvs,
        triangles,
        bvh,
    };
    (mesh, dropped)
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
        let bounds: Vec<Aabb> = triangles
            .iter()
            .map(|t| Aabb::of_points(t.iter().map(|&i| positions[i as usize])))
            .collect();
        crate::bvh::validate(&bvh, &bounds)?;
        Ok(Mesh {
            name: name.to_string(),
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

/// The OBJ file `path` whose contents are `bytes` (read once by the caller, which also
/// fingerprints them); its material libraries are not read, since traco's materials come from
/// the scene.
pub fn read_obj(path: &Path, bytes: &[u8]) -> Result<ObjData, String> {
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ..Default::default()
    };
    let no_materials = |_: &Path| Err(tobj::LoadError::OpenFileFailed);
    // tobj names no line: where a face is at fault, the file's own scan finds it.
    let at_fault = |e: &dyn std::fmt::Display| match face_fault(bytes) {
        Some(fault) => format!("OBJ file {}: {fault}", path.display()),
        None => format!("cannot read OBJ file {}: {e}", path.display()),
    };
    let (models, _materials) =
        tobj::load_obj_buf(&mut &bytes[..], &options, no_materials).map_err(|e| at_fault(&e))?;
    let mut data = ObjData {
        positions: Vec::new(),
        normals: Some(Vec::new()),
        uvs: Some(Vec::new()),
        triangles: Vec::new(),
    };
    for model in &models {
        let m = &model.mesh;
        let base = data.positions.len() as u32;
        data.positions.extend(
            m.positions
                .chunks_exact(3)
                .map(|p| DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64)),
        );
        // Smooth shading only when every model carries a normal per vertex.
        match (&mut data.normals, m.normals.len() == m.positions.len()) {
            (Some(normals), true) => normals.extend(
                m.normals
                    .chunks_exact(3)
                    .map(|n| DVec3::new(n[0] as f64, n[1] as f64, n[2] as f64)),
            ),
            _ => data.normals = None,
        }
        // Texture coordinates likewise: only when every model has one per vertex.
        match (
            &mut data.uvs,
            3 * m.texcoords.len() == 2 * m.positions.len(),
        ) {
            (Some(uvs), true) if !m.texcoords.is_empty() => uvs.extend(
                m.texcoords
                    .chunks_exact(2)
                    .map(|t| DVec2::new(t[0] as f64, t[1] as f64)),
            ),
            _ => data.uvs = None,
        }
        data.triangles.extend(
            m.indices
                .chunks_exact(3)
                .map(|t| [base + t[0], base + t[1], base + t[2]]),
        );
    }
    if data.triangles.is_empty() {
        return Err(format!("OBJ file {} has no faces", path.display()));
    }
    let count = data.positions.len();
    if data
        .triangles
        .iter()
        .flatten()
        .any(|&i| i as usize >= count)
    {
        return Err(at_fault(&"a face index out of range"));
    }
    if !data.positions.iter().all(|p| p.is_finite()) {
        return Err(format!(
            "OBJ file {} has a non-finite vertex position",
            path.display()
        ));
    }
    if data
        .uvs
        .as_ref()
        .is_some_and(|t| !t.iter().all(|t| t.is_finite()))
    {
        return Err(format!(
            "OBJ file {} has a non-finite texture coordinate",
            path.display()
        ));
    }
    if let Some(normals) = &data.normals {
        if !normals
            .iter()
            .all(|n| n.is_finite() && n.length_squared() > 0.0)
        {
            data.normals = None;
        }
    }
    Ok(data)
}

/// The first face line that names fewer than three vertices, or a position, texture or normal
/// index that no earlier `v`, `vt` or `vn` line defines (OBJ counts from 1, negative indices back
/// from the last), as "line L, column C: …".
fn face_fault(bytes: &[u8]) -> Option<String> {
    let text = String::from_utf8_lossy(bytes);
    let mut counts = [0i64; 3];
    for (l, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => counts[0] += 1,
            Some("vt") => counts[1] += 1,
            Some("vn") => counts[2] += 1,
            Some("f") => {
                let at = |word: &str| word.as_ptr() as usize - line.as_ptr() as usize + 1;
                let vertices: Vec<&str> = words.collect();
                if vertices.len() < 3 {
                    return Some(format!(
                        "line {}, column 1: a face of {} vertices, not at least 3",
                        l + 1,
                        vertices.len()
                    ));
                }
                for word in vertices {
                    for (k, index) in word.split('/').enumerate().take(3) {
                        if index.is_empty() && k > 0 {
                            continue;
                        }
                        // Where the word is "4" its index is too; an empty one names the word.
                        let index = if index.is_empty() { word } else { index };
                        let i: i64 = index.parse().unwrap_or(0);
                        let resolved = if i < 0 { counts[k] + i + 1 } else { i };
                        if resolved < 1 || resolved > counts[k] {
                            let kind = ["vertex", "texture coordinate", "normal"][k];
                            return Some(format!(
                                "line {}, column {}: face {kind} {index:?} is not one of the {} \
                                 defined before it",
                                l + 1,
                                at(index),
                                counts[k]
                            ));
                        }
                    }
                }
            }
            _ => {}
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_face_at_fault_is_found_by_its_line_and_column() {
        let obj = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1 2 3\nf 1//1 2//1  4//1\n";
        let e = face_fault(obj).unwrap();
        assert_eq!(
            e,
            "line 6, column 14: face vertex \"4\" is not one of the 3 defined before it"
        );
        let e = face_fault(b"v 0 0 0\nv 1 0 0\nf 1 2\n").unwrap();
        assert!(
            e.starts_with("line 3, column 1: a face of 2 vertices"),
            "{e}"
        );
        let e = face_fault(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1 2/1 3/1\n").unwrap();
        assert!(e.contains("face texture coordinate \"1\""), "{e}");
        // Negative controls: relative indices and a valid file are no fault.
        assert_eq!(face_fault(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\n"), None);
        assert_eq!(
            face_fault(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3/1\n"),
            None
        );
        // Through read_obj, whose error then names the file and the place.
        let Err(e) = read_obj(Path::new("m.obj"), b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n") else {
            panic!("an out-of-range face was read");
        };
        assert!(
            e.starts_with("OBJ file m.obj: line 4, column 7: face vertex"),
            "{e}"
        );
    }

    #[test]
    fn zero_area_triangles_are_dropped_and_counted() {
        let p = vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::X * 2.0];
        let (mesh, dropped) = build("m", p, None, None, vec![[0, 1, 2], [0, 1, 3], [2, 2, 1]]);
        assert_eq!(dropped, 2);
        assert_eq!(mesh.triangles, vec![[0, 1, 2]]);
        assert_eq!(mesh.bvh.len(), 1);
        assert_eq!(mesh.bvh[0].max, DVec3::new(1.0, 1.0, 0.0));
    }
}
