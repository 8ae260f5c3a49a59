//! What a scene actually uses, so that renderers can skip the rest.

use super::{Instance, Material, Scene, ShapeKind};
use std::collections::BTreeSet;
use std::fmt;

impl Scene {
    /// A warning for each material that adds energy: reflection and transmission above 1 in
    /// sum, where a ray reflects or transmits (a material an object wears, `max_depth` above
    /// 0). Not among `warnings`, since the depth the render takes may be the command line's.
    pub fn energy_warnings(&self) -> Vec<super::Warning> {
        if self.render.max_depth == 0 {
            return Vec::new();
        }
        self.materials
            .iter()
            .zip(self.material_names.iter().zip(&self.material_places))
            .zip(worn(self.materials.len(), &self.instances))
            .filter(|&((m, _), worn)| worn && m.reflection + m.transmission > 1.0)
            .map(|((m, (name, &location)), _)| super::Warning {
                text: energy_warning(name, m),
                location,
            })
            .collect()
    }
}

/// Which of `count` materials an object of `instances` wears.
pub(super) fn worn(count: usize, instances: &[Instance]) -> Vec<bool> {
    let mut worn = vec![false; count];
    for inst in instances {
        worn[inst.material as usize] = true;
    }
    worn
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
    format!("material {name:?}: reflection + transmission = {sum} > 1 adds energy")
}

#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Features {
    pub shapes: BTreeSet<ShapeKind>,
    /// Rays go through the top-level BVH over instances.
    pub tlas: bool,
    /// Rays go through the mesh BVHs (`[render] bvh`); else every triangle is tested.
    pub bvh: bool,
    pub smooth_normals: bool,
    /// Reflected and refracted rays are traced: a worn material reflects or transmits and the
    /// depth that can matter is above 0 (at `max_depth = 0` none is, and the kernel drops them).
    pub reflection: bool,
    pub transmission: bool,
    /// Shadow rays pass through transmissive surfaces (which they do whatever the depth).
    pub transmissive_shadows: bool,
    pub highlight: bool,
    /// A material some object uses has a colour texture; `image_textures`: an image one.
    pub textures: bool,
    pub image_textures: bool,
    pub lights: usize,
    /// Lights are tested for occlusion (`[render] shadows`).
    pub shadows: bool,
    /// The deepest secondary ray that can contribute: 0 when nothing reflects or transmits.
    pub depth: u32,
}

impl Features {
    pub fn of(scene: &Scene) -> Features {
        let used = |i: u32| &scene.materials[i as usize];
        let mut f = Features {
            shapes: BTreeSet::new(),
            tlas: scene.uses_tlas(),
            bvh: scene.render.bvh,
            smooth_normals: false,
            reflection: false,
            transmission: false,
            transmissive_shadows: false,
            highlight: false,
            textures: false,
            image_textures: false,
            lights: scene.lights.len(),
            shadows: scene.render.shadows && !scene.lights.is_empty(),
            depth: 0,
        };
        for inst in &scene.instances {
            f.shapes.insert(inst.shape.kind());
            if let crate::scene::Shape::Mesh { mesh } = inst.shape {
                f.smooth_normals |= scene.meshes[mesh as usize].normals().is_some();
            }
            let m = used(inst.material);
            f.reflection |= m.reflection > 0.0;
            f.transmission |= m.transmission > 0.0;
            f.highlight |= m.specular > 0.0;
            if let Some(t) = m.color_texture {
                f.textures = true;
                f.image_textures |= matches!(
                    scene.textures[t as usize].kind,
                    crate::scene::TextureKind::Image { .. }
                );
            }
        }
        f.transmissive_shadows = f.shadows && f.transmission;
        if f.reflection || f.transmission {
            f.depth = scene.render.max_depth.min(pruned_depth(scene));
        }
        f.reflection &= f.depth > 0;
        f.transmission &= f.depth > 0;
        f
    }
}

/// With pruning, a ray at depth k weighs at most r^k, r the largest kr + kt of any surface: past
/// log(min_weight) / log(r) every ray is pruned (plus one level for rounding).
fn pruned_depth(scene: &Scene) -> u32 {
    let r = scene
        .instances
        .iter()
        .map(|i| {
            let m = &scene.materials[i.material as usize];
            m.reflection + m.transmission
        })
        .fold(0.0, f64::max);
    let w = scene.render.min_weight;
    // Called only where some surface reflects or transmits, so r > 0 and ln r is finite.
    if w <= 0.0 || r >= 1.0 {
        return u32::MAX;
    }
    (w.ln() / r.ln()).floor().min(u32::MAX as f64 - 1.0) as u32 + 1
}

