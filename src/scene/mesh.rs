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
    let (models, _materials) = tobj::load_obj_buf(&mut &bytes[..], &options, no_materials)
        .map_err(|e| format!("cannot read OBJ file {}: {e}", path.display()))?;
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
        return Err(format!(
            "OBJ file {} has a face index out of range",
            path.display()
        ));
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

#[cfg(test)]
mod tests {
    use super::*;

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
