//! glTF 2.0 (`.glb`, or `.gltf` with its buffers and images): imported into a scene file by
//! `[[imports]]`, or rendered directly. The mapping of every glTF concept to traco's is the
//! table in docs/scene-format.md.

use super::gltf_bytes;
use super::texture::{self, Filter, Image, Mapping, Texture, TextureKind, Wrap};
use super::transform::Unplaceable;
use super::{
    mesh, Camera, Falloff, FovAxis, Instance, Light, Material, Mesh, RenderSettings, Scene,
    SceneError, Shape, Sources, Transform, MAX_RADIANCE,
};
use glam::{DAffine3, DMat4, DVec2, DVec3};
use gltf::khr_lights_punctual::Kind as LightKind;
use std::collections::HashMap;
use std::path::Path;

/// What scenes are made of, as the loader gathers them: a scene file's own parts, then each
/// import's appended.
#[derive(Default)]
pub struct Parts {
    pub materials: Vec<Material>,
    pub material_names: Vec<String>,
    pub textures: Vec<Texture>,
    pub images: Vec<Image>,
    pub meshes: Vec<Mesh>,
    pub instances: Vec<Instance>,
    pub lights: Vec<Light>,
}

impl Parts {
    /// The scene of these parts, its top-level BVH built.
    pub fn into_scene(
        self,
        source: &Path,
        render: RenderSettings,
        camera: Camera,
        warnings: Vec<String>,
        sources: Sources,
    ) -> Scene {
        let mut scene = Scene {
            source: source.to_path_buf(),
            render,
            camera,
            materials: self.materials,
            material_names: self.material_names,
            textures: self.textures,
            images: self.images,
            lights: self.lights,
            meshes: self.meshes,
            instances: self.instances,
            tlas: Vec::new(),
            unbounded: 0,
            offset_size: 1.0,
            warnings,
            notices: Vec::new(),
            fingerprint: sources.fingerprint,
            inputs: sources.files,
        };
        scene.build_tlas();
        scene
    }
}

/// A failed import: the message, and the place in the glTF's JSON where it has one.
#[derive(Debug)]
pub struct ImportError {
    pub message: String,
    pub location: Option<(usize, usize)>,
}

impl ImportError {
    fn new(message: impl Into<String>) -> Self {
        ImportError {
            message: message.into(),
            location: None,
        }
    }
}

/// The largest specular exponent an imported material gets (roughness near 0).
pub const MAX_SHININESS: f64 = 10_000.0;

/// Whether `path` names a glTF file (by its extension).
pub fn is_gltf(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("glb") || e.eq_ignore_ascii_case("gltf"))
}

