//! The validated scene model: the one description that both the CPU tracer and the GPU packer read.
//!
//! Everything here has passed validation (see `load`), so the renderers never check input.

mod bounds;
mod camera;
mod error;
mod features;
pub mod gltf;
mod load;
mod mesh;
mod obj;
mod parts;
mod polygon;
pub mod procedural;
mod raw;
pub mod texture;
mod tlas;
mod transform;
mod work;

pub use camera::{Camera, CameraFrame, FovAxis};
pub use error::{shortened, SceneError, Warning};
pub use features::Features;
pub use load::{load_file, load_str, settings_file};
pub use texture::{Filter, Image, Mapping, Texture, TextureKind, Wrap};
pub use tlas::TLAS_MIN_INSTANCES;
pub use transform::Transform;
pub use work::{shown_amount, Probed, Remedy, WorstCase};

use glam::{DVec2, DVec3};
use std::ops::RangeInclusive;
use std::path::{Path, PathBuf};

#[derive(Debug, Clone)]
pub struct Scene {
    /// The file the scene came from, for messages.
    pub source: PathBuf,
    pub render: RenderSettings,
    pub camera: Camera,
    pub materials: Vec<Material>,
    pub material_names: Vec<String>,
    /// Where each material is named in the scene file (1-based line and column), for its
    /// warnings; none for the default material and glTF files' ones.
    pub material_places: Vec<Option<(usize, usize)>>,
    /// What materials' `color_texture` index.
    pub textures: Vec<Texture>,
    /// The decoded images that image textures index, each file once.
    pub images: Vec<Image>,
    pub lights: Vec<Light>,
    pub meshes: Vec<Mesh>,
    /// Unbounded instances (planes) first, then the bounded ones in the leaf order of `tlas`.
    pub instances: Vec<Instance>,
    /// The top-level BVH over `instances[unbounded..]` (world space); empty when the scene has
    /// too few bounded instances for one to pay (`TLAS_MIN_INSTANCES`). Only `build_tlas` sets
    /// it and `unbounded`, together with the order of `instances`.
    tlas: Vec<crate::bvh::BvhNode>,
    unbounded: u32,
    /// The size the CPU path's ray offsets near the origin are scaled to (`build_tlas` sets it).
    offset_size: f64,
    /// Non-fatal findings of validation (dropped triangles, what a glTF file has that traco
    /// ignores); those of materials adding energy at the render's depth are `energy_warnings`.
    pub warnings: Vec<Warning>,
    /// What traco chose where the input left it open (a glTF file's missing camera or light).
    pub notices: Vec<String>,
    /// FNV-1a of the scene text and of every file it loads, in order: pieces of a frame are
    /// merged only when theirs agree.
    pub fingerprint: u64,
    /// Every file the scene was read from (its own, meshes, images, glTF files and their
    /// buffers), so that a render's output is not written over one of them.
    pub inputs: Vec<PathBuf>,
}

/// The files a scene is read from, as they are read: their paths, and the fingerprint of their
/// bytes in that order.
#[derive(Debug, Clone)]
pub struct Sources {
    pub files: Vec<PathBuf>,
    pub fingerprint: u64,
}

impl Default for Sources {
    fn default() -> Self {
        Sources {
            files: Vec::new(),
            fingerprint: FNV_OFFSET,
        }
    }
}

impl Sources {
    /// `bytes` were read from `path`.
    pub fn read(&mut self, path: &Path, bytes: &[u8]) {
        self.files.push(path.to_path_buf());
        self.fingerprint = fnv1a(self.fingerprint, bytes);
    }
}

