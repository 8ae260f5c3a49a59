//! `[materials.NAME]` and `[[lights]]`.

use crate::scene::raw::*;
use crate::scene::{Falloff, Light, Material, MAX_RADIANCE};
use glam::DVec3;
use std::collections::HashMap;
use toml::Spanned;

use super::context::{LoadResult, Loader};

impl Loader<'_> {
    pub(super) fn material(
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
                        return self.err(t.span(), format!("unknown texture {:?}", t.get_ref()))
                    }
                },
            },
        };
        Ok(material)
    }

    pub(super) fn light(&self, l: &Spanned<RawLight>) -> LoadResult<Light> {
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
        let range = match &raw.range {
            None => None,
            Some(r) => match self.finite(r, "light range")? {
                x if x > 0.0 => Some(x),
                _ => return self.err(r.span(), "light range must be positive"),
            },
        };
        Ok(Light {
            position,
            emission,
            falloff,
            range,
        })
    }
}