/// Imports the default scene of `path` into `parts`, every node placed by `placement` first.
/// Returns the first perspective camera met (depth first, in node order), if any.
pub fn import(
    path: &Path,
    placement: &DAffine3,
    parts: &mut Parts,
    warnings: &mut Vec<String>,
    sources: &mut Sources,
) -> Result<Option<Camera>, ImportError> {
    let bytes = crate::files::read_file(path)
        .map_err(|e| ImportError::new(format!("cannot read {}: {e}", path.display())))?;
    sources.read(path, &bytes);
    let name = path
        .file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    // The crate's own validation after the indices it trusts are checked; the buffers and images
    // read by `gltf_bytes`, every offset and length in bounds.
    let base = path.parent().unwrap_or(Path::new("."));
    if bytes.is_empty() {
        return Err(ImportError::new(format!("{name}: the file is empty")));
    }
    // A GLB header's length counts the header's own 12 bytes: the crate subtracts them
    // unchecked (an overflow, in a build that checks).
    let declared = (bytes.starts_with(b"glTF") && bytes.len() >= 12)
        .then(|| u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]));
    if let Some(length) = declared.filter(|&l| l < 12) {
        return Err(ImportError::new(format!(
            "{name}: a GLB file whose header declares {length} bytes, less than the header's own 12"
        )));
    }
    // A GLB's header length is the file's: bytes beyond it are read only where the header
    // understates its own chunks (which the crate would read as they lie), and either is said.
    // A header ending at its JSON chunk (an exporter's slip) leaves the BIN chunk out: that too
    // is an understatement, read as the chunks lie.
    let within = declared.map_or(bytes.len(), |l| (l as usize).min(bytes.len()));
    let parse = gltf::Gltf::from_slice_without_validation;
    let mut parsed = parse(&bytes[..within]);
    let mut understated = false;
    if within < bytes.len() && !matches!(&parsed, Ok(g) if g.blob.is_some()) {
        if let Ok(whole) = parse(&bytes) {
            if parsed.is_err() || whole.blob.is_some() {
                understated = true;
                parsed = Ok(whole);
            }
        }
    }
    let gltf::Gltf { document, blob } = parsed.map_err(|e| match e {
        gltf::Error::Deserialize(j) => ImportError {
            message: format!("invalid glTF JSON: {j}"),
            location: Some((j.line(), j.column())),
        },
        gltf::Error::Binary(b) => {
            ImportError::new(format!("{name}: {}", glb_fault(&b, bytes.len())))
        }
        e => ImportError::new(format!("{name}: cannot import: {e}")),
    })?;
    // Prefixed by the file's name, which `load` strips where the error names the file already.
    let cannot = |e: &dyn std::fmt::Display| ImportError::new(format!("{name}: {e}"));
    gltf_bytes::check_indices(document.as_json()).map_err(|e| cannot(&e))?;
    // glTF 2.x files may be read by any 2.x reader; another major version may not.
    let asset = &document.as_json().asset;
    for version in std::iter::once(&asset.version).chain(&asset.min_version) {
        if version.split('.').next() != Some("2") {
            return Err(cannot(&format!(
                "a glTF file of version {version:?}; traco reads glTF 2"
            )));
        }
    }
    let mut node_warnings = node_faults(document.as_json(), &name);
    if let Some(length) = declared.filter(|&l| (l as usize) < bytes.len()) {
        let beyond = bytes.len() - length as usize;
        node_warnings.push(match understated {
            true => format!(
                "{name}: a GLB file of {} bytes whose header declares {length}, less than its chunks hold: they are read as they lie",
                bytes.len()
            ),
            false => format!(
                "{name}: a GLB file of {} bytes whose header declares {length}: the {beyond} bytes beyond are ignored",
                bytes.len()
            ),
        });
    }
    let doc = gltf::Document::from_json(document.into_json()).map_err(|e| cannot(&e))?;
    gltf_bytes::check_extents(&doc).map_err(|e| cannot(&e))?;
    let buffers = gltf_bytes::buffers(&doc, base, blob).map_err(|e| cannot(&e))?;
    gltf_bytes::check_sparse_indices(&doc, &buffers).map_err(|e| cannot(&e))?;
    // Only the images of colour textures are read: a normal map, which traco ignores, may be
    // missing without stopping the import.
    let needed: std::collections::HashSet<usize> = doc
        .materials()
        .filter_map(|m| colour_texture(&m))
        .map(|info| info.texture().source().index())
        .collect();
    let images = gltf_bytes::images(&doc, base, &buffers, &|i| needed.contains(&i))
        .map_err(|e| cannot(&e))?;
    // Bytes without a path of their own (a GLB's blob, data URIs, images in buffer views) lie
    // inside a file fingerprinted already.
    for b in buffers.iter().chain(&images) {
        if let Some(p) = &b.path {
            sources.read(p, &b.data);
        }
    }
    let mut import = Importer {
        name: &name,
        buffers: &buffers,
        images: &images,
        parts,
        warnings: node_warnings,
        materials: HashMap::new(),
        meshes: HashMap::new(),
        images_done: HashMap::new(),
        skipped_primitives: 0,
        morphed_bytes: 0,
        camera: None,
    };
    let Some(scene) = doc.default_scene().or_else(|| doc.scenes().next()) else {
        return Err(ImportError::new(format!("{name}: the file has no scene")));
    };
    // Extensions it may use without requiring them (a reader may ignore those): each named once,
    // with what ignoring it does to the image.
    for e in doc.extensions_used() {
        let effect = match e {
            "KHR_lights_punctual"
            | "KHR_materials_transmission"
            | "KHR_materials_ior"
            | "KHR_texture_transform"
            | "KHR_materials_pbrSpecularGlossiness" => continue,
            "KHR_materials_unlit" => "unlit materials are shaded by the lights",
            "KHR_materials_emissive_strength" => "emission is ignored in any case",
            _ => "what it adds is not rendered",
        };
        import.warn(format!("uses {e}, which traco does not read: {effect}"));
    }
    import.nodes(scene.nodes(), DMat4::from(*placement))?;
    if import.skipped_primitives > 0 {
        import.warnings.push(format!(
            "{name}: skipped {} primitive(s) of points or lines",
            import.skipped_primitives
        ));
    }
    let camera = import.camera;
    warnings.extend(import.warnings);
    Ok(camera)
}

