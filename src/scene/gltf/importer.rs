//! The walk over a glTF scene's nodes that turns its meshes, materials, textures, lights and
//! camera into traco's, each stored once however often it is used.

use super::bytes::Bytes;
use super::material;
use super::primitive::{self, mesh_said};
use crate::scene::parts::Parts;
use crate::scene::texture::{self, Filter, Mapping, Texture, TextureKind, Wrap};
use crate::scene::transform::Unplaceable;
use crate::scene::{Camera, Falloff, FovAxis, Instance, Light, Shape, Transform, MAX_RADIANCE};
use glam::{DAffine3, DMat4, DVec3};
use gltf::khr_lights_punctual::Kind as LightKind;
use std::collections::HashMap;

/// What a node's world transform has when it overflows. glTF's numbers are f32: 1e39 reads as
/// infinity.
const OVERFLOWS: &str = "a transform with a number beyond f32's range or a product that overflows";

/// A failed import: the message, and the place in the glTF's JSON where it has one.
#[derive(Debug)]
pub struct ImportError {
    pub message: String,
    pub location: Option<(usize, usize)>,
}

impl ImportError {
    pub(super) fn new(message: impl Into<String>) -> Self {
        ImportError {
            message: message.into(),
            location: None,
        }
    }
}

/// What of a file is stored in the parts, by its glTF indices: each stored once however many
/// nodes, and imports of the file, use it.
#[derive(Default)]
pub(super) struct Stored {
    /// glTF material index (None: the default material) → traco material.
    materials: HashMap<Option<usize>, u32>,
    /// (glTF mesh, primitive, the morph weights' bits where it has targets) → traco mesh: one
    /// for each set of weights.
    meshes: HashMap<(usize, usize, Vec<u32>), Option<u32>>,
    /// glTF image index → traco image.
    images: HashMap<usize, u32>,
    /// What the meshes made by morph weights hold so far, by estimate: nodes of one mesh with
    /// different weights each make a copy.
    morphed_bytes: u64,
}

/// One import of a file under way.
pub(super) struct Importer<'a> {
    /// The file as messages name it.
    name: &'a str,
    /// What names its materials and textures.
    id: &'a str,
    buffers: &'a [Bytes],
    /// Each glTF image's encoded bytes, decoded when a texture first uses it.
    images: &'a [Bytes],
    parts: &'a mut Parts,
    stored: &'a mut Stored,
    warnings: Vec<String>,
    skipped_primitives: usize,
    camera: Option<Camera>,
}

impl<'a> Importer<'a> {
    /// An import of file `name` (its buffers and images read) into `parts`, where `stored`
    /// says what of it is there already.
    pub(super) fn new(
        name: &'a str,
        id: &'a str,
        buffers: &'a [Bytes],
        images: &'a [Bytes],
        parts: &'a mut Parts,
        stored: &'a mut Stored,
    ) -> Self {
        Importer {
            name,
            id,
            buffers,
            images,
            parts,
            stored,
            warnings: Vec::new(),
            skipped_primitives: 0,
            camera: None,
        }
    }

    /// The first perspective camera met, and the import's warnings.
    pub(super) fn finish(mut self) -> (Option<Camera>, Vec<String>) {
        if self.skipped_primitives > 0 {
            self.warnings.push(format!(
                "{}: skipped {} primitive(s) of points or lines",
                self.name, self.skipped_primitives
            ));
        }
        (self.camera, self.warnings)
    }

    /// A warning, prefixed by the file's name, each said once.
    fn warn(&mut self, message: String) {
        let message = format!("{}: {message}", self.name);
        if !self.warnings.contains(&message) {
            self.warnings.push(message);
        }
    }

