//! One glTF primitive's triangles, read in f64 with its morph targets blended.

use super::bytes::Bytes;
use super::material::{colour_texture, colour_uvs};
use crate::scene::{mesh, Mesh};
use glam::{DVec2, DVec3};
use gltf::mesh::Mode;

/// Whether a primitive is of triangles (a list, strip or fan), not points or lines.
pub(super) fn is_triangles(p: &gltf::Primitive) -> bool {
    matches!(
        p.mode(),
        Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
    )
}

/// A primitive of triangles as a traco mesh, blended by `weights`, its vertices' numbers from
/// `buffers`; None where no triangle has area (warned). `morphed` counts what the meshes of
/// morph weights hold so far (nodes of one mesh with different weights each make a copy), and
/// refuses what would outgrow memory. Errors name `file`, the mesh and the primitive. Its
/// accessors are of the types its reader takes (`check_types`, for the scene's meshes first).
pub(super) fn read(
    file: &str,
    mesh: &gltf::Mesh,
    p: &gltf::Primitive,
    weights: &[f32],
    buffers: &[Bytes],
    morphed: &mut u64,
    warnings: &mut Vec<String>,
) -> Result<Option<Mesh>, String> {
    let label = mesh_label(mesh);
    let name = format!("{file}#{label}.{}", p.index());
    let mode = p.mode();
    let bad = |what: &str| fault(file, mesh, p, what);
    let reader = p.reader(|b| buffers.get(b.index()).map(|d| &d.data[..]));
    let mut positions: Vec<DVec3> = reader
        .read_positions()
        .ok_or_else(|| {
            bad("no POSITION, or its accessor has neither a buffer view nor sparse values")
        })?
        .map(|p| DVec3::from_array(p.map(f64::from)))
        .collect();
    if !positions.iter().all(|p| p.is_finite()) {
        return Err(bad("a non-finite position"));
    }
    let count = positions.len();
    let mut normals: Option<Vec<DVec3>> = reader.read_normals().map(|n| {
        n.map(|n| DVec3::from_array(n.map(f64::from)))
            .collect::<Vec<_>>()
    });
    if normals
        .as_ref()
        .is_some_and(|n| n.len() != count || !n.iter().all(|n| n.is_finite()))
    {
        return Err(bad("NORMAL is not one finite vector per vertex"));
    }
    // Each weighted target adds its displacements, in f64: w₀·Δ₀ + w₁·Δ₁ + … (glTF 2.0,
    // 3.7.2.2); a weight the node or mesh does not give is 0, as are targets' tangents,
    // which traco does not use.
    for (k, (dp, dn, _)) in reader.read_morph_targets().enumerate() {
        let w = weights.get(k).map_or(0.0, |&w| w as f64);
        if w == 0.0 {
            continue;
        }
        let add = |to: &mut [DVec3], d: Vec<[f32; 3]>, what: &str| {
            if d.len() != count {
                return Err(bad(&format!(
                    "morph target {k}'s {what} has {} values for {count} vertices",
                    d.len()
                )));
            }
            for (v, d) in to.iter_mut().zip(d) {
                *v += w * DVec3::from_array(d.map(f64::from));
            }
            Ok(())
        };
        if let Some(dp) = dp {
            add(&mut positions, dp.collect(), "POSITION")?;
        }
        if let (Some(n), Some(dn)) = (normals.as_mut(), dn) {
            add(n, dn.collect(), "NORMAL")?;
        }
    }
    if !positions.iter().all(|p| p.is_finite()) {
        return Err(bad("a non-finite position once morphed"));
    }
    // The base colour texture's KHR_texture_transform, in glTF's uv space: T·R·S (scale
    // first, then a turn by `rotation` as the extension's example reads it, then the
    // offset), before traco's flip of v. Only where it reads TEXCOORD_0: an exporter may
    // give the extension the set without the transform and the texture the set with it.
    let uv_map = colour_texture(&p.material())
        .map(|i| colour_uvs(&i))
        .and_then(|(set, transform)| transform.filter(|_| set == 0))
        .map(|t| {
            let [ox, oy] = t.offset().map(f64::from);
            let [sx, sy] = t.scale().map(f64::from);
            glam::DAffine2::from_scale_angle_translation(
                DVec2::new(sx, sy),
                -(t.rotation() as f64),
                DVec2::new(ox, oy),
            )
        });
    let uvs: Option<Vec<DVec2>> = match reader.read_tex_coords(0) {
        None => None,
        Some(t) => {
            // glTF's v runs down the image, traco's up (v = 1 is the top row).
            let t: Vec<DVec2> = t
                .into_f32()
                .map(|[u, v]| {
                    let uv = DVec2::new(u as f64, v as f64);
                    let uv = uv_map.map_or(uv, |m| m.transform_point2(uv));
                    DVec2::new(uv.x, 1.0 - uv.y)
                })
                .collect();
            if t.len() != count {
                return Err(bad("TEXCOORD_0 is not one pair per vertex"));
            }
            if !t.iter().all(|t| t.is_finite()) {
                return Err(bad(match uv_map {
                        Some(_) => "TEXCOORD_0 is not finite under its base colour texture's KHR_texture_transform",
                        None => "TEXCOORD_0 is not one finite pair per vertex",
                    }));
            }
            Some(t)
        }
    };
    let indices: Vec<u32> = match reader.read_indices() {
        Some(i) => i.into_u32().collect(),
        None => (0..count as u32).collect(),
    };
    if let Some(i) = indices.iter().find(|&&i| i as usize >= count) {
        return Err(bad(&format!("index {i} out of range ({count} vertices)")));
    }
    let triangles: Vec<[u32; 3]> = match mode {
        Mode::TriangleStrip => (0..indices.len().saturating_sub(2))
            .map(|k| {
                let (a, b, c) = (indices[k], indices[k + 1], indices[k + 2]);
                // Every other triangle of a strip is wound the other way.
                if k % 2 == 0 {
                    [a, b, c]
                } else {
                    [b, a, c]
                }
            })
            .collect(),
        Mode::TriangleFan => (1..indices.len().saturating_sub(1))
            .map(|k| [indices[0], indices[k], indices[k + 1]])
            .collect(),
        _ => {
            if !indices.len().is_multiple_of(3) {
                let (n, left) = (indices.len(), indices.len() % 3);
                warnings.push(format!(
                    "mesh {}, primitive {}: {n} {} for a triangle list, not a multiple of 3: {} ignored",
                    mesh_said(mesh),
                    p.index(),
                    if n == 1 { "vertex" } else { "vertices" },
                    if left == 1 { "the last one is" } else { "the last two are" }
                ));
            }
            indices
                .chunks_exact(3)
                .map(|t| [t[0], t[1], t[2]])
                .collect()
        }
    };
    if weights.iter().any(|&w| w != 0.0) {
        // 171 bytes a triangle at peak for a 10-million-triangle mesh (docs/BENCHMARKS.md),
        // its vertices' f64 data beside them; asked of the allocator twice over, for
        // the render still to come.
        let bytes = triangles.len() as u64 * 171 + count as u64 * 64;
        *morphed = morphed.saturating_add(bytes);
        if !crate::files::can_allocate(morphed.saturating_mul(2)) {
            return Err(bad(&format!(
                    "the shapes its nodes' morph weights make, one mesh for each set of weights, need about {} together, which this machine cannot allocate",
                    crate::files::gib(*morphed)
                )));
        }
    }
    let (built, cleaned) = mesh::build(&name, positions, normals, uvs, triangles);
    warnings.extend(cleaned.warnings(&name));
    if built.triangles().is_empty() {
        warnings.push(format!(
            "mesh {name:?} has no triangle of non-zero, finite area: skipped"
        ));
        return Ok(None);
    }
    Ok(Some(built))
}