struct Importer<'a> {
    name: &'a str,
    buffers: &'a [gltf_bytes::Bytes],
    /// Each glTF image's encoded bytes, decoded when a texture first uses it.
    images: &'a [gltf_bytes::Bytes],
    parts: &'a mut Parts,
    warnings: Vec<String>,
    /// glTF material index (None: the default material) → traco material.
    materials: HashMap<Option<usize>, u32>,
    /// (glTF mesh, primitive, the morph weights' bits where it has targets) → traco mesh: each
    /// stored once however many nodes use it with the same weights.
    meshes: HashMap<(usize, usize, Vec<u32>), Option<u32>>,
    /// glTF image index → traco image.
    images_done: HashMap<usize, u32>,
    skipped_primitives: usize,
    /// What the meshes made by morph weights hold so far, by estimate: nodes of one mesh with
    /// different weights each make a copy.
    morphed_bytes: u64,
    camera: Option<Camera>,
}

impl Importer<'_> {
    fn warn(&mut self, message: String) {
        let message = format!("{}: {message}", self.name);
        if !self.warnings.contains(&message) {
            self.warnings.push(message);
        }
    }

    /// The hierarchy under `roots`, depth first in node order, without recursion (a file's
    /// hierarchy may be as deep as it likes). glTF nodes have one parent and no cycles: a node
    /// met twice is an error, so no file makes the walk endless or exponential.
    fn nodes<'n>(
        &mut self,
        roots: impl Iterator<Item = gltf::Node<'n>>,
        placement: DMat4,
    ) -> Result<(), ImportError> {
        let mut seen = std::collections::HashSet::new();
        // Reversed onto the stack, so that nodes are met in their order.
        let mut pending: Vec<(gltf::Node, DMat4)> = roots.map(|n| (n, placement)).collect();
        pending.reverse();
        while let Some((node, parent)) = pending.pop() {
            if !seen.insert(node.index()) {
                return Err(ImportError::new(format!(
                    "{}: node {} is reached twice (a glTF node has one parent and no cycle leads back to it)",
                    self.name,
                    node_name(&node)
                )));
            }
            let world = self.node(&node, parent)?;
            let first = pending.len();
            pending.extend(node.children().map(|c| (c, world)));
            pending[first..].reverse();
        }
        Ok(())
    }

    /// One node's mesh, light and camera; returns its world transform for its children.
    fn node(&mut self, node: &gltf::Node, parent: DMat4) -> Result<DMat4, ImportError> {
        let local = DMat4::from_cols_array_2d(&node.transform().matrix().map(|c| c.map(f64::from)));
        let world = parent * local;
        let affine = DAffine3::from_mat4(world);
        if let Some(mesh) = node.mesh() {
            match Transform::new(affine) {
                Ok(transform) => self.mesh_instances(&mesh, transform, node)?,
                Err(why) => self.warn(format!(
                    "node {} has {}: its mesh is skipped",
                    node_name(node),
                    match why {
                        // glTF's numbers are f32: 1e39 reads as infinity.
                        Unplaceable::Overflows => {
                            "a transform with a number beyond f32's range or a product that overflows"
                        }
                        Unplaceable::Singular => "a singular transform",
                        Unplaceable::InverseOverflows => "a transform whose inverse overflows f64",
                    }
                )),
            }
        }
        if let Some(light) = node.light() {
            self.light(&light, &affine, node);
        }
        if let Some(camera) = node.camera() {
            self.camera(&camera, &affine, node);
        }
        Ok(world)
    }

    fn mesh_instances(
        &mut self,
        mesh: &gltf::Mesh,
        transform: Transform,
        node: &gltf::Node,
    ) -> Result<(), ImportError> {
        // Morph targets blend the shape by weights, the node's or else the mesh's (a still
        // frame: animations are not read).
        let weights = node.weights().or(mesh.weights()).unwrap_or(&[]);
        if let Some(k) = weights.iter().position(|w| !w.is_finite()) {
            return Err(ImportError::new(format!(
                "{}: node {}: morph weight {k} of mesh {} is beyond f32's range (glTF's numbers are f32)",
                self.name,
                node_name(node),
                mesh_label(mesh)
            )));
        }
        for primitive in mesh.primitives() {
            // One weight a target (a missing one is 0, one beyond the targets is unused), and
            // -0 as 0: weights that make the same shape share one mesh.
            let targets = primitive.morph_targets().len();
            let weights: Vec<f32> = (0..targets)
                .map(|k| weights.get(k).map_or(0.0, |&w| w + 0.0))
                .collect();
            let key = (
                mesh.index(),
                primitive.index(),
                weights.iter().map(|w| w.to_bits()).collect(),
            );
            let index = match self.meshes.get(&key) {
                Some(&i) => i,
                None => {
                    let i = self.primitive(mesh, &primitive, &weights)?;
                    self.meshes.insert(key, i);
                    i
                }
            };
            let Some(mesh_index) = index else { continue };
            let material = self.material(&primitive.material())?;
            let m = &self.parts.materials[material as usize];
            if m.color_texture.is_some() && self.parts.meshes[mesh_index as usize].uvs().is_none() {
                return Err(ImportError::new(format!(
                    "{}: mesh {} has a base colour texture but no TEXCOORD_0",
                    self.name,
                    mesh_label(mesh)
                )));
            }
            self.parts.instances.push(Instance {
                shape: Shape::Mesh { mesh: mesh_index },
                material,
                transform,
            });
        }
        Ok(())
    }

    /// One primitive's triangles as a traco mesh; None for points and lines (counted).
    fn primitive(
        &mut self,
        mesh: &gltf::Mesh,
        p: &gltf::Primitive,
        weights: &[f32],
    ) -> Result<Option<u32>, ImportError> {
        use gltf::mesh::Mode;
        let label = mesh_label(mesh);
        let name = format!("{}#{label}.{}", self.name, p.index());
        let mode = p.mode();
        if !matches!(
            mode,
            Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
        ) {
            self.skipped_primitives += 1;
            return Ok(None);
        }
        let file = self.name;
        let bad = |what: &str| {
            ImportError::new(format!(
                "{file}: mesh {label}, primitive {}: {what}",
                p.index()
            ))
        };
        check_accessors(p).map_err(|what| bad(&what))?;
        let buffers = self.buffers;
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
                    self.warn(format!(
                        "mesh {label}, primitive {}: {} vertices for a triangle list, not a multiple of 3: the {} left over are ignored",
                        p.index(),
                        indices.len(),
                        indices.len() % 3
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
            self.morphed_bytes = self.morphed_bytes.saturating_add(bytes);
            if !crate::files::can_allocate(self.morphed_bytes.saturating_mul(2)) {
                return Err(bad(&format!(
                    "the shapes its nodes' morph weights make, one mesh for each set of weights, need about {:.1} GiB together, which this machine cannot allocate",
                    self.morphed_bytes as f64 / (1u64 << 30) as f64
                )));
            }
        }
        let (built, cleaned) = mesh::build(&name, positions, normals, uvs, triangles);
        for w in cleaned.warnings(&name) {
            self.warn(w);
        }
        if built.triangles().is_empty() {
            self.warn(format!(
                "mesh \"{name}\" has no triangle of non-zero, finite area: skipped"
            ));
            return Ok(None);
        }
        self.parts.meshes.push(built);
        Ok(Some(self.parts.meshes.len() as u32 - 1))
    }

    /// Metallic-roughness, or specular-glossiness where a material has it, to the Phong
    /// contract (the tables in docs/scene-format.md).
    fn material(&mut self, m: &gltf::Material) -> Result<u32, ImportError> {
        if let Some(&i) = self.materials.get(&m.index()) {
            return Ok(i);
        }
        let pbr = m.pbr_metallic_roughness();
        let sg = m.pbr_specular_glossiness();
        let unit = |x: f32| (x as f64).clamp(0.0, 1.0);
        // Cd and its alpha; the metallic share; roughness; Cs; the share of kd left to Cd.
        let (cd, a, metallic, roughness, cs, diffuse_share) = match &sg {
            None => {
                let [r, g, b, a] = pbr.base_color_factor().map(f64::from);
                let cd = DVec3::new(r, g, b).clamp(DVec3::ZERO, DVec3::ONE);
                let metallic = unit(pbr.metallic_factor());
                let cs = DVec3::ONE.lerp(cd, metallic);
                (
                    cd,
                    a,
                    metallic,
                    unit(pbr.roughness_factor()),
                    cs,
                    1.0 - metallic,
                )
            }
            // A dielectric's F0 is about 0.04 and a metal's its colour: how far F0's peak lies
            // beyond 0.04 is the metallic share, F0's hue the metal's highlight. The diffuse
            // colour already leaves the metal out, so it keeps all of kd.
            Some(sg) => {
                let [r, g, b, a] = sg.diffuse_factor().map(f64::from);
                let cd = DVec3::new(r, g, b).clamp(DVec3::ZERO, DVec3::ONE);
                let f0 = DVec3::from_array(sg.specular_factor().map(unit));
                let peak = f0.max_element();
                let metallic = ((peak - 0.04) / 0.96).clamp(0.0, 1.0);
                let hue = if peak > 0.0 { f0 / peak } else { DVec3::ONE };
                let cs = DVec3::ONE.lerp(hue, metallic);
                (cd, a, metallic, 1.0 - unit(sg.glossiness_factor()), cs, 1.0)
            }
        };
        let transmission = m
            .transmission()
            .map_or(0.0, |t| t.transmission_factor() as f64)
            .clamp(0.0, 1.0);
        let ior = m.ior().map_or(1.5, f64::from);
        let alpha = (roughness * roughness).max(1e-3);
        let label = m.name().map_or_else(
            || m.index().map_or("default".into(), |i| i.to_string()),
            str::to_string,
        );
        let colour = colour_texture(m);
        let alpha_may_show = a < 1.0 || colour.is_some();
        let ignored = [
            (
                m.emissive_texture().is_some() || m.emissive_factor() != [0.0; 3],
                "emission",
            ),
            (m.normal_texture().is_some(), "a normal map"),
            // Under OPAQUE the format itself ignores alpha; under MASK and BLEND it would show
            // where the factor is below 1 or a texture may hold it.
            (
                m.alpha_mode() == gltf::material::AlphaMode::Mask && alpha_may_show,
                "alpha (alphaMode MASK)",
            ),
            (
                m.alpha_mode() == gltf::material::AlphaMode::Blend && alpha_may_show,
                "alpha (alphaMode BLEND)",
            ),
            (m.occlusion_texture().is_some(), "an occlusion map"),
            (
                sg.is_none() && pbr.metallic_roughness_texture().is_some(),
                "a metallic-roughness texture",
            ),
            (
                sg.as_ref()
                    .is_some_and(|sg| sg.specular_glossiness_texture().is_some()),
                "a specular-glossiness texture",
            ),
            (
                m.transmission()
                    .is_some_and(|t| t.transmission_texture().is_some()),
                "a transmission texture",
            ),
        ];
        for (present, what) in ignored {
            if present {
                self.warn(format!(
                    "material \"{label}\" has {what}, which traco ignores"
                ));
            }
        }
        let color_texture = match colour {
            None => None,
            Some(info) => {
                let (set, transform) = colour_uvs(&info);
                if set != 0 {
                    self.warn(format!(
                        "material \"{label}\": its base colour texture reads TEXCOORD_{set}; traco reads TEXCOORD_0{}",
                        if transform.is_some() { ", without the texture's KHR_texture_transform" } else { "" }
                    ));
                }
                Some(self.texture(&info.texture(), &label)?)
            }
        };
        let material = Material {
            color: cd,
            ambient: 1.0,
            diffuse: diffuse_share * (1.0 - transmission),
            specular: 1.0 - roughness,
            specular_color: cs,
            shininess: (2.0 / (alpha * alpha) - 2.0).min(MAX_SHININESS),
            reflection: metallic * (1.0 - roughness),
            transmission,
            ior: if ior > 0.0 && ior.is_finite() {
                ior
            } else {
                1.5
            },
            color_texture,
        };
        self.parts.materials.push(material);
        self.parts
            .material_names
            .push(format!("{}#{label}", self.name));
        let i = self.parts.materials.len() as u32 - 1;
        self.materials.insert(m.index(), i);
        Ok(i)
    }

    fn texture(&mut self, t: &gltf::Texture, label: &str) -> Result<u32, ImportError> {
        let source = t.source().index();
        let image = match self.images_done.get(&source) {
            Some(&i) => i,
            None => {
                let bytes = self.images.get(source).ok_or_else(|| {
                    ImportError::new(format!("{}: image {source} is missing", self.name))
                })?;
                // Messages name the image's file, or the image within this glTF file.
                let named = match &bytes.path {
                    Some(p) => p.clone(),
                    None => format!("#{source}").into(),
                };
                let img = texture::decode_image(&named, &bytes.data)
                    .map_err(|e| ImportError::new(format!("{}: {e}", self.name)))?;
                self.parts.images.push(img);
                let i = self.parts.images.len() as u32 - 1;
                self.images_done.insert(source, i);
                i
            }
        };
        let sampler = t.sampler();
        use gltf::texture::{MagFilter, WrappingMode};
        let filter = match sampler.mag_filter() {
            Some(MagFilter::Nearest) => Filter::Nearest,
            _ => Filter::Bilinear,
        };
        let (s, tw) = (sampler.wrap_s(), sampler.wrap_t());
        if s != tw || s == WrappingMode::MirroredRepeat {
            self.warn(format!(
                "material \"{label}\": its texture wraps {s:?} by {tw:?}; traco wraps both the same, {}",
                if s == WrappingMode::ClampToEdge { "clamped" } else { "repeated" }
            ));
        }
        let wrap = match s {
            WrappingMode::ClampToEdge => Wrap::Clamp,
            _ => Wrap::Repeat,
        };
        self.parts.textures.push(Texture {
            name: format!("{}#{label}", self.name),
            kind: TextureKind::Image {
                image,
                mapping: Mapping::Uv,
                filter,
                wrap,
            },
            transform: Transform::IDENTITY,
        });
        Ok(self.parts.textures.len() as u32 - 1)
    }

    fn light(
        &mut self,
        light: &gltf::khr_lights_punctual::Light,
        to_world: &DAffine3,
        node: &gltf::Node,
    ) {
        let kind = match light.kind() {
            LightKind::Point => None,
            LightKind::Spot { .. } => Some("spot"),
            LightKind::Directional => Some("directional"),
        };
        if let Some(kind) = kind {
            self.warn(format!(
                "node {}: a {kind} light, which traco does not have: skipped",
                node_name(node)
            ));
            return;
        }
        let emission = DVec3::from_array(light.color().map(f64::from)) * light.intensity() as f64;
        if !emission.is_finite()
            || emission.min_element() < 0.0
            || emission.max_element() > MAX_RADIANCE
        {
            self.warn(format!(
                "node {}: a light of colour × intensity outside 0..={MAX_RADIANCE:e}: skipped",
                node_name(node)
            ));
            return;
        }
        self.parts.lights.push(Light {
            position: to_world.transform_point3(DVec3::ZERO),
            emission,
            falloff: Falloff::InverseSquare,
        });
    }

    fn camera(&mut self, camera: &gltf::Camera, to_world: &DAffine3, node: &gltf::Node) {
        if self.camera.is_some() {
            return;
        }
        let gltf::camera::Projection::Perspective(p) = camera.projection() else {
            self.warn(format!(
                "node {}: an orthographic camera, which traco does not have: not used",
                node_name(node)
            ));
            return;
        };
        let position = to_world.transform_point3(DVec3::ZERO);
        let forward = to_world.transform_vector3(DVec3::NEG_Z);
        let up = to_world.transform_vector3(DVec3::Y);
        let fov = (p.yfov() as f64).to_degrees();
        let ok = position.is_finite()
            && forward.length_squared() > 0.0
            && forward.cross(up).length_squared() > 0.0
            && fov > 0.0
            && fov < 180.0;
        if !ok {
            self.warn(format!(
                "node {}: a degenerate camera: not used",
                node_name(node)
            ));
            return;
        }
        self.camera = Some(Camera {
            position,
            look_at: position + forward.normalize(),
            up: up.normalize(),
            fov,
            fov_axis: FovAxis::Vertical,
        });
    }
}

