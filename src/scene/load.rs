//! Reads a scene file, validates every rule of the format, and builds the scene model.

use super::gltf::Parts;
use super::raw::*;
use super::texture::{self, Filter, Image, Mapping, Texture, TextureKind, TextureType, Wrap};
use super::transform::{self, Transform, Unplaceable};
use super::{
    check_settings, mesh, procedural, Camera, Falloff, FovAxis, Instance, Light, Material, Mesh,
    RenderSettings, Scene, SceneError, Shape, ShapeKind, MAX_IMAGE_SIDE, MAX_RADIANCE,
    MAX_RAY_DEPTH, MAX_SAMPLES,
};
use glam::{DVec2, DVec3};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// A scene file, or a glTF file (`.glb`, `.gltf`) as a scene of its own.
pub fn load_file(path: &Path) -> Result<Scene, SceneError> {
    if super::gltf::is_gltf(path) {
        return super::gltf::load(path);
    }
    // A mesh or an image given as the scene would be read as TOML and fail on its first line
    // with a TOML message; say what it is instead.
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let what = match ext.as_deref() {
        Some("obj" | "mtl") => Some("a mesh, which a scene names in a [meshes.NAME]"),
        Some("png" | "jpg" | "jpeg" | "exr" | "hdr" | "tga" | "bmp" | "webp") => {
            Some("an image, which a scene names in a [textures.NAME]")
        }
        _ => None,
    };
    if let Some(what) = what {
        return Err(SceneError::new(
            path,
            format!("not a scene (.toml, .glb or .gltf) but {what}"),
        ));
    }
    let text = crate::files::read_file(path)
        .and_then(|b| String::from_utf8(b).map_err(std::io::Error::other))
        .map_err(|e| SceneError::new(path, format!("cannot read scene: {e}")))?;
    let base = path.parent().unwrap_or(Path::new(".")).to_path_buf();
    load_str(&text, path, &base)
}

/// `file` names the scene in messages; OBJ paths are resolved against `base_dir`.
pub fn load_str(text: &str, file: &Path, base_dir: &Path) -> Result<Scene, SceneError> {
    let raw: RawScene = toml::from_str(text).map_err(|e| match e.span() {
        Some(span) => SceneError::at(file, text, span, e.message()),
        None => SceneError::new(file, e.message()),
    })?;
    Loader {
        file,
        text,
        base_dir,
        warnings: Vec::new(),
        fingerprint: super::fnv1a(super::FNV_OFFSET, text.as_bytes()),
    }
    .scene(raw)
}

struct Loader<'a> {
    file: &'a Path,
    text: &'a str,
    base_dir: &'a Path,
    warnings: Vec<String>,
    fingerprint: u64,
}

/// A mesh's positions, optional normals and texture coordinates, and triangles, from whichever
/// source it names.
type MeshData = (
    Vec<DVec3>,
    Option<Vec<DVec3>>,
    Option<Vec<DVec2>>,
    Vec<[u32; 3]>,
);

/// The textures and the images they read, with the index of each texture's name.
struct Textures {
    textures: Vec<Texture>,
    images: Vec<Image>,
    index: HashMap<String, u32>,
}

/// Every step of loading fails with the one error that names the place in the file.
type LoadResult<T> = Result<T, SceneError>;

