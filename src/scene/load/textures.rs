//! `[textures.NAME]`, and the checks that each texture can show where it is worn.

use crate::scene::raw::*;
use crate::scene::texture::{
    self, Filter, Image, Mapping, Texture, TextureKind, TextureType, Wrap,
};
use crate::scene::{Instance, Material, Mesh, Shape, MAX_RADIANCE};
use glam::DVec3;
use std::collections::HashMap;
use std::path::PathBuf;
use toml::Spanned;

use super::context::{LoadResult, Loader};

/// The textures and the images they read, with the index of each texture's name.
pub(super) struct Textures {
    pub(super) textures: Vec<Texture>,
    /// Where each texture is named in the scene file (a byte offset), for its warnings.
    places: Vec<usize>,
    pub(super) images: Vec<Image>,
    pub(super) index: HashMap<String, u32>,
}

impl Loader<'_> {
    /// `[textures.NAME]`, each image file read once however many textures name it.
    pub(super) fn textures(
        &mut self,
        raw: &std::collections::BTreeMap<Spanned<String>, Spanned<RawTexture>>,
    ) -> LoadResult<Textures> {
        let mut out = Textures {
            textures: Vec::new(),
            places: Vec::new(),
            images: Vec::new(),
            index: HashMap::new(),
        };
        let mut files: HashMap<PathBuf, u32> = HashMap::new();
        for (name, t) in in_file_order(raw) {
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
                    // A uv lookup reads the mesh's coordinates, not a point a transform moves.
                    let uv = r
                        .mapping
                        .as_ref()
                        .is_some_and(|m| *m.get_ref() == Mapping::Uv);
                    if let (true, Some(steps)) = (uv, &r.transform) {
                        return self.err(
                            steps.span(),
                            "key `transform` does not belong to a uv-mapped texture: it reads the mesh's texture coordinates as they are".to_string(),
                        );
                    }
                    let Some(file) = &r.file else {
                        return self.err(
                            t.span(),
                            format!("image texture {:?} needs `file`", name.get_ref()),
                        );
                    };
                    let path = self.named_file(file)?;
                    let image = match files.get(&path) {
                        Some(&i) => i,
                        None => {
                            let bytes = crate::files::read_file(&path).or_else(|e| {
                                self.err(
                                    file.span(),
                                    format!("cannot read image {}: {e}", path.display()),
                                )
                            })?;
                            self.sources.read(&path, &bytes);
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
                transform: self.transform(r.transform.as_ref().map_or(&[], |t| t.get_ref()))?,
            });
            out.places.push(name.span().start);
        }
        Ok(out)
    }

    /// An object whose texture maps by `uv` must be a mesh with texture coordinates.
    pub(super) fn texture_coordinates(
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
                "mesh {:?}, which has no texture coordinates, one for every vertex",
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
                "texture {:?} has mapping = \"uv\" but is on {what} (give it `mapping = \"planar\"` or \"spherical\", or a mesh with uvs)",
                texture.name
            ),
        )
    }

    /// Textures that cannot show: on no material, or only on materials no object wears.
    pub(super) fn warn_of_unused_textures(
        &mut self,
        textures: &Textures,
        materials: &[Material],
        worn: &[bool],
        material_names: &[String],
    ) {
        for (i, (t, &at)) in textures.textures.iter().zip(&textures.places).enumerate() {
            let on: Vec<usize> = (0..materials.len())
                .filter(|&m| materials[m].color_texture == Some(i as u32))
                .collect();
            if on.is_empty() {
                self.warn(at..at, format!("texture {:?} is on no material", t.name));
            } else if !on.iter().any(|&m| worn[m]) {
                let names: Vec<String> = on
                    .iter()
                    .map(|&m| format!("{:?}", material_names[m]))
                    .collect();
                self.warn(
                    at..at,
                    format!(
                        "texture {:?} is on material {}, which no object wears",
                        t.name,
                        names.join(", ")
                    ),
                );
            }
        }
    }
}