/// The base colour texture of a material (specular-glossiness's diffuse texture where it has
/// that extension), as its uvs and its colour read it.
fn colour_texture<'a>(m: &gltf::Material<'a>) -> Option<gltf::texture::Info<'a>> {
    match m.pbr_specular_glossiness() {
        Some(sg) => sg.diffuse_texture(),
        None => m.pbr_metallic_roughness().base_color_texture(),
    }
}

/// The accessors a primitive's reader would take on trust: each of the type the reader
/// expects (the `gltf` crate panics on others); their extents and sparse parts are checked for
/// the whole file by `gltf_bytes`.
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

/// The uv set a colour texture reads (its transform's override, else its own) and its
/// transform: one answer for the uvs and for the warning.
fn colour_uvs<'a>(
    info: &gltf::texture::Info<'a>,
) -> (u32, Option<gltf::texture::TextureTransform<'a>>) {
    let transform = info.texture_transform();
    let set = transform
        .as_ref()
        .and_then(|t| t.tex_coord())
        .unwrap_or(info.tex_coord());
    (set, transform)
}

/// A mesh as messages name it: its name, else its index.
fn mesh_label(mesh: &gltf::Mesh) -> String {
    mesh.name()
        .map_or_else(|| mesh.index().to_string(), str::to_string)
}

