//! `[[objects]]`: each shape, its material and its placement; and `[[imports]]` of glTF files.

use crate::scene::parts::Parts;
use crate::scene::raw::*;
use crate::scene::{Instance, Shape, ShapeKind};
use glam::DVec3;
use std::collections::HashMap;
use toml::Spanned;

use super::context::{LoadResult, Loader};

impl Loader<'_> {
    pub(super) fn object(
        &self,
        o: &Spanned<RawObject>,
        material: u32,
        mesh_index: &HashMap<String, u32>,
    ) -> LoadResult<Instance> {
        let raw = o.get_ref();
        let kind = *raw.kind.get_ref();
        self.only_keys_of(kind, raw)?;
        let shape = match kind {
            ShapeKind::Sphere => self.sphere(o)?,
            ShapeKind::Box => self.cuboid(o)?,
            ShapeKind::Plane => self.plane(o)?,
            ShapeKind::Mesh => self.mesh_object(o, mesh_index)?,
        };
        let mut transform = self.transform(&raw.transform)?;
        let mut shape = shape;
        // A radius whose square overflows or underflows f64 in the intersection is moved into
        // the transform, the sphere made the unit one; other spheres keep theirs, and their bits.
        if let Shape::Sphere { center, radius } = shape {
            if !(1e-100..=1e100).contains(&radius) {
                let placed = transform.object_to_world()
                    * glam::DAffine3::from_translation(center)
                    * glam::DAffine3::from_scale(DVec3::splat(radius));
                let Ok(placed) = crate::scene::transform::Transform::new(placed) else {
                    return self.err(
                        o.span(),
                        format!(
                            "a sphere of radius {radius:e} under this transform passes f64's range"
                        ),
                    );
                };
                transform = placed;
                shape = Shape::Sphere {
                    center: DVec3::ZERO,
                    radius: 1.0,
                };
            }
        }
        Ok(Instance {
            shape,
            material,
            transform,
        })
    }

    /// The shape keys of the flat object table: those of another type are errors.
    fn only_keys_of(&self, kind: ShapeKind, raw: &RawObject) -> LoadResult<()> {
        let allowed: &[&str] = match kind {
            ShapeKind::Sphere => &["center", "radius"],
            ShapeKind::Box => &["min", "max"],
            ShapeKind::Plane => &["point", "normal"],
            ShapeKind::Mesh => &["mesh"],
        };
        let present = [
            ("center", raw.center.as_ref().map(|v| v.span())),
            ("radius", raw.radius.as_ref().map(|v| v.span())),
            ("min", raw.min.as_ref().map(|v| v.span())),
            ("max", raw.max.as_ref().map(|v| v.span())),
            ("point", raw.point.as_ref().map(|v| v.span())),
            ("normal", raw.normal.as_ref().map(|v| v.span())),
            ("mesh", raw.mesh.as_ref().map(|v| v.span())),
        ];
        for (key, span) in present {
            if let Some(span) = span.filter(|_| !allowed.contains(&key)) {
                return self.err(
                    span,
                    format!("key `{key}` does not belong to a {}", kind.name()),
                );
            }
        }
        Ok(())
    }

    /// The object's required key, or the error that names it.
    fn required<'r, T>(
        &self,
        o: &Spanned<RawObject>,
        value: &'r Option<Spanned<T>>,
        key: &str,
    ) -> LoadResult<&'r Spanned<T>> {
        value.as_ref().map_or_else(
            || {
                let kind = o.get_ref().kind.get_ref().name();
                self.err(o.span(), format!("{kind} needs `{key}`"))
            },
            Ok,
        )
    }

    fn sphere(&self, o: &Spanned<RawObject>) -> LoadResult<Shape> {
        let raw = o.get_ref();
        let center = self.vec3(self.required(o, &raw.center, "center")?, "center")?;
        let r = self.required(o, &raw.radius, "radius")?;
        let radius = self.finite(r, "radius")?;
        if radius <= 0.0 {
            return self.err(r.span(), "radius must be positive");
        }
        Ok(Shape::Sphere { center, radius })
    }

    /// A `box` (named so because `box` is a Rust keyword).
    fn cuboid(&self, o: &Spanned<RawObject>) -> LoadResult<Shape> {
        let raw = o.get_ref();
        let lo = self.required(o, &raw.min, "min")?;
        let hi = self.required(o, &raw.max, "max")?;
        let (min, max) = (self.vec3(lo, "min")?, self.vec3(hi, "max")?);
        if !min.cmplt(max).all() {
            return self.err(lo.span(), "box min must be less than max on every axis");
        }
        Ok(Shape::Box { min, max })
    }

    fn plane(&self, o: &Spanned<RawObject>) -> LoadResult<Shape> {
        let raw = o.get_ref();
        let point = self.vec3(self.required(o, &raw.point, "point")?, "point")?;
        let n = self.required(o, &raw.normal, "normal")?;
        let Some(normal) = crate::geometry::unit(self.vec3(n, "normal")?) else {
            return self.err(n.span(), "plane normal must be non-zero");
        };
        Ok(Shape::Plane { point, normal })
    }

    fn mesh_object(
        &self,
        o: &Spanned<RawObject>,
        mesh_index: &HashMap<String, u32>,
    ) -> LoadResult<Shape> {
        let name = self.required(o, &o.get_ref().mesh, "mesh")?;
        match mesh_index.get(name.get_ref()) {
            Some(&mesh) => Ok(Shape::Mesh { mesh }),
            None => self.err(name.span(), format!("unknown mesh {:?}", name.get_ref())),
        }
    }

    /// `[[imports]]`: a glTF file's meshes, materials and lights appended, placed by `transform`
    /// (its cameras are not used: the scene file has its own).
    pub(super) fn import(
        &mut self,
        import: &Spanned<RawImport>,
        parts: &mut Parts,
    ) -> LoadResult<()> {
        let raw = import.get_ref();
        let placement = self.transform(&raw.transform)?;
        let path = self.named_file(&raw.file)?;
        // Read by its contents (a .vrm is a GLB); only an OBJ file is told by its name.
        if (path.extension()).is_some_and(|e| e.eq_ignore_ascii_case("obj")) {
            return self.err(
                raw.file.span(),
                format!(
                    "{}: `[[imports]]` take glTF files (.glb, .gltf); an OBJ file is a mesh: `[meshes.NAME] file = ...`",
                    raw.file.get_ref()
                ),
            );
        }
        let mut warnings = Vec::new();
        let first_mesh = parts.meshes.len();
        let imported = crate::scene::gltf::import(
            &path,
            &placement.object_to_world(),
            parts,
            &mut warnings,
            &mut self.sources,
            &mut self.imports,
        );
        self.warn_at(raw.file.span(), warnings);
        let place = self.place(raw.file.span());
        for mesh in &mut parts.meshes[first_mesh..] {
            mesh.place = Some(place);
        }
        imported.map(|_camera| ()).or_else(|e| {
            // A located error (the JSON's) names the glTF file and its place in it; the others
            // name the file already.
            let message = match e.location {
                Some((l, c)) => format!("{}:{l}:{c}: {}", path.display(), e.message),
                None => e.message,
            };
            self.err(raw.file.span(), message)
        })
    }
}
