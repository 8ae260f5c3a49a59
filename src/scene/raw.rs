//! The scene file as written: TOML tables deserialised with their source spans.
//!
//! Nothing is checked here beyond types, names of kinds and unknown keys; `load` validates and
//! converts.

use super::texture::{Filter, Mapping, TextureType, Wrap};
use super::{Falloff, FovAxis, SamplerKind, ShapeKind};
use serde::Deserialize;
use std::collections::BTreeMap;
use toml::Spanned;

pub type Vec3 = Exact<f64, 3>;

/// An array of exactly `N` elements: serde's arrays stop reading after `N`, so that
/// `[0, 1, 5, 9]` would pass for a vector of three.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Exact<T, const N: usize>(pub [T; N]);

impl<T, const N: usize> std::ops::Deref for Exact<T, N> {
    type Target = [T; N];
    fn deref(&self) -> &[T; N] {
        &self.0
    }
}

impl<'de, T: Deserialize<'de>, const N: usize> Deserialize<'de> for Exact<T, N> {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visitor<T, const N: usize>(std::marker::PhantomData<T>);
        impl<'de, T: Deserialize<'de>, const N: usize> serde::de::Visitor<'de> for Visitor<T, N> {
            type Value = Exact<T, N>;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                write!(f, "an array of length {N}")
            }
            fn visit_seq<A>(self, mut seq: A) -> Result<Self::Value, A::Error>
            where
                A: serde::de::SeqAccess<'de>,
            {
                let mut items = Vec::with_capacity(N);
                while let Some(x) = seq.next_element()? {
                    items.push(x);
                }
                let n = items.len();
                <[T; N]>::try_from(items)
                    .map(Exact)
                    .map_err(|_| serde::de::Error::invalid_length(n, &self))
            }
        }
        d.deserialize_seq(Visitor::<T, N>(std::marker::PhantomData))
    }
}

/// Named tables (`[materials.NAME]`) in the order the file gives them, not by name as the map
/// keeps them: of two faults the first in the file is said, and the scene's lists follow it.
pub fn in_file_order<V>(map: &BTreeMap<Spanned<String>, V>) -> Vec<(&Spanned<String>, &V)> {
    let mut named: Vec<_> = map.iter().collect();
    named.sort_by_key(|(name, _)| name.span().start);
    named
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawScene {
    pub render: Option<RawRender>,
    pub camera: Option<Spanned<RawCamera>>,
    #[serde(default)]
    pub textures: BTreeMap<Spanned<String>, Spanned<RawTexture>>,
    #[serde(default)]
    pub materials: BTreeMap<Spanned<String>, Spanned<RawMaterial>>,
    #[serde(default)]
    pub lights: Vec<Spanned<RawLight>>,
    #[serde(default)]
    pub meshes: BTreeMap<Spanned<String>, Spanned<RawMesh>>,
    #[serde(default)]
    pub objects: Vec<Spanned<RawObject>>,
    #[serde(default)]
    pub imports: Vec<Spanned<RawImport>>,
}

/// `[[imports]]`: a glTF file's meshes, materials and lights, placed by `transform`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields, expecting = "an import table (file, transform)")]
pub struct RawImport {
    pub file: Spanned<String>,
    #[serde(default)]
    pub transform: Vec<Spanned<RawTransformStep>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, expecting = "a [render] table")]
pub struct RawRender {
    pub width: Option<Spanned<i64>>,
    pub height: Option<Spanned<i64>>,
    pub samples: Option<Spanned<i64>>,
    pub sampler: Option<Spanned<SamplerKind>>,
    pub max_depth: Option<Spanned<i64>>,
    pub seed: Option<Spanned<i64>>,
    pub background: Option<Spanned<Vec3>>,
    pub ambient_light: Option<Spanned<Vec3>>,
    pub shadows: Option<Spanned<bool>>,
    pub min_weight: Option<Spanned<f64>>,
    pub bvh: Option<Spanned<bool>>,
    pub adaptive_threshold: Option<Spanned<f64>>,
    pub exposure: Option<Spanned<f64>>,
    pub traversal: Option<Spanned<super::Traversal>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, expecting = "a [camera] table")]