fn node_name(node: &gltf::Node) -> String {
    match node.name() {
        Some(n) => format!("\"{n}\""),
        None => node.index().to_string(),
    }
}

/// Nodes whose placement the format leaves to the reader: a matrix beside translation,
/// rotation or scale (glTF allows one; the matrix is taken), or a projective matrix (traco
/// takes its affine part).
fn node_faults(root: &gltf::json::Root, file: &str) -> Vec<String> {
    // Only the nodes of the scene rendered (the default, else the first). The indices are not
    // validated yet: one out of range is the validation's to name, later.
    let mut shown = vec![false; root.nodes.len()];
    let scene = root.scene.map_or(0, |s| s.value());
    let mut pending: Vec<usize> = root
        .scenes
        .get(scene)
        .map_or(Vec::new(), |s| s.nodes.iter().map(|n| n.value()).collect());
    while let Some(i) = pending.pop() {
        if shown.get(i) == Some(&false) {
            shown[i] = true;
            pending.extend(root.nodes[i].children.iter().flatten().map(|c| c.value()));
        }
    }
    let mut out = Vec::new();
    for (i, n) in root.nodes.iter().enumerate().filter(|&(i, _)| shown[i]) {
        let Some(m) = n.matrix else { continue };
        let name = n
            .name
            .as_ref()
            .map_or_else(|| i.to_string(), |s| format!("{s:?}"));
        if n.translation.is_some() || n.rotation.is_some() || n.scale.is_some() {
            out.push(format!(
                "{file}: node {name} has a matrix and translation, rotation or scale, which glTF does not allow: the matrix is taken"
            ));
        }
        // Column-major: the bottom row is elements 3, 7, 11 and 15.
        if [m[3], m[7], m[11], m[15]] != [0.0, 0.0, 0.0, 1.0] {
            out.push(format!(
                "{file}: node {name}'s matrix is projective (its bottom row is {:?}): its affine part is taken",
                [m[3], m[7], m[11], m[15]]
            ));
        }
    }
    out
}

