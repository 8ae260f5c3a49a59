//! Triangle meshes: inline arrays or OBJ files, cleaned of zero-area triangles and zero normals.

use super::Mesh;
use crate::geometry::Aabb;
use glam::{DVec2, DVec3};
use std::path::Path;

/// What `build` changed in a mesh, for the loader's warnings.
#[derive(Debug, Default, PartialEq, Eq)]
pub struct Cleaned {
    /// Zero-area triangles dropped.
    pub dropped: usize,
    /// Triangles dropped because their area overflows f64 (vertices near 1e154 apart).
    pub overflowed: usize,
    /// Zero-length vertex normals replaced by their faces' normal.
    pub repaired_normals: usize,
}

impl Cleaned {
    /// One line for each kind of change made to the mesh `name`.
    pub fn warnings(&self, name: &str) -> Vec<String> {
        let mut out = Vec::new();
        if self.dropped > 0 {
            out.push(format!(
                "mesh \"{name}\": dropped {} zero-area triangle(s)",
                self.dropped
            ));
        }
        if self.overflowed > 0 {
            out.push(format!(
                "mesh \"{name}\": dropped {} triangle(s) whose area overflows f64",
                self.overflowed
            ));
        }
        if self.repaired_normals > 0 {
            out.push(format!(
                "mesh \"{name}\": {} zero-length vertex normal(s) replaced by their faces' normal",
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
    let (mut dropped, mut overflowed) = (0, 0);
    let triangles: Vec<[u32; 3]> = triangles
        .into_iter()
        .filter(|t| {
            let [a, b, c] = t.map(|i| positions[i as usize]);
            let n = (b - a).cross(c - a);
            if !n.is_finite() {
                overflowed += 1;
            } else if n.length_squared() == 0.0 {
                dropped += 1;
            } else {
                return true;
            }
            false
        })
        .collect();
    let (normals, repaired_normals) = match normals {
        Some(n) => {
            let (n, repaired) = repaired_normals(&positions, &triangles, n);
            (Some(n), repaired)
        }
        None => (None, 0),
    };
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
    (
        mesh,
        Cleaned {
            dropped,
            overflowed,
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
    // tobj names no line: where a line is at fault, the file's own scan finds it.
    let at_fault = |e: &dyn std::fmt::Display| match obj_fault(bytes) {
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
    // Where a file defines no texture coordinate or no normal at all, tobj drops the faces'
    // indices of them without a word; the file's own scan names the first.
    if names_undefined(bytes) {
        if let Some(fault) = obj_fault(bytes) {
            return Err(format!("OBJ file {}: {fault}", path.display()));
        }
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
    if data
        .normals
        .as_ref()
        .is_some_and(|n| !n.iter().all(|n| n.is_finite()))
    {
        return Err(format!(
            "OBJ file {} has a non-finite vertex normal",
            path.display()
        ));
    }
    Ok(data)
}

/// Whether a face names a texture coordinate where the file defines none, or a normal where it
/// defines none: a scan of the lines' first words and the faces' slashes, no numbers parsed.
fn names_undefined(bytes: &[u8]) -> bool {
    let (mut defines, mut names) = ([false; 2], [false; 2]);
    for line in bytes.split(|&b| b == b'\n') {
        let mut words = line
            .split(|b| b.is_ascii_whitespace())
            .filter(|w| !w.is_empty());
        match words.next() {
            Some(b"vt") => defines[0] = true,
            Some(b"vn") => defines[1] = true,
            Some(b"f") => {
                for word in words.take_while(|w| w[0] != b'#') {
                    let mut fields = word.split(|&b| b == b'/').skip(1);
                    names[0] |= fields.next().is_some_and(|f| !f.is_empty());
                    names[1] |= fields.next().is_some_and(|f| !f.is_empty());
                }
            }
            _ => {}
        }
    }
    (names[0] && !defines[0]) || (names[1] && !defines[1])
}

/// The first line at fault, as "line L, column C: …": bytes that are not UTF-8; a `v`, `vt` or
/// `vn` line with a word that is no number or too few numbers; a face line that names fewer
/// than three vertices, or a position, texture or normal index that no earlier `v`, `vt` or
/// `vn` line defines (OBJ counts from 1, negative indices back from the last).
fn obj_fault(bytes: &[u8]) -> Option<String> {
    let text = match std::str::from_utf8(bytes) {
        Ok(text) => text,
        Err(e) => {
            let before = std::str::from_utf8(&bytes[..e.valid_up_to()]).expect("valid up to there");
            let (line, column) = super::line_column(before, before.len());
            return Some(format!("line {line}, column {column}: not UTF-8 text"));
        }
    };
    let mut counts = [0i64; 3];
    for (l, line) in text.lines().enumerate() {
        let at = |word: &str| word.as_ptr() as usize - line.as_ptr() as usize + 1;
        // A comment ends the line's words.
        let mut words = line.split('#').next().unwrap_or("").split_whitespace();
        let first = words.next();
        if let Some(k) = ["v", "vt", "vn"].iter().position(|&w| Some(w) == first) {
            let kind = ["position", "texture coordinate", "normal"][k];
            let numbers: Vec<&str> = words.collect();
            if let Some(word) = numbers.iter().find(|w| w.parse::<f64>().is_err()) {
                return Some(format!(
                    "line {}, column {}: {kind} {word:?} is not a number",
                    l + 1,
                    at(word)
                ));
            }
            let least = [3, 1, 3][k];
            if numbers.len() < least {
                return Some(format!(
                    "line {}, column 1: a {kind} of {} numbers, not at least {least}",
                    l + 1,
                    numbers.len()
                ));
            }
            counts[k] += 1;
            continue;
        }
        if first != Some("f") {
            continue;
        }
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
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_obj_line_at_fault_is_found_by_its_line_and_column() {
        let obj = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1 2 3\nf 1//1 2//1  4//1\n";
        let e = obj_fault(obj).unwrap();
        assert_eq!(
            e,
            "line 6, column 14: face vertex \"4\" is not one of the 3 defined before it"
        );
        let e = obj_fault(b"v 0 0 0\nv 1 0 0\nf 1 2\n").unwrap();
        assert!(
            e.starts_with("line 3, column 1: a face of 2 vertices"),
            "{e}"
        );
        let e = obj_fault(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1 2/1 3/1\n").unwrap();
        assert!(e.contains("face texture coordinate \"1\""), "{e}");
        // Negative controls: relative indices and a valid file are no fault.
        assert_eq!(obj_fault(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\n"), None);
        assert_eq!(
            obj_fault(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3/1\n"),
            None
        );
        // Indices of texture coordinates or normals in a file that defines none: tobj drops
        // them, the scan refuses them; the same faces with a normal defined are read.
        for (face, at) in [
            ("1//7 2//7 3//7", "column 6: face normal \"7\""),
            ("1/5 2/5 3/5", "column 5: face texture coordinate \"5\""),
        ] {
            let obj = format!("v 0 0 0\nv 1 0 0\nv 0 1 0\nf {face}\n");
            let Err(e) = read_obj(Path::new("m.obj"), obj.as_bytes()) else {
                panic!("{face}: read");
            };
            let want =
                format!("OBJ file m.obj: line 4, {at} is not one of the 0 defined before it");
            assert_eq!(e, want);
        }
        assert!(!names_undefined(
            b"vn 0 0 1\nf 1//1 2//1 3//1\nvt 0 0\nf 1/1 2/1 3/1 # 4/4\n"
        ));
        let ok = read_obj(
            Path::new("m.obj"),
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1\n",
        );
        assert!(ok.is_ok_and(|d| d.normals.is_some()));
        // A number that is none, too few numbers, bytes that are not text.
        let e = obj_fault(b"v 0 0 0\nv 0 0 zz\n").unwrap();
        assert_eq!(e, "line 2, column 7: position \"zz\" is not a number");
        let e = obj_fault(b"v 0 0 0\nvn 0 1\n").unwrap();
        assert_eq!(e, "line 2, column 1: a normal of 2 numbers, not at least 3");
        let e = obj_fault(b"v 0 0 0\nv 1 \xff 0\n").unwrap();
        assert_eq!(e, "line 2, column 5: not UTF-8 text");
        // Negative controls: a comment after the numbers, exponents and signs are no fault.
        assert_eq!(obj_fault(b"v 1e3 -2 +0.5 # a note\nvt 0.5\n"), None);
        let Err(e) = read_obj(Path::new("m.obj"), b"v 0 0 0\nv 0 0 zz\n") else {
            panic!("a position that is no number was read");
        };
        assert!(
            e.starts_with("OBJ file m.obj: line 2, column 7: position"),
            "{e}"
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

    #[test]
    fn an_obj_zero_normal_keeps_the_mesh_smooth_and_a_non_finite_one_is_refused() {
        let obj = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 0\nvn 0 0 1\nf 1//1 2//2 3//2\n";
        let data = read_obj(Path::new("m.obj"), obj).unwrap();
        assert_eq!(data.normals.as_ref().map(Vec::len), Some(3));
        let obj = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvn nan 0 0\nvn 0 0 1\nf 1//1 2//2 3//2\n";
        let Err(e) = read_obj(Path::new("m.obj"), obj) else {
            panic!("a non-finite normal was read");
        };
        assert_eq!(e, "OBJ file m.obj has a non-finite vertex normal");
    }
}