/// A fault of primitive `p` of `mesh` in `file`, as messages name it.
fn fault(file: &str, mesh: &gltf::Mesh, p: &gltf::Primitive, what: &str) -> String {
    format!("{file}: {}", at_primitive(mesh, p, what))
}

/// A fault of primitive `p` of `mesh`, the file aside.
fn at_primitive(mesh: &gltf::Mesh, p: &gltf::Primitive, what: &str) -> String {
    format!("mesh {}, primitive {}: {what}", mesh_said(mesh), p.index())
}

/// `check_accessors` for every primitive of triangles of the meshes the scene rendered uses
/// (`used`; the types of others traco never reads): the first fault, named as `read` would
/// but for the file, and the JSON path of its primitive, where the caller places it.
pub(super) fn check_types(
    doc: &gltf::Document,
    used: &std::collections::HashSet<usize>,
) -> Result<(), (String, String)> {
    for mesh in doc.meshes().filter(|m| used.contains(&m.index())) {
        for p in mesh.primitives().filter(is_triangles) {
            check_accessors(&p).map_err(|what| {
                let path = format!("meshes[{}].primitives[{}]", mesh.index(), p.index());
                (at_primitive(&mesh, &p, &what), path)
            })?;
        }
    }
    Ok(())
}

/// The accessors a primitive's reader would take on trust: each of the type the reader
/// expects (the `gltf` crate panics on others); their extents and sparse parts are checked for
/// the whole file by `bytes`.
fn check_accessors(p: &gltf::Primitive) -> Result<(), String> {
    use gltf::accessor::{DataType, Dimensions};
    use gltf::mesh::Semantic;
    let check = |what: &str, a: &gltf::Accessor, types: &[DataType], dims: Dimensions| {
        if !types.contains(&a.data_type()) || a.dimensions() != dims {
            // In the format's own words: "a VEC2 of FLOAT, not a VEC3 of FLOAT".
            let names: Vec<&str> = types.iter().map(|&t| component_name(t)).collect();
            let wanted = match names.split_last() {
                Some((last, rest)) if !rest.is_empty() => format!("{} or {last}", rest.join(", ")),
                _ => names.join(""),
            };
            return Err(format!(
                "{what} is a {} of {}, not a {} of {}",
                dimensions_name(a.dimensions()),
                component_name(a.data_type()),
                dimensions_name(dims),
                wanted
            ));
        }
        Ok(())
    };
    for (semantic, a) in p.attributes() {
        match semantic {
            Semantic::Positions => check("POSITION", &a, &[DataType::F32], Dimensions::Vec3)?,
            Semantic::Normals => check("NORMAL", &a, &[DataType::F32], Dimensions::Vec3)?,
            Semantic::TexCoords(0) => check(
                "TEXCOORD_0",
                &a,
                &[DataType::F32, DataType::U8, DataType::U16],
                Dimensions::Vec2,
            )?,
            _ => {}
        }
    }
    for (k, t) in p.morph_targets().enumerate() {
        let parts = [
            (t.positions(), "POSITION"),
            (t.normals(), "NORMAL"),
            (t.tangents(), "TANGENT"),
        ];
        for (a, what) in parts {
            if let Some(a) = a {
                check(
                    &format!("morph target {k}'s {what}"),
                    &a,
                    &[DataType::F32],
                    Dimensions::Vec3,
                )?;
            }
        }
    }
    if let Some(a) = p.indices() {
        check(
            "the indices accessor",
            &a,
            &[DataType::U8, DataType::U16, DataType::U32],
            Dimensions::Scalar,
        )?;
    }
    Ok(())
}