impl Loader<'_> {
    fn err<T>(&self, span: std::ops::Range<usize>, message: impl Into<String>) -> LoadResult<T> {
        Err(SceneError::at(self.file, self.text, span, message))
    }

    fn finite(&self, v: &Spanned<f64>, what: &str) -> LoadResult<f64> {
        if v.get_ref().is_finite() {
            Ok(*v.get_ref())
        } else {
            self.err(v.span(), format!("{what} must be a finite number"))
        }
    }

    fn vec3(&self, v: &Spanned<Vec3>, what: &str) -> LoadResult<DVec3> {
        let a = v.get_ref();
        if a.iter().all(|x| x.is_finite()) {
            Ok(DVec3::from_array(a.0))
        } else {
            self.err(v.span(), format!("{what} must be three finite numbers"))
        }
    }

    fn opt_vec3(&self, v: &Option<Spanned<Vec3>>, what: &str, default: DVec3) -> LoadResult<DVec3> {
        v.as_ref().map_or(Ok(default), |v| self.vec3(v, what))
    }

    fn non_negative(&self, v: &Option<Spanned<f64>>, what: &str, default: f64) -> LoadResult<f64> {
        let Some(v) = v else { return Ok(default) };
        let x = self.finite(v, what)?;
        if x < 0.0 {
            return self.err(v.span(), format!("{what} must not be negative"));
        }
        Ok(x)
    }

    /// A material's weight: in 0..=MAX_RADIANCE like a colour, which it scales.
    fn coefficient(&self, v: &Option<Spanned<f64>>, what: &str, default: f64) -> LoadResult<f64> {
        let x = self.non_negative(v, what, default)?;
        if x > MAX_RADIANCE {
            let span = v.as_ref().expect("a default is in range").span();
            return self.err(span, format!("{what} must be at most {MAX_RADIANCE:e}"));
        }
        Ok(x)
    }

    fn color(&self, v: &Option<Spanned<Vec3>>, what: &str, default: DVec3) -> LoadResult<DVec3> {
        let c = self.opt_vec3(v, what, default)?;
        if c.min_element() < 0.0 {
            return self.err(
                v.as_ref().unwrap().span(),
                format!("{what} must not be negative"),
            );
        }
        if c.max_element() > MAX_RADIANCE {
            return self.err(
                v.as_ref().unwrap().span(),
                format!("{what} must be at most {MAX_RADIANCE:e}"),
            );
        }
        Ok(c)
    }

    fn int_in(
        &self,
        v: &Option<Spanned<i64>>,
        what: &str,
        lo: i64,
        hi: i64,
        default: u32,
    ) -> LoadResult<u32> {
        let Some(v) = v else { return Ok(default) };
        let x = *v.get_ref();
        if x < lo || x > hi {
            return self.err(v.span(), format!("{what} must be in {lo}..={hi}, not {x}"));
        }
        Ok(x as u32)
    }

    fn scene(mut self, raw: RawScene) -> LoadResult<Scene> {
        let render = self.render(raw.render)?;
        let Some(camera) = raw.camera else {
            return Err(SceneError::new(self.file, "missing [camera] table"));
        };
        let camera = self.camera(&camera)?;
        let textures = self.textures(&raw.textures)?;

        let mut materials = Vec::new();
        let mut material_names = Vec::new();
        let mut material_index = HashMap::new();
        for (name, m) in &raw.materials {
            material_index.insert(name.get_ref().clone(), materials.len() as u32);
            materials.push(self.material(m, &textures.index)?);
            material_names.push(name.get_ref().clone());
        }

        let lights = raw
            .lights
            .iter()
            .map(|l| self.light(l))
            .collect::<LoadResult<Vec<_>>>()?;

        let mut meshes = Vec::new();
        let mut mesh_index = HashMap::new();
        for (name, m) in &raw.meshes {
            mesh_index.insert(name.get_ref().clone(), meshes.len() as u32);
            meshes.push(self.mesh(name, m)?);
        }

        let mut instances = Vec::new();
        let mut default_material = None;
        for object in &raw.objects {
            let material = match &object.get_ref().material {
                Some(name) => match material_index.get(name.get_ref()) {
                    Some(&i) => i,
                    None => {
                        return self.err(
                            name.span(),
                            format!("unknown material \"{}\"", name.get_ref()),
                        )
                    }
                },
                // Objects without a material get the format's default one, added once.
                None => *default_material.get_or_insert_with(|| {
                    materials.push(Material::default());
                    material_names.push("(default)".to_string());
                    materials.len() as u32 - 1
                }),
            };
            let instance = self.object(object, material, &mesh_index)?;
            self.texture_coordinates(
                object,
                &instance,
                &materials[material as usize],
                &textures,
                &meshes,
            )?;
            instances.push(instance);
        }
        // Which materials an object wears: a texture or a material no object wears shows nothing.
        let mut worn = vec![false; materials.len()];
        for inst in &instances {
            worn[inst.material as usize] = true;
        }
        self.warn_of_unused_textures(&textures, &materials, &worn, &material_names);
        // Energy is added only where a ray reflects or transmits: by a material an object
        // wears, with secondary rays.
        for ((m, name), &worn) in materials.iter().zip(&material_names).zip(&worn) {
            if worn && render.max_depth > 0 && m.reflection + m.transmission > 1.0 {
                self.warnings.push(energy_warning(name, m));
            }
        }
        let mut parts = Parts {
            materials,
            material_names,
            textures: textures.textures,
            images: textures.images,
            meshes,
            instances,
            lights,
        };
        for import in &raw.imports {
            self.import(import, &mut parts)?;
        }
        Ok(parts.into_scene(self.file, render, camera, self.warnings, self.fingerprint))
    }

    fn render(&self, raw: Option<RawRender>) -> LoadResult<RenderSettings> {
        let d = RenderSettings::default();
        let Some(r) = raw else { return Ok(d) };
        let side = MAX_IMAGE_SIDE as i64;
        let settings = RenderSettings {
            width: self.int_in(&r.width, "width", 1, side, d.width)?,
            height: self.int_in(&r.height, "height", 1, side, d.height)?,
            samples: self.int_in(&r.samples, "samples", 1, MAX_SAMPLES as i64, d.samples)?,
            sampler: r.sampler.as_ref().map_or(d.sampler, |s| *s.get_ref()),
            max_depth: self.int_in(
                &r.max_depth,
                "max_depth",
                0,
                MAX_RAY_DEPTH as i64,
                d.max_depth,
            )?,
            seed: self.int_in(&r.seed, "seed", 0, u32::MAX as i64, d.seed)?,
            background: self.color(&r.background, "background", d.background)?,
            ambient_light: self.color(&r.ambient_light, "ambient_light", d.ambient_light)?,
            shadows: r.shadows.as_ref().map_or(d.shadows, |s| *s.get_ref()),
            min_weight: self.non_negative(&r.min_weight, "min_weight", d.min_weight)?,
            bvh: r.bvh.as_ref().map_or(d.bvh, |s| *s.get_ref()),
            adaptive_threshold: self.non_negative(
                &r.adaptive_threshold,
                "adaptive_threshold",
                d.adaptive_threshold,
            )?,
            traversal: r.traversal.as_ref().map_or(d.traversal, |t| *t.get_ref()),
            exposure: match &r.exposure {
                None => d.exposure,
                Some(e) => {
                    let x = self.finite(e, "exposure")?;
                    if x <= 0.0 || x > MAX_RADIANCE {
                        return self.err(
                            e.span(),
                            format!("exposure must be positive and at most {MAX_RADIANCE:e}"),
                        );
                    }
                    x
                }
            },
        };
        if let Err(message) = check_settings(&settings) {
            // Ranges were checked above but the tops of min_weight and adaptive_threshold: what
            // is left is one of those or a sample count that does not suit the sampler.
            let span = if settings.min_weight > 1.0 {
                r.min_weight.as_ref().map(|s| s.span())
            } else if settings.adaptive_threshold > 1.0 {
                r.adaptive_threshold.as_ref().map(|s| s.span())
            } else {
                r.samples
                    .as_ref()
                    .map(|s| s.span())
                    .or_else(|| r.sampler.as_ref().map(|s| s.span()))
            };
            return self.err(span.unwrap_or(0..0), message);
        }
        Ok(settings)
    }

    fn camera(&self, c: &Spanned<RawCamera>) -> LoadResult<Camera> {
        let raw = c.get_ref();
        let position = self.vec3(&raw.position, "camera position")?;
        let look_at = self.vec3(&raw.look_at, "camera look_at")?;
        let up = self.opt_vec3(&raw.up, "camera up", DVec3::Y)?;
        let forward = look_at - position;
        if forward.length_squared() == 0.0 || !forward.is_finite() {
            return self.err(
                raw.look_at.span(),
                "camera look_at must differ from position",
            );
        }
        let up_span = raw.up.as_ref().map_or(c.span(), |u| u.span());
        let right = forward.normalize().cross(up.normalize_or_zero());
        if up.length_squared() == 0.0 || right.length() < 1e-9 || !right.is_finite() {
            return self.err(
                up_span,
                "camera up must not be parallel to the view direction",
            );
        }
        let fov = match &raw.fov {
            None => 60.0,
            Some(f) => {
                let v = self.finite(f, "fov")?;
                if v <= 0.0 || v >= 180.0 {
                    return self.err(
                        f.span(),
                        "fov must be between 0 and 180 degrees (exclusive)",
                    );
                }
                v
            }
        };
        let fov_axis = raw
            .fov_axis
            .as_ref()
            .map_or(FovAxis::Vertical, |a| *a.get_ref());
        Ok(Camera {
            position,
            look_at,
            up,
            fov,
            fov_axis,
        })
    }

    fn material(
        &mut self,
        m: &Spanned<RawMaterial>,
        textures: &HashMap<String, u32>,
    ) -> LoadResult<Material> {
        let d = Material::default();
        let raw = m.get_ref();
        let ior = match &raw.ior {
            None => d.ior,
            Some(v) => {
                let x = self.finite(v, "ior")?;
                if x <= 0.0 {
                    return self.err(v.span(), "ior must be positive");
                }
                x
            }
        };
        let material = Material {
            color: self.color(&raw.color, "color", d.color)?,
            ambient: self.coefficient(&raw.ambient, "ambient", d.ambient)?,
            diffuse: self.coefficient(&raw.diffuse, "diffuse", d.diffuse)?,
            specular: self.coefficient(&raw.specular, "specular", d.specular)?,
            specular_color: self.color(&raw.specular_color, "specular_color", d.specular_color)?,
            shininess: self.non_negative(&raw.shininess, "shininess", d.shininess)?,
            reflection: self.coefficient(&raw.reflection, "reflection", d.reflection)?,
            transmission: self.coefficient(&raw.transmission, "transmission", d.transmission)?,
            ior,
            color_texture: match &raw.color_texture {
                None => None,
                Some(t) => match textures.get(t.get_ref()) {
                    Some(&i) => Some(i),
                    None => {
                        return self.err(t.span(), format!("unknown texture \"{}\"", t.get_ref()))
                    }
                },
            },
        };
        Ok(material)
    }

    fn light(&self, l: &Spanned<RawLight>) -> LoadResult<Light> {
        let raw = l.get_ref();
        let position = self.vec3(&raw.position, "light position")?;
        let color = self.color(&raw.color, "light color", DVec3::ONE)?;
        let intensity = self.non_negative(&raw.intensity, "light intensity", 1.0)?;
        let falloff = raw.falloff.as_ref().map_or(Falloff::None, |f| *f.get_ref());
        let emission = color * intensity;
        if emission.max_element() > MAX_RADIANCE {
            return self.err(
                raw.intensity.as_ref().map_or(l.span(), |i| i.span()),
                format!("light color × intensity must be at most {MAX_RADIANCE:e}"),
            );
        }
        Ok(Light {
            position,
            emission,
            falloff,
        })
    }

    fn mesh(&mut self, name: &Spanned<String>, m: &Spanned<RawMesh>) -> LoadResult<Mesh> {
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
                        "mesh \"{}\" needs one of `file`, `icosphere`, `torus`, or both `positions` and `triangles`",
                        name.get_ref()
                    ),
                )
            }
        };
        self.finish_mesh(name, positions, normals, uvs, triangles)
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
        let path: PathBuf = self.base_dir.join(file.get_ref());
        let bytes = crate::files::read_file(&path).or_else(|e| {
            self.err(
                file.span(),
                format!("cannot read OBJ file {}: {e}", path.display()),
            )
        })?;
        self.fingerprint = super::fnv1a(self.fingerprint, &bytes);
        let data = mesh::read_obj(&path, &bytes).or_else(|e| self.err(file.span(), e))?;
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
                    return self.err(
                        uvs.span(),
                        format!(
                            "mesh has {} positions but {} uvs",
                            p.len(),
                            uvs.get_ref().len()
                        ),
                    );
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
                format!(
                    "mesh has {} positions but {} normals",
                    p.len(),
                    normals.get_ref().len()
                ),
            );
        }
        let mut n = Vec::with_capacity(p.len());
        for v in normals.get_ref() {
            let x = self.vec3(v, "mesh normal")?;
            if x.length_squared() == 0.0 {
                return self.err(v.span(), "mesh normal must be non-zero");
            }
            n.push(x);
        }
        Ok((p, Some(n), uvs, t))
    }

    fn finish_mesh(
        &mut self,
        name: &Spanned<String>,
        positions: Vec<DVec3>,
        normals: Option<Vec<DVec3>>,
        uvs: Option<Vec<DVec2>>,
        triangles: Vec<[u32; 3]>,
    ) -> LoadResult<Mesh> {
        let (mesh, cleaned) = mesh::build(name.get_ref(), positions, normals, uvs, triangles);
        self.warnings.extend(cleaned.warnings(name.get_ref()));
        if mesh.triangles().is_empty() {
            return self.err(
                name.span(),
                format!(
                    "mesh \"{}\" has no triangle of non-zero, finite area",
                    name.get_ref()
                ),
            );
        }
        Ok(mesh)
    }

    fn object(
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
        let transform = self.transform(&raw.transform)?;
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
        let normal = self.vec3(n, "normal")?;
        if normal.length_squared() == 0.0 || !normal.length_squared().is_finite() {
            return self.err(n.span(), "plane normal must be non-zero");
        }
        Ok(Shape::Plane {
            point,
            normal: normal.normalize(),
        })
    }

    fn mesh_object(
        &self,
        o: &Spanned<RawObject>,
        mesh_index: &HashMap<String, u32>,
    ) -> LoadResult<Shape> {
        let name = self.required(o, &o.get_ref().mesh, "mesh")?;
        match mesh_index.get(name.get_ref()) {
            Some(&mesh) => Ok(Shape::Mesh { mesh }),
            None => self.err(name.span(), format!("unknown mesh \"{}\"", name.get_ref())),
        }
    }

    /// `[[imports]]`: a glTF file's meshes, materials and lights appended, placed by `transform`
    /// (its cameras are not used: the scene file has its own).
    fn import(&mut self, import: &Spanned<RawImport>, parts: &mut Parts) -> LoadResult<()> {
        let raw = import.get_ref();
        let placement = self.transform(&raw.transform)?;
        let path = self.base_dir.join(raw.file.get_ref());
        super::gltf::import(
            &path,
            &placement.object_to_world(),
            parts,
            &mut self.warnings,
            &mut self.fingerprint,
        )
        .map(|_camera| ())
        .or_else(|e| {
            // A located error (the JSON's) names the glTF file and its place in it; the others
            // name the file already.
            let message = match e.location {
                Some((l, c)) => format!("{}:{l}:{c}: {}", raw.file.get_ref(), e.message),
                None => e.message,
            };
            self.err(raw.file.span(), message)
        })
    }

    /// `[textures.NAME]`, each image file read once however many textures name it.
    fn textures(
        &mut self,
        raw: &std::collections::BTreeMap<Spanned<String>, Spanned<RawTexture>>,
    ) -> LoadResult<Textures> {
        let mut out = Textures {
            textures: Vec::new(),
            images: Vec::new(),
            index: HashMap::new(),
        };
        let mut files: HashMap<PathBuf, u32> = HashMap::new();
        for (name, t) in raw {
            let r = t.get_ref();
            let kind = *r.kind.get_ref();
            let foreign = match kind {
                TextureType::Checker => [
                    ("file", r.file.as_ref().map(|v| v.span())),
                    ("mapping", r.mapping.as_ref().map(|v| v.span())),
                    ("filter", r.filter.as_ref().map(|v| v.span())),
                    ("wrap", r.wrap.as_ref().map(|v| v.span())),
                ],
                TextureType::Image => [
                    ("colors", r.colors.as_ref().map(|v| v.span())),
                    ("", None),
                    ("", None),
                    ("", None),
                ],
            };
            for (key, span) in foreign {
                if let Some(span) = span {
                    let kind = ["a checker", "an image"][kind as usize];
                    return self.err(
                        span,
                        format!("key `{key}` does not belong to {kind} texture"),
                    );
                }
            }
            let kind = match kind {
                TextureType::Checker => {
                    let colors = match &r.colors {
                        None => [DVec3::ONE, DVec3::ZERO],
                        Some(c) => {
                            let [a, b] = c.get_ref().0.map(|v| v.0);
                            let check = |v: [f64; 3]| {
                                let v = DVec3::from_array(v);
                                v.is_finite()
                                    && v.min_element() >= 0.0
                                    && v.max_element() <= MAX_RADIANCE
                            };
                            if !(check(a) && check(b)) {
                                return self.err(
                                    c.span(),
                                    format!("checker colors must be two finite colours in 0..={MAX_RADIANCE:e}"),
                                );
                            }
                            [DVec3::from_array(a), DVec3::from_array(b)]
                        }
                    };
                    TextureKind::Checker { colors }
                }
                TextureType::Image => {
                    let Some(file) = &r.file else {
                        return self.err(
                            t.span(),
                            format!("image texture \"{}\" needs `file`", name.get_ref()),
                        );
                    };
                    let path = self.base_dir.join(file.get_ref());
                    let image = match files.get(&path) {
                        Some(&i) => i,
                        None => {
                            let bytes = crate::files::read_file(&path).or_else(|e| {
                                self.err(
                                    file.span(),
                                    format!("cannot read image {}: {e}", path.display()),
                                )
                            })?;
                            self.fingerprint = super::fnv1a(self.fingerprint, &bytes);
                            let img = texture::decode_image(&path, &bytes)
                                .or_else(|e| self.err(file.span(), e))?;
                            out.images.push(img);
                            let i = out.images.len() as u32 - 1;
                            files.insert(path, i);
                            i
                        }
                    };
                    TextureKind::Image {
                        image,
                        mapping: r.mapping.as_ref().map_or(Mapping::Planar, |v| *v.get_ref()),
                        filter: r.filter.as_ref().map_or(Filter::Bilinear, |v| *v.get_ref()),
                        wrap: r.wrap.as_ref().map_or(Wrap::Repeat, |v| *v.get_ref()),
                    }
                }
            };
            out.index
                .insert(name.get_ref().clone(), out.textures.len() as u32);
            out.textures.push(Texture {
                name: name.get_ref().clone(),
                kind,
                transform: self.transform(&r.transform)?,
            });
        }
        Ok(out)
    }

    /// An object whose texture maps by `uv` must be a mesh with texture coordinates.
    fn texture_coordinates(
        &self,
        o: &Spanned<RawObject>,
        instance: &Instance,
        material: &Material,
        textures: &Textures,
        meshes: &[Mesh],
    ) -> LoadResult<()> {
        let Some(t) = material.color_texture else {
            return Ok(());
        };
        let texture = &textures.textures[t as usize];
        let TextureKind::Image {
            mapping: Mapping::Uv,
            ..
        } = texture.kind
        else {
            return Ok(());
        };
        let what = match instance.shape {
            Shape::Mesh { mesh } if meshes[mesh as usize].uvs().is_some() => return Ok(()),
            Shape::Mesh { mesh } => format!(
                "mesh \"{}\", which has no texture coordinates",
                meshes[mesh as usize].name
            ),
            other => format!(
                "a {}, which has no texture coordinates",
                other.kind().name()
            ),
        };
        self.err(
            o.span(),
            format!(
                "texture \"{}\" has mapping = \"uv\" but is on {what} (give it `mapping = \"planar\"` or \"spherical\", or a mesh with uvs)",
                texture.name
            ),
        )
    }

    /// Textures that cannot show: on no material, or only on materials no object uses.
    fn warn_of_unused_textures(
        &mut self,
        textures: &Textures,
        materials: &[Material],
        worn: &[bool],
        material_names: &[String],
    ) {
        for (i, t) in textures.textures.iter().enumerate() {
            let on: Vec<usize> = (0..materials.len())
                .filter(|&m| materials[m].color_texture == Some(i as u32))
                .collect();
            if on.is_empty() {
                self.warnings
                    .push(format!("texture \"{}\" is on no material", t.name));
            } else if !on.iter().any(|&m| worn[m]) {
                let names: Vec<String> = on
                    .iter()
                    .map(|&m| format!("\"{}\"", material_names[m]))
                    .collect();
                self.warnings.push(format!(
                    "texture \"{}\" is on material {}, which no object uses",
                    t.name,
                    names.join(", ")
                ));
            }
        }
    }

    fn transform(&self, steps: &[Spanned<RawTransformStep>]) -> LoadResult<Transform> {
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
                if axis.length_squared() == 0.0 || !axis.length_squared().is_finite() {
                    return self.err(r.span(), "rotate axis must be non-zero");
                }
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

/// The warning of a material whose reflection and transmission add up to more than 1.
fn energy_warning(name: &str, m: &Material) -> String {
    let sum = m.reflection + m.transmission;
    // Six decimals: 0.8 + 0.4 reads 1.2, not 1.2000000000000002; large sums in exponent form,
    // not their twenty digits.
    let sum = if sum >= 1e6 {
        format!("{sum:e}")
    } else {
        format!("{sum:.6}")
            .trim_end_matches('0')
            .trim_end_matches('.')
            .to_string()
    };
    format!("material \"{name}\": reflection + transmission = {sum} > 1 adds energy")
}