/// FNV-1a, 64 bits, continuing from `hash` (start from `FNV_OFFSET`): stable across builds and
/// machines, for file fingerprints and cache names.
pub fn fnv1a(hash: u64, bytes: &[u8]) -> u64 {
    bytes.iter().fold(hash, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

pub const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;

#[derive(Debug, Clone, PartialEq)]
pub struct RenderSettings {
    pub width: u32,
    pub height: u32,
    pub samples: u32,
    pub sampler: SamplerKind,
    pub max_depth: u32,
    pub seed: u32,
    pub background: DVec3,
    pub ambient_light: DVec3,
    /// Whether lights are tested for occlusion; off, every light reaches every surface facing it.
    pub shadows: bool,
    /// Secondary rays whose weight (the product of kr and kt along their path) is below this
    /// are not traced; 0 traces every ray up to `max_depth`.
    pub min_weight: f64,
    /// The adaptive sampler refines a pixel whose samples, or whose mean and a neighbour's,
    /// differ by more than this in a channel after sRGB encoding (0..=1).
    pub adaptive_threshold: f64,
    /// Whether rays are traced through the BVHs; off, every triangle and instance is tested
    /// (the brute-force reference and the benchmark's baseline).
    pub bvh: bool,
    /// A linear factor on every pixel (for photometric lights, as glTF files have).
    pub exposure: f64,
    /// How the GPU path finds mesh hits: its own BVH walks, or the adapter's ray queries.
    pub traversal: Traversal,
}

/// `[render] traversal` and `--traversal`: how the GPU path traces meshes. The CPU path always
/// walks its own BVHs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Traversal {
    /// Ray queries where the adapter has them and they are measured to pay (`gpu::plan`).
    Auto,
    /// The kernel's BVH walks.
    Software,
    /// The adapter's ray queries (an error where it has none).
    Hardware,
}

impl Traversal {
    /// Every traversal, in the order of `NAMES`.
    pub const ALL: [Traversal; 3] = [Traversal::Auto, Traversal::Software, Traversal::Hardware];
    pub const NAMES: [&'static str; 3] = ["auto", "software", "hardware"];

    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }
}

impl std::str::FromStr for Traversal {
    type Err = String;

    fn from_str(name: &str) -> Result<Self, String> {
        crate::flags::choice("traversal", &Self::ALL, Traversal::name, name)
    }
}

impl Default for RenderSettings {
    fn default() -> Self {
        RenderSettings {
            width: 640,
            height: 480,
            samples: 1,
            sampler: SamplerKind::Uniform,
            max_depth: 5,
            seed: 0,
            background: DVec3::ZERO,
            ambient_light: DVec3::ZERO,
            shadows: true,
            min_weight: DEFAULT_MIN_WEIGHT,
            adaptive_threshold: DEFAULT_ADAPTIVE_THRESHOLD,
            bvh: true,
            exposure: 1.0,
            traversal: Traversal::Auto,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SamplerKind {
    Uniform,
    Stratified,
    Grid,
    /// One sample of the k×k strata per pixel, then levels of 4, 16, 64 … where a pixel's
    /// samples or its neighbours disagree (`cpu::adaptive`).
    Adaptive,
}

impl SamplerKind {
    /// Every sampler, in the order of `NAMES`: the kernel implements each (`SAMPLER_*`).
    pub const ALL: [SamplerKind; 4] = [
        SamplerKind::Uniform,
        SamplerKind::Stratified,
        SamplerKind::Grid,
        SamplerKind::Adaptive,
    ];
    pub const NAMES: [&'static str; 4] = ["uniform", "stratified", "grid", "adaptive"];

    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }

    /// Stratified, grid and adaptive sampling lay samples on a k×k grid.
    pub fn needs_square(self) -> bool {
        !matches!(self, SamplerKind::Uniform)
    }
}

// A sampler added fails to compile here: list it in `ALL` (which gives the kernel its
// `SAMPLER_*`) and in `NAMES` too.
const _: () = {
    const fn listed(s: SamplerKind) {
        match s {
            SamplerKind::Uniform
            | SamplerKind::Stratified
            | SamplerKind::Grid
            | SamplerKind::Adaptive => {}
        }
    }
    listed(SamplerKind::Grid);
    assert!(SamplerKind::NAMES.len() == SamplerKind::ALL.len());
};

/// For `--sampler`: the names of the scene format, an unknown one answered with the list.
impl std::str::FromStr for SamplerKind {
    type Err = String;

    fn from_str(name: &str) -> Result<Self, String> {
        crate::flags::choice("sampler", &Self::ALL, SamplerKind::name, name)
    }
}

/// Checks settings that overrides can change after loading: the same rules as the file's.
pub fn check_settings(render: &RenderSettings) -> Result<(), String> {
    settings_fault(render).map_err(|(_, message)| message)
}

/// The `[render]` setting a fault of `settings_fault` is of, so that a scene file's is placed
/// at its key.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Setting {
    Size,
    Samples,
    /// A sample count the sampler cannot take: placed at `samples`, or at `sampler` without it.
    SamplesForSampler,
    AdaptiveThreshold,
    Exposure,
    MaxDepth,
    MinWeight,
}

/// `check_settings`, with the setting at fault: the first, in this order.
pub(crate) fn settings_fault(render: &RenderSettings) -> Result<(), (Setting, String)> {
    let side = 1..=MAX_IMAGE_SIDE;
    if !side.contains(&render.width) || !side.contains(&render.height) {
        return Err((
            Setting::Size,
            format!(
                "width and height must be in 1..={MAX_IMAGE_SIDE}, not {}x{}",
                render.width, render.height
            ),
        ));
    }
    if render.samples == 0 || render.samples > MAX_SAMPLES {
        return Err((
            Setting::Samples,
            format!(
                "samples must be in 1..={MAX_SAMPLES}, not {}",
                render.samples
            ),
        ));
    }
    if render.sampler.needs_square() && grid_side(render.samples).is_none() {
        return Err((
            Setting::SamplesForSampler,
            format!(
                "sampler {:?} needs a perfect square number of samples, not {}",
                render.sampler.name(),
                render.samples
            ),
        ));
    }
    if render.sampler == SamplerKind::Adaptive
        && grid_side(render.samples).is_some_and(|k| k % 2 == 1)
    {
        return Err((
            Setting::SamplesForSampler,
            format!(
                "sampler \"adaptive\" needs samples = (2m)², such as 4, 16 or 64, not {}",
                render.samples
            ),
        ));
    }
    if !FRACTION.contains(&render.adaptive_threshold) {
        return Err((
            Setting::AdaptiveThreshold,
            format!(
                "adaptive_threshold must be in {}, not {:?}",
                crate::flags::rule(&FRACTION),
                render.adaptive_threshold
            ),
        ));
    }
    if !EXPOSURE.contains(&render.exposure) {
        return Err((
            Setting::Exposure,
            format!(
                "exposure must be positive, in {}, not {:?}",
                crate::flags::rule(&EXPOSURE),
                render.exposure
            ),
        ));
    }
    if render.max_depth > MAX_RAY_DEPTH {
        return Err((
            Setting::MaxDepth,
            format!(
                "max_depth must be in 0..={MAX_RAY_DEPTH}, not {}",
                render.max_depth
            ),
        ));
    }
    if !FRACTION.contains(&render.min_weight) {
        return Err((
            Setting::MinWeight,
            // Shortest form, as exposure's: 1e-300 or 2.0, never hundreds of digits.
            format!(
                "min_weight must be in {}, not {:?}",
                crate::flags::rule(&FRACTION),
                render.min_weight
            ),
        ));
    }
    Ok(())
}

/// The range of `adaptive_threshold` and `min_weight`, in the scene and at their flags.
pub const FRACTION: RangeInclusive<f64> = 0.0..=1.0;
/// The range of `exposure`: bounded below so that it is a normal f32 (the film is exposed in
/// f32; 1e-320 is positive but would make every pixel black).
pub const EXPOSURE: RangeInclusive<f64> = 1e-18..=MAX_RADIANCE;
pub const MAX_IMAGE_SIDE: u32 = 16384;
/// 256×256: enough for any reference image, and it keeps sample indices far from overflow.
pub const MAX_SAMPLES: u32 = 65536;
pub const MAX_RAY_DEPTH: u32 = 64;
/// The largest colour, emission, background or ambient light: any sum of such terms over lights
/// and ray depths stays far inside the f32 range of images and of the GPU path.
pub const MAX_RADIANCE: f64 = 1e18;
/// A ray of weight w adds at most w × its radiance: below 1/1024 that is under a quarter of an
/// 8-bit step for radiance up to 1 (docs/BENCHMARKS.md measures time and error against it).
pub const DEFAULT_MIN_WEIGHT: f64 = 1.0 / 1024.0;

/// Measured on the showcase and the instancing scene at 640 px (docs/BENCHMARKS.md, "The
/// default threshold"): at 1/20 the adaptive sampler, at most 64 samples, has at most the
/// RMSE of 16 stratified samples on both (0.99× and 0.91×) in 0.256× and 0.496× their time
/// on the CPU path; at 1/8, 1.37× and 1.17× the error.
pub const DEFAULT_ADAPTIVE_THRESHOLD: f64 = 1.0 / 20.0;

/// k when `samples` = k², else None.
pub fn grid_side(samples: u32) -> Option<u32> {
    let k = (samples as f64).sqrt().round() as u32;
    (k * k == samples).then_some(k)
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    pub color: DVec3,
    pub ambient: f64,
    pub diffuse: f64,
    pub specular: f64,
    pub specular_color: DVec3,
    pub shininess: f64,
    pub reflection: f64,
    pub transmission: f64,
    pub ior: f64,
    /// Index into `Scene::textures`: Cd at a point is `color` × the texture's value there.
    pub color_texture: Option<u32>,
}

impl Material {
    /// Whether only the ambient term can light it: no diffuse, specular, reflection or
    /// transmission, so that without `ambient_light` it is black.
    pub fn only_ambient(&self) -> bool {
        [
            self.diffuse,
            self.specular,
            self.reflection,
            self.transmission,
        ]
        .iter()
        .all(|&k| k == 0.0)
    }
}

impl Default for Material {
    fn default() -> Self {
        Material {
            color: DVec3::ONE,
            ambient: 0.0,
            diffuse: 1.0,
            specular: 0.0,
            specular_color: DVec3::ONE,
            shininess: 32.0,
            reflection: 0.0,
            transmission: 0.0,
            ior: 1.5,
            color_texture: None,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Falloff {
    None,
    InverseSquare,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Light {
    pub position: DVec3,
    /// `color × intensity`: the E of the shading contract before falloff.
    pub emission: DVec3,
    pub falloff: Falloff,
    /// Where the light ends: E is windowed by max(1 − (d/range)⁴, 0) (glTF's
    /// KHR_lights_punctual), and no shadow ray goes to a point beyond it. None reaches everywhere.
    pub range: Option<f64>,
}

/// A triangle mesh in its own object space, stored once however often it is instanced. Built
/// only by the loader (`mesh::build`): the triangles are in the order of the BVH's leaves, so
/// its parts are read, never set.
#[derive(Debug, Clone, PartialEq)]
pub struct Mesh {
    pub name: String,
    /// Where the scene file gives it (its table, or the import that brought it), 1-based line
    /// and column, for what refuses the mesh after loading.
    pub place: Option<(usize, usize)>,
    positions: Vec<DVec3>,
    /// Per-vertex normals for smooth shading, parallel to `positions`.
    normals: Option<Vec<DVec3>>,
    /// Per-vertex texture coordinates, parallel to `positions`.
    uvs: Option<Vec<DVec2>>,
    /// In the order of `bvh`'s leaves.
    triangles: Vec<[u32; 3]>,
    /// Node 0 bounds the whole mesh.
    bvh: Vec<crate::bvh::BvhNode>,
}

impl Mesh {
    pub fn positions(&self) -> &[DVec3] {
        &self.positions
    }

    /// Per-vertex normals for smooth shading, parallel to `positions`.
    pub fn normals(&self) -> Option<&[DVec3]> {
        self.normals.as_deref()
    }

    /// Per-vertex texture coordinates (OBJ `vt`, glTF `TEXCOORD_0`), parallel to `positions`.
    pub fn uvs(&self) -> Option<&[DVec2]> {
        self.uvs.as_deref()
    }

    /// Vertex indices, in the order of the BVH's leaves.
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    /// Node 0 bounds the whole mesh.
    pub fn bvh(&self) -> &[crate::bvh::BvhNode] {
        &self.bvh
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    Sphere { center: DVec3, radius: f64 },
    Box { min: DVec3, max: DVec3 },
    Plane { point: DVec3, normal: DVec3 },
    Mesh { mesh: u32 },
}

impl Shape {
    pub fn kind(&self) -> ShapeKind {
        match self {
            Shape::Sphere { .. } => ShapeKind::Sphere,
            Shape::Box { .. } => ShapeKind::Box,
            Shape::Plane { .. } => ShapeKind::Plane,
            Shape::Mesh { .. } => ShapeKind::Mesh,
        }
    }
}

/// The object types of the scene format (`type = "sphere"`), and the kernel's kind ids.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ShapeKind {
    Sphere = 0,
    Box = 1,
    Plane = 2,
    Mesh = 3,
}

impl ShapeKind {
    pub const ALL: [ShapeKind; 4] = [
        ShapeKind::Sphere,
        ShapeKind::Box,
        ShapeKind::Plane,
        ShapeKind::Mesh,
    ];

    pub fn name(self) -> &'static str {
        match self {
            ShapeKind::Sphere => "sphere",
            ShapeKind::Box => "box",
            ShapeKind::Plane => "plane",
            ShapeKind::Mesh => "mesh",
        }
    }
}

// `ALL` makes the kernel's `KIND_*` constants, and meshes come last (the kernel's per-kind loops
// end with them): a kind added fails to compile in `name` above, and one added before `Mesh`
// fails here until `ALL` lists it.
const _: () = assert!(ShapeKind::ALL.len() == ShapeKind::Mesh as usize + 1);

/// One object of the scene: a shape placed by its modeling transform, with a material.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Instance {
    pub shape: Shape,
    pub material: u32,
    pub transform: Transform,
}

impl Scene {
    pub fn triangle_count(&self) -> usize {
        self.meshes.iter().map(|m| m.triangles.len()).sum()
    }

    pub fn features(&self) -> Features {
        Features::of(self)
    }

    /// The top-level BVH over `instances[unbounded()..]`; empty when the scene has none.
    pub fn tlas(&self) -> &[crate::bvh::BvhNode] {
        &self.tlas
    }

    /// The power of two near the reach of a scene whose every instance lies within 1 of the
    /// origin (`reach`: translations, and object-space coordinates times scale), at least 2⁻⁹⁷⁷;
    /// 1 for any other. The CPU path's offsets near the origin take it (`offset_near_origin`),
    /// so that they do not outgrow a tiny scene, and other scenes keep their bits.
    pub fn offset_size(&self) -> f64 {
        self.offset_size
    }

    /// How many unbounded instances (planes) lead `instances`.
    pub fn unbounded(&self) -> u32 {
        self.unbounded
    }

    /// Whether closest-hit and shadow queries go through the top-level BVH.
    pub fn uses_tlas(&self) -> bool {
        self.render.bvh && !self.tlas.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::{SamplerKind, Traversal};

    /// The names the command line takes (`NAMES`) are the ones the scene file's serde takes.
    #[test]
    fn the_command_lines_names_are_the_scene_files() {
        #[derive(serde::Deserialize)]
        struct Keys {
            sampler: SamplerKind,
            traversal: Traversal,
        }
        let keys = |s: &str, t: &str| {
            toml::from_str::<Keys>(&format!("sampler = \"{s}\"\ntraversal = \"{t}\""))
        };
        for (i, s) in SamplerKind::NAMES.iter().enumerate() {
            let t = Traversal::NAMES[i % Traversal::NAMES.len()];
            let k = keys(s, t).unwrap();
            assert_eq!((k.sampler as usize, k.sampler.name()), (i, *s));
            assert_eq!(k.traversal.name(), t);
            assert_eq!(t.parse::<Traversal>().unwrap(), k.traversal);
            assert_eq!(s.parse::<SamplerKind>().unwrap() as usize, i);
        }
        assert!(keys("Adaptive", "auto").is_err());
    }
}