    /// The hierarchy under `roots`, depth first in node order, without recursion (a file's
    /// hierarchy may be as deep as it likes). glTF nodes have one parent and no cycles: a node
    /// met twice is an error, so no file makes the walk endless or exponential.
    pub(super) fn nodes<'n>(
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
        let world = parent * self.local(node);
        let affine = DAffine3::from_mat4(world);
        if let Some(mesh) = node.mesh() {
            match Transform::new(affine) {
                Ok(transform) => self.mesh_instances(&mesh, transform, node)?,
                Err(why) => self.warn(format!(
                    "node {} has {}: its mesh is skipped",
                    node_name(node),
                    match why {
                        Unplaceable::Overflows => OVERFLOWS,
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

    /// A node's own transform. glTF's rotations are unit quaternions, and the crate's matrix
    /// assumes one: any other stretches the mesh across its axis, so it is normalised, with a
    /// warning ([0, 0, 0, 0] turns nothing). Exporters' f32 rounding, some 1e-7, is left as
    /// it is.
    fn local(&mut self, node: &gltf::Node) -> DMat4 {
        let mut t = node.transform();
        if let gltf::scene::Transform::Decomposed { rotation, .. } = &mut t {
            let q = rotation.map(f64::from);
            let length = q.iter().map(|c| c * c).sum::<f64>().sqrt();
            if length.is_finite() && (length - 1.0).abs() > 1e-5 {
                self.warn(format!(
                    "node {}'s rotation {:?} is not a unit quaternion: {}",
                    node_name(node),
                    *rotation,
                    if length > 0.0 {
                        "it is normalised"
                    } else {
                        "no rotation is taken"
                    }
                ));
                *rotation = match length > 0.0 {
                    true => q.map(|c| (c / length) as f32),
                    false => [0.0, 0.0, 0.0, 1.0],
                };
            }
        }
        DMat4::from_cols_array_2d(&t.matrix().map(|c| c.map(f64::from)))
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
                mesh_said(mesh)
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
            let index = match self.stored.meshes.get(&key) {
                Some(&i) => i,
                None => {
                    let i = self.primitive(mesh, &primitive, &weights)?;
                    self.stored.meshes.insert(key, i);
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
                    mesh_said(mesh)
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

    /// One primitive's mesh, stored; None for points and lines (counted) and meshes without
    /// area (warned).
    fn primitive(
        &mut self,
        mesh: &gltf::Mesh,
        p: &gltf::Primitive,
        weights: &[f32],
    ) -> Result<Option<u32>, ImportError> {
        if !primitive::is_triangles(p) {
            self.skipped_primitives += 1;
            return Ok(None);
        }
        let mut warnings = Vec::new();
        let (file, buffers) = (self.name, self.buffers);
        let read = primitive::read(
            file,
            mesh,
            p,
            weights,
            buffers,
            &mut self.stored.morphed_bytes,
            &mut warnings,
        )
        .map_err(ImportError::new)?;
        for w in warnings {
            self.warn(w);
        }
        Ok(read.map(|built| {
            self.parts.meshes.push(built);
            self.parts.meshes.len() as u32 - 1
        }))
    }

    /// A material, stored once with its texture.
    fn material(&mut self, m: &gltf::Material) -> Result<u32, ImportError> {
        if let Some(&i) = self.stored.materials.get(&m.index()) {
            return Ok(i);
        }
        let material::Phong {
            mut material,
            label,
            said,
            colour,
            warnings,
        } = material::convert(m);
        for w in warnings {
            self.warn(w);
        }
        if let Some(info) = colour {
            material.color_texture = Some(self.texture(&info.texture(), &label, &said)?);
        }
        self.parts.materials.push(material);
        self.parts
            .material_names
            .push(format!("{}#{label}", self.id));
        self.parts.material_places.push(None);
        let i = self.parts.materials.len() as u32 - 1;
        self.stored.materials.insert(m.index(), i);
        Ok(i)
    }

    fn texture(&mut self, t: &gltf::Texture, label: &str, said: &str) -> Result<u32, ImportError> {
        let source = t.source().index();
        let image = match self.stored.images.get(&source) {
            Some(&i) => i,
            None => {
                let bytes = self.images.get(source).ok_or_else(|| {
                    ImportError::new(format!("{}: image {source} is missing", self.name))
                })?;
                // Messages name the image within this glTF file, and its own file if it has one,
                // as they do when that file cannot be read.
                let (image, unreadable) = match &bytes.path {
                    Some(p) => (
                        format!("image {source} ({})", p.display()),
                        format!("image {source}: cannot read {}", p.display()),
                    ),
                    None => (
                        format!("image {source}"),
                        format!("image {source}: cannot decode its bytes"),
                    ),
                };
                let img = texture::decode_named(&image, &unreadable, &bytes.data)
                    .map_err(|e| ImportError::new(format!("{}: {e}", self.name)))?;
                self.parts.images.push(img);
                let i = self.parts.images.len() as u32 - 1;
                self.stored.images.insert(source, i);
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
                "{said}: its texture wraps {s:?} by {tw:?}; traco wraps both the same, {}",
                if s == WrappingMode::ClampToEdge {
                    "clamped"
                } else {
                    "repeated"
                }
            ));
        }
        let wrap = match s {
            WrappingMode::ClampToEdge => Wrap::Clamp,
            _ => Wrap::Repeat,
        };
        self.parts.textures.push(Texture {
            name: format!("{}#{label}", self.id),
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
        // Kept, as the file has it (a light is there, so none is made from the camera).
        if emission == DVec3::ZERO {
            self.warn(format!(
                "node {}: the point light's color × intensity is 0: it lights nothing",
                node_name(node)
            ));
        }
        let position = to_world.transform_point3(DVec3::ZERO);
        if !position.is_finite() {
            self.warn(format!(
                "node {} has {OVERFLOWS}: its light is skipped",
                node_name(node)
            ));
            return;
        }
        // KHR_lights_punctual: the range, like the intensity, is not scaled by the node's
        // transform; the schema wants it positive, and without one (or beyond f32, infinite)
        // the light reaches everywhere.
        let range = match light.range().map(f64::from) {
            Some(r) if r == f64::INFINITY => None,
            Some(r) if r.is_nan() || r <= 0.0 => {
                self.warn(format!(
                    "node {}: a point light's range of {r} is not positive: the light reaches everywhere",
                    node_name(node)
                ));
                None
            }
            r => r,
        };
        self.parts.lights.push(Light {
            position,
            emission,
            falloff: Falloff::InverseSquare,
            range,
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
        // The first fault found, in the words of what the user would mend.
        let fault = if !(fov > 0.0 && fov < 180.0) {
            Some(format!("with yfov {}, not in (0, π)", p.yfov()))
        } else if !position.is_finite() {
            Some("that its node's transform puts at no finite place".to_string())
        } else if forward.length_squared() == 0.0 || forward.cross(up).length_squared() == 0.0 {
            Some("whose view its node's transform flattens (no direction, or up along it)".into())
        } else {
            None
        };
        if let Some(fault) = fault {
            self.warn(format!(
                "node {}: a camera {fault}: not used",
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

fn node_name(node: &gltf::Node) -> String {
    match node.name() {
        Some(n) => format!("{n:?}"),
        None => node.index().to_string(),
    }
}
