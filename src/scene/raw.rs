//! The scene file as written: TOML tables deserialised with their source spans.
//!
//! Nothing is checked here beyond types and unknown keys; `load` validates and converts.

use serde::Deserialize;
use std::collections::BTreeMap;
use toml::Spanned;

pub type S<T> = Spanned<T>;
pub type Vec3 = [f64; 3];

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawScene {
    pub render: Option<RawRender>,
    pub camera: Option<S<RawCamera>>,
    #[serde(default)]
    pub materials: BTreeMap<S<String>, S<RawMaterial>>,
    #[serde(default)]
    pub lights: Vec<S<RawLight>>,
    #[serde(default)]
    pub meshes: BTreeMap<S<String>, S<RawMesh>>,
    #[serde(default)]
    pub objects: Vec<S<RawObject>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawRender {
    pub width: Option<S<i64>>,
    pub height: Option<S<i64>>,
    pub samples: Option<S<i64>>,
    pub sampler: Option<S<String>>,
    pub max_depth: Option<S<i64>>,
    pub seed: Option<S<i64>>,
    pub background: Option<S<Vec3>>,
    pub ambient_light: Option<S<Vec3>>,
    pub shadows: Option<S<bool>>,
    pub min_weight: Option<S<f64>>,
    pub bvh: Option<S<bool>>,
    pub adaptive_threshold: Option<S<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawCamera {
    pub position: S<Vec3>,
    pub look_at: S<Vec3>,
    pub up: Option<S<Vec3>>,
    pub fov: Option<S<f64>>,
    pub fov_axis: Option<S<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawMaterial {
    pub color: Option<S<Vec3>>,
    pub ambient: Option<S<f64>>,
    pub diffuse: Option<S<f64>>,
    pub specular: Option<S<f64>>,
    pub specular_color: Option<S<Vec3>>,
    pub shininess: Option<S<f64>>,
    pub reflection: Option<S<f64>>,
    pub transmission: Option<S<f64>>,
    pub ior: Option<S<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawLight {
    pub position: S<Vec3>,
    pub color: Option<S<Vec3>>,
    pub intensity: Option<S<f64>>,
    pub falloff: Option<S<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawMesh {
    pub file: Option<S<String>>,
    pub positions: Option<S<Vec<S<Vec3>>>>,
    pub triangles: Option<S<Vec<S<[i64; 3]>>>>,
    pub normals: Option<S<Vec<S<Vec3>>>>,
    pub icosphere: Option<S<i64>>,
    pub torus: Option<S<[i64; 2]>>,
    pub smooth: Option<S<bool>>,
}

/// One flat table for every object type: `load` rejects the keys that do not belong to its type.
/// (Serde's tagged enums buffer their content and would lose the spans.)
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawObject {
    #[serde(rename = "type")]
    pub kind: S<String>,
    pub center: Option<S<Vec3>>,
    pub radius: Option<S<f64>>,
    pub min: Option<S<Vec3>>,
    pub max: Option<S<Vec3>>,
    pub point: Option<S<Vec3>>,
    pub normal: Option<S<Vec3>>,
    pub mesh: Option<S<String>>,
    pub material: Option<S<String>>,
    #[serde(default)]
    pub transform: Vec<S<RawTransformStep>>,
}

/// One step of a transform list; exactly one key must be present.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawTransformStep {
    pub translate: Option<S<Vec3>>,
    pub scale: Option<S<RawScale>>,
    pub rotate_x: Option<S<f64>>,
    pub rotate_y: Option<S<f64>>,
    pub rotate_z: Option<S<f64>>,
    pub rotate: Option<S<RawRotate>>,
    pub matrix: Option<S<[[f64; 4]; 4]>>,
}

#[derive(Deserialize)]
#[serde(untagged)]
pub enum RawScale {
    Uniform(f64),
    PerAxis(Vec3),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawRotate {
    pub axis: Vec3,
    pub degrees: f64,
}