/// A componentType as glTF names it.
fn component_name(t: gltf::accessor::DataType) -> &'static str {
    use gltf::accessor::DataType::*;
    match t {
        I8 => "BYTE",
        U8 => "UNSIGNED_BYTE",
        I16 => "SHORT",
        U16 => "UNSIGNED_SHORT",
        U32 => "UNSIGNED_INT",
        F32 => "FLOAT",
    }
}

/// An accessor's type as glTF names it.
fn dimensions_name(d: gltf::accessor::Dimensions) -> &'static str {
    use gltf::accessor::Dimensions::*;
    match d {
        Scalar => "SCALAR",
        Vec2 => "VEC2",
        Vec3 => "VEC3",
        Vec4 => "VEC4",
        Mat2 => "MAT2",
        Mat3 => "MAT3",
        Mat4 => "MAT4",
    }
}

/// A mesh's part of its primitives' mesh names (`file#label.primitive`): its name, else its
/// index.
pub(super) fn mesh_label(mesh: &gltf::Mesh) -> String {
    mesh.name()
        .map_or_else(|| mesh.index().to_string(), str::to_string)
}

/// The mesh as messages name it: its name quoted (so that a mesh named "3" is not mesh 3), or
/// its index.
pub(super) fn mesh_said(mesh: &gltf::Mesh) -> String {
    match mesh.name() {
        Some(n) => format!("{n:?}"),
        None => mesh.index().to_string(),
    }
}