pub struct RawCamera {
    pub position: Spanned<Vec3>,
    pub look_at: Spanned<Vec3>,
    pub up: Option<Spanned<Vec3>>,
    pub fov: Option<Spanned<f64>>,
    pub fov_axis: Option<Spanned<FovAxis>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, expecting = "a material table")]
pub struct RawMaterial {
    pub color: Option<Spanned<Vec3>>,
    pub ambient: Option<Spanned<f64>>,
    pub diffuse: Option<Spanned<f64>>,
    pub specular: Option<Spanned<f64>>,
    pub specular_color: Option<Spanned<Vec3>>,
    pub shininess: Option<Spanned<f64>>,
    pub reflection: Option<Spanned<f64>>,
    pub transmission: Option<Spanned<f64>>,
    pub ior: Option<Spanned<f64>>,
    pub color_texture: Option<Spanned<String>>,
}

/// One flat table for both texture types, as for objects: `load` rejects the other type's keys.
#[derive(Deserialize)]
#[serde(deny_unknown_fields, expecting = "a texture table")]
pub struct RawTexture {
    #[serde(rename = "type")]
    pub kind: Spanned<TextureType>,
    pub colors: Option<Spanned<Exact<Vec3, 2>>>,
    pub file: Option<Spanned<String>>,
    pub mapping: Option<Spanned<Mapping>>,
    pub filter: Option<Spanned<Filter>>,
    pub wrap: Option<Spanned<Wrap>>,
    // Spanned as a whole so that even `transform = []` on a uv texture can be refused where it is.
    pub transform: Option<Spanned<Vec<Spanned<RawTransformStep>>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, expecting = "a light table")]
pub struct RawLight {
    pub position: Spanned<Vec3>,
    pub color: Option<Spanned<Vec3>>,
    pub intensity: Option<Spanned<f64>>,
    pub falloff: Option<Spanned<Falloff>>,
    pub range: Option<Spanned<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, expecting = "a mesh table")]
pub struct RawMesh {
    pub file: Option<Spanned<String>>,
    pub positions: Option<Spanned<Vec<Spanned<Vec3>>>>,
    pub triangles: Option<Spanned<Vec<Spanned<Exact<i64, 3>>>>>,
    pub normals: Option<Spanned<Vec<Spanned<Vec3>>>>,
    pub uvs: Option<Spanned<Vec<Spanned<Exact<f64, 2>>>>>,
    pub icosphere: Option<Spanned<i64>>,
    pub torus: Option<Spanned<Exact<i64, 2>>>,
    pub smooth: Option<Spanned<bool>>,
}

/// One flat table for every object type, the type itself an enum: `load` rejects the keys that
/// do not belong to it. (Serde's tagged enums buffer their content and would lose the spans.)
#[derive(Deserialize)]
#[serde(deny_unknown_fields, expecting = "an object table")]
pub struct RawObject {
    #[serde(rename = "type")]
    pub kind: Spanned<ShapeKind>,
    pub center: Option<Spanned<Vec3>>,
    pub radius: Option<Spanned<f64>>,
    pub min: Option<Spanned<Vec3>>,
    pub max: Option<Spanned<Vec3>>,
    pub point: Option<Spanned<Vec3>>,
    pub normal: Option<Spanned<Vec3>>,
    pub mesh: Option<Spanned<String>>,
    pub material: Option<Spanned<String>>,
    #[serde(default)]
    pub transform: Vec<Spanned<RawTransformStep>>,
}

/// One step of a transform list; exactly one key must be present.
#[derive(Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a transform step, such as { translate = [x, y, z] }"
)]
pub struct RawTransformStep {
    pub translate: Option<Spanned<Vec3>>,
    pub scale: Option<Spanned<RawScale>>,
    pub rotate_x: Option<Spanned<f64>>,
    pub rotate_y: Option<Spanned<f64>>,
    pub rotate_z: Option<Spanned<f64>>,
    pub rotate: Option<Spanned<RawRotate>>,
    pub matrix: Option<Spanned<Exact<Exact<f64, 4>, 4>>>,
}

#[derive(Deserialize)]
#[serde(untagged, expecting = "scale must be a number or an array of length 3")]
pub enum RawScale {
    Uniform(f64),
    PerAxis(Vec3),
}

#[derive(Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a rotation { axis = [x, y, z], degrees = a }"
)]
pub struct RawRotate {
    pub axis: Vec3,
    pub degrees: f64,
}
