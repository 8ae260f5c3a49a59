//! What scenes are made of, as the loaders gather them: a scene file's own parts, then each
//! glTF import's appended.

use super::{
    Camera, Image, Instance, Light, Material, Mesh, RenderSettings, Scene, Sources, Texture,
};
use std::path::Path;

#[derive(Default)]
pub struct Parts {
    pub materials: Vec<Material>,
    pub material_names: Vec<String>,
    pub material_places: Vec<Option<(usize, usize)>>,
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
        warnings: Vec<super::Warning>,
        sources: Sources,
    ) -> Scene {
        // Warnings zip the names and places with the materials: one each.
        debug_assert_eq!(self.material_names.len(), self.materials.len());
        debug_assert_eq!(self.material_places.len(), self.materials.len());
        let mut scene = Scene {
            source: source.to_path_buf(),
            render,
            camera,
            materials: self.materials,
            material_names: self.material_names,
            material_places: self.material_places,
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