/// What is wrong with a binary glTF file of `len` bytes, in its own terms.
fn glb_fault(e: &gltf::binary::Error, len: usize) -> String {
    use gltf::binary::{ChunkType, Error};
    let chunk = |ty: &ChunkType| match ty {
        ChunkType::Json => "JSON",
        ChunkType::Bin => "BIN",
    };
    match e {
        Error::Io(_) => format!(
            "a GLB file cut short: its header or a chunk's header runs past its {len} bytes"
        ),
        Error::Version(v) => format!("a GLB file of version {v}; traco reads version 2"),
        Error::Magic(m) => format!("not a GLB file (it begins {m:?}, not \"glTF\")"),
        // `length` is the header's less its own 12 bytes (at least 12: checked before).
        Error::Length { length, .. } => format!(
            "a GLB file whose header declares {} bytes, where the file has {len}",
            *length as u64 + 12
        ),
        Error::ChunkLength {
            ty,
            length,
            length_read,
        } => format!(
            "a GLB file whose {} chunk declares {length} bytes, where {length_read} remain",
            chunk(ty)
        ),
        Error::ChunkType(ty) => {
            format!("a GLB file with a {} chunk where none belongs", chunk(ty))
        }
        Error::UnknownChunkType(t) => format!(
            "a GLB file with a chunk of unknown type {:?} (a chunk length off by some bytes reads one)",
            String::from_utf8_lossy(t)
        ),
    }
}