impl fmt::Display for Features {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let shapes: Vec<_> = self.shapes.iter().map(|k| k.name()).collect();
        let mut used = vec![format!(
            "shapes: {}",
            if shapes.is_empty() {
                "none".into()
            } else {
                shapes.join(" ")
            }
        )];
        for (on, name) in [
            (self.tlas, "top-level BVH"),
            (!self.bvh, "BVHs off"),
            (self.smooth_normals, "smooth normals"),
            (self.highlight, "highlights"),
            (self.textures && !self.image_textures, "checker textures"),
            (self.image_textures, "image textures"),
            (self.shadows, "shadows"),
            (self.reflection, "reflection"),
            (self.transmission, "refraction"),
            // A transmissive surface between a point and a light lets light through.
            (self.transmissive_shadows, "transmissive shadows"),
        ] {
            if on {
                used.push(name.to_string());
            }
        }
        used.push(format!("secondary depth {}", self.depth));
        write!(f, "{}", used.join(", "))
    }
}

#[cfg(test)]
mod tests {
    use crate::scene::load_str;
    use std::path::Path;

    fn depth(max_depth: u32, min_weight: f64, reflection: f64) -> u32 {
        let text = format!(
            "[render]\nmax_depth = {max_depth}\nmin_weight = {min_weight:?}\n\
             [camera]\nposition = [0.0, 0.0, 5.0]\nlook_at = [0.0, 0.0, 0.0]\n\
             [materials.m]\nreflection = {reflection:?}\n\
             [[objects]]\ntype = \"sphere\"\ncenter = [0.0, 0.0, 0.0]\nradius = 1.0\nmaterial = \"m\"\n"
        );
        load_str(&text, Path::new("t.toml"), Path::new("."))
            .unwrap()
            .features()
            .depth
    }

    #[test]
    fn pruning_bounds_the_depth_that_matters() {
        // 0.5^10 = 1/1024 is still traced, 0.5^11 is not: the bound is one past it.
        assert_eq!(depth(20, 1.0 / 1024.0, 0.5), 11);
        assert_eq!(depth(8, 1.0 / 1024.0, 0.5), 8);
        assert_eq!(depth(20, 0.0, 0.5), 20);
        assert_eq!(depth(20, 1.0 / 1024.0, 1.0), 20);
        assert_eq!(depth(20, 1.0 / 1024.0, 0.0), 0);
    }

    fn features(max_depth: u32, shadows: bool) -> String {
        let text = format!(
            "[render]\nmax_depth = {max_depth}\nshadows = {shadows}\n\
             [camera]\nposition = [0.0, 0.0, 5.0]\nlook_at = [0.0, 0.0, 0.0]\n\
             [[lights]]\nposition = [0.0, 5.0, 5.0]\n\
             [materials.glass]\nreflection = 0.1\ntransmission = 0.9\n\
             [[objects]]\ntype = \"sphere\"\ncenter = [0.0, 0.0, 0.0]\nradius = 1.0\nmaterial = \"glass\"\n"
        );
        let scene = load_str(&text, Path::new("t.toml"), Path::new(".")).unwrap();
        scene.features().to_string()
    }

    #[test]
    fn secondary_rays_only_where_the_depth_lets_them_matter() {
        let deep = features(5, true);
        assert!(
            deep.contains("reflection, refraction, transmissive shadows"),
            "{deep}"
        );
        assert!(deep.ends_with("secondary depth 5"), "{deep}");
        // At depth 0 no ray reflects or refracts, but shadow rays still cross the glass.
        let flat = features(0, true);
        assert!(
            !flat.contains("reflection") && !flat.contains("refraction"),
            "{flat}"
        );
        assert!(flat.contains("shadows, transmissive shadows"), "{flat}");
        assert!(flat.ends_with("secondary depth 0"), "{flat}");
        let unshadowed = features(5, false);
        assert!(!unshadowed.contains("shadows"), "{unshadowed}");
    }
}
