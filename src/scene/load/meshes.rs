//! `[meshes.NAME]`: procedural, OBJ or inline meshes, checked and built.

use crate::scene::raw::*;
use crate::scene::{mesh, obj, procedural, Mesh};
use glam::{DVec2, DVec3};
use std::path::PathBuf;
use toml::Spanned;

use super::context::{LoadResult, Loader};

/// A mesh's positions, optional normals and texture coordinates, and triangles, from whichever
/// source it names.
type MeshData = (
    Vec<DVec3>,
    Option<Vec<DVec3>>,
    Option<Vec<DVec2>>,
    Vec<[u32; 3]>,
);

impl Loader<'_> {
    pub(super) fn mesh(
        &mut self,
        name: &Spanned<String>,
        m: &Spanned<RawMesh>,
    ) -> LoadResult<Mesh> {
        let raw = m.get_ref();
        if let Some(smooth) = &raw.smooth {
            if raw.icosphere.is_none() && raw.torus.is_none() {
                return self.err(smooth.span(), "`smooth` belongs to `icosphere` or `torus`");
            }
        }
        if let Some(uvs) = &raw.uvs {
            if raw.positions.is_none() {
                return self.err(uvs.span(), "`uvs` belongs to `positions` and `triangles`");
            }
        }
        let (positions, normals, uvs, triangles) = match (&raw.file, &raw.positions, &raw.triangles)
        {
            _ if raw.icosphere.is_some() || raw.torus.is_some() => self.procedural_mesh(raw)?,
            (Some(file), None, None) => self.obj_mesh(file, raw)?,
            (None, Some(positions), Some(triangles)) => {
                self.inline_mesh(positions, triangles, raw)?
            }
            _ => {
                return self.err(
                    m.span(),
                    format!(
                        "mesh {:?} needs exactly one of `file`, `icosphere`, `torus`, or both `positions` and `triangles`",
                        name.get_ref()
                    ),
                )
            }
        };
        // An OBJ mesh's faults of its triangles are its file's: named as the OBJ reader names it.
        let file = raw.file.as_ref().map(|f| self.base_dir.join(f.get_ref()));
        self.finish_mesh(name, file.as_deref(), positions, normals, uvs, triangles)
    }

    /// `icosphere = N` or `torus = [ring, tube]`, with `smooth`, and no other source.
    fn procedural_mesh(&self, raw: &RawMesh) -> LoadResult<MeshData> {
        // The second source given is the error.
        let sources = [
            raw.icosphere.as_ref().map(|v| v.span()),
            raw.torus.as_ref().map(|v| v.span()),
            raw.file.as_ref().map(|v| v.span()),
            raw.positions.as_ref().map(|v| v.span()),
            raw.triangles.as_ref().map(|v| v.span()),
            raw.normals.as_ref().map(|v| v.span()),
        ];
        let mut given: Vec<_> = sources.into_iter().flatten().collect();
        given.sort_by_key(|span| span.start);
        if let Some(span) = given.into_iter().nth(1) {
            return self.err(
                span,
                "a mesh is either `icosphere`, `torus`, `file` or `positions` and `triangles`",
            );
        }
        let smooth = raw.smooth.as_ref().is_some_and(|v| *v.get_ref());
        let data = match &raw.torus {
            Some(t) => {
                let [ring, tube] = t.get_ref().0;
                let max = procedural::MAX_TORUS_TRIANGLES as i64;
                if ring < 3 || tube < 3 || ring.saturating_mul(tube) > max / 2 {
                    return self.err(
                        t.span(),
                        format!(
                            "torus = [ring, tube] needs both at least 3 and 2·ring·tube at most {max}"
                        ),
                    );
                }
                // A line of the scene may ask for 16 million triangles: their mesh and its BVH
                // are asked of the allocator first, as a decoded texture is.
                let triangles = 2 * (ring * tube) as u64;
                let need = triangles * procedural::BUILD_BYTES_PER_TRIANGLE;
                if !crate::files::can_allocate(need) {
                    return self.err(
                        t.span(),
                        format!(
                            "its {triangles} triangles need about {} to build, which this \
                             machine cannot allocate",
                            crate::files::gib(need)
                        ),
                    );
                }
                procedural::torus(ring as u32, tube as u32, smooth)
            }
            None => {
                let max = procedural::MAX_ICOSPHERE_SUBDIVISIONS as i64;
                let n = self.int_in(&raw.icosphere, "icosphere subdivisions", 0, max, 0)?;
                procedural::icosphere(n, smooth)
            }
        };
        Ok((data.positions, data.normals, None, data.triangles))
    }

    /// `file = "x.obj"`, relative to the scene's directory; its normals come from the file.
    fn obj_mesh(&mut self, file: &Spanned<String>, raw: &RawMesh) -> LoadResult<MeshData> {
        if let Some(n) = &raw.normals {
            return self.err(
                n.span(),
                "normals come from the OBJ file when `file` is given",
            );
        }
        let path: PathBuf = self.named_file(file)?;
        if crate::scene::gltf::is_gltf(&path) {
            return self.err(
                file.span(),
                format!(
                    "{}: a mesh's `file` is an OBJ file; a glTF file goes in `[[imports]] file = ...`",
                    file.get_ref()
                ),
            );
        }
        let bytes = crate::files::read_file(&path).or_else(|e| {
            self.err(
                file.span(),
                format!("cannot read OBJ file {}: {e}", path.display()),
            )
        })?;
        self.sources.read(&path, &bytes);
        let (data, warnings) =
            obj::read_obj(&path, &bytes).or_else(|e| self.err(file.span(), e))?;
        self.warn_at(file.span(), warnings);
        Ok((data.positions, data.normals, data.uvs, data.triangles))
    }

    /// `positions`, `triangles` and optional `normals` written in the scene file.
    fn inline_mesh(
        &self,
        positions: &Spanned<Vec<Spanned<Vec3>>>,
        triangles: &Spanned<Vec<Spanned<Exact<i64, 3>>>>,
        raw: &RawMesh,
    ) -> LoadResult<MeshData> {
        let p = positions
            .get_ref()
            .iter()
            .map(|p| self.vec3(p, "mesh position"))
            .collect::<LoadResult<Vec<_>>>()?;
        let mut t = Vec::with_capacity(triangles.get_ref().len());
        for tri in triangles.get_ref() {
            let idx = tri.get_ref();
            if let Some(bad) = idx.iter().find(|&&i| i < 0 || i as usize >= p.len()) {
                return self.err(
                    tri.span(),
                    format!(
                        "triangle index {bad} out of range (the mesh has {} positions)",
                        p.len()
                    ),
                );
            }
            t.push(idx.map(|i| i as u32));
        }
        let uvs = match &raw.uvs {
            None => None,
            Some(uvs) => {
                if uvs.get_ref().len() != p.len() {
                    return self.err(uvs.span(), per_position(p.len(), uvs.get_ref().len(), "uv"));
                }
                let mut out = Vec::with_capacity(p.len());
                for uv in uvs.get_ref() {
                    let [u, v] = uv.get_ref().0;
                    if !(u.is_finite() && v.is_finite()) {
                        return self.err(uv.span(), "mesh uv must be two finite numbers");
                    }
                    out.push(DVec2::new(u, v));
                }
                Some(out)
            }
        };
        let Some(normals) = &raw.normals else {
            return Ok((p, None, uvs, t));
        };
        if normals.get_ref().len() != p.len() {
            return self.err(
                normals.span(),
                per_position(p.len(), normals.get_ref().len(), "normal"),
            );
        }
        let mut n = Vec::with_capacity(p.len());
        for v in normals.get_ref() {
            let x = self.vec3(v, "mesh normal")?;
            if crate::geometry::unit(x).is_none() {
                return self.err(v.span(), "mesh normal must be non-zero");
            }
            n.push(x);
        }
        Ok((p, Some(n), uvs, t))
    }

    fn finish_mesh(
        &mut self,
        name: &Spanned<String>,
        file: Option<&std::path::Path>,
        positions: Vec<DVec3>,
        normals: Option<Vec<DVec3>>,
        uvs: Option<Vec<DVec2>>,
        triangles: Vec<[u32; 3]>,
    ) -> LoadResult<Mesh> {
        let from = file.map_or(String::new(), |f| {
            format!(" (from OBJ file {})", f.display())
        });
        if triangles.is_empty() {
            return self.err(
                name.span(),
                format!("mesh {:?}{from} has no triangles", name.get_ref()),
            );
        }
        let (mut mesh, cleaned) = mesh::build(name.get_ref(), positions, normals, uvs, triangles);
        mesh.place = Some(self.place(name.span()));
        self.warn_at(name.span(), cleaned.warnings(name.get_ref()));
        if mesh.triangles().is_empty() {
            return self.err(
                name.span(),
                format!(
                    "mesh {:?}{from} has no triangle of non-zero, finite area{}",
                    name.get_ref(),
                    if cleaned.underflowed > 0 {
                        format!(" f64 can intersect ({})", mesh::UNDERFLOW_HINT)
                    } else {
                        String::new()
                    }
                ),
            );
        }
        Ok(mesh)
    }
}

/// A mesh's list of `noun`s that is not one for every position.
fn per_position(positions: usize, n: usize, noun: &str) -> String {
    let plural = |k: usize| if k == 1 { "" } else { "s" };
    format!(
        "mesh has {positions} position{} but {n} {noun}{}: one for every position",
        plural(positions),
        plural(n)
    )
}