/// `message` without the file name an import prefixes it with, where the file is the scene
/// and so named before it already.
fn unprefixed(path: &Path, message: &str) -> String {
    let name = path
        .file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    match message.strip_prefix(&format!("{name}: ")) {
        Some(rest) => rest.to_string(),
        None => message.to_string(),
    }
}

/// A glTF file as a whole scene: its first camera (or one framing the scene's bounds) and its
/// point lights (or one at the camera), each fallback said in a notice.
pub fn load(path: &Path) -> Result<Scene, SceneError> {
    let mut parts = Parts::default();
    let mut warnings = Vec::new();
    let mut sources = Sources::default();
    let camera = import(
        path,
        &DAffine3::IDENTITY,
        &mut parts,
        &mut warnings,
        &mut sources,
    )
    .map_err(|e| SceneError {
        file: path.to_path_buf(),
        location: e.location,
        message: unprefixed(path, &e.message),
    })?;
    // Its warnings are printed after the file's path too.
    let warnings: Vec<String> = warnings.iter().map(|w| unprefixed(path, w)).collect();
    if parts.instances.is_empty() {
        // What was skipped says why (lines only, a singular node).
        let why = match warnings.is_empty() {
            true => String::new(),
            false => format!(" ({})", warnings.join("; ")),
        };
        return Err(SceneError::new(
            path,
            format!("the glTF scene has no triangles to render{why}"),
        ));
    }
    let mut notices = Vec::new();
    let framed = camera.is_none();
    // A placeholder until the scene's bounds are known.
    let placeholder = Camera {
        position: DVec3::Z,
        look_at: DVec3::ZERO,
        up: DVec3::Y,
        fov: 45.0,
        fov_axis: FovAxis::Vertical,
    };
    let mut scene = parts.into_scene(
        path,
        RenderSettings::default(),
        camera.unwrap_or(placeholder),
        warnings,
        sources,
    );
    if framed {
        scene.camera = framing_camera(&scene);
        notices.push(format!(
            "the file has no perspective camera: one at {} looks at the middle of the scene's bounds",
            fmt3(scene.camera.position)
        ));
    }
    if scene.lights.is_empty() {
        scene.lights.push(Light {
            position: scene.camera.position,
            emission: DVec3::ONE,
            falloff: Falloff::None,
        });
        notices
            .push("the file has no point light: one of intensity 1 shines from the camera".into());
    }
    scene.notices = notices;
    Ok(scene)
}

/// From above and in front (+z), far enough that the bounding sphere fills most of a 45° view.
fn framing_camera(scene: &Scene) -> Camera {
    let b = scene.finite_bounds().expect("a scene of meshes is bounded");
    let center = (b.min + b.max) * 0.5;
    let radius = ((b.max - b.min).length() * 0.5).max(1e-9);
    let fov: f64 = 45.0;
    let distance = radius / (fov.to_radians() * 0.5).sin() * 1.1;
    Camera {
        position: center + DVec3::new(0.0, 0.5, 1.0).normalize() * distance,
        look_at: center,
        up: DVec3::Y,
        fov,
        fov_axis: FovAxis::Vertical,
    }
}

fn fmt3(v: DVec3) -> String {
    format!("[{:.3}, {:.3}, {:.3}]", v.x, v.y, v.z)
}
