//! What a scene actually uses, so that renderers can skip the rest.

use super::{Scene, ShapeKind};
use std::collections::BTreeSet;
use std::fmt;

#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Features {
    pub shapes: BTreeSet<ShapeKind>,
    pub smooth_normals: bool,
    pub reflection: bool,
    pub transmission: bool,
    pub highlight: bool,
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
            smooth_normals: false,
            reflection: false,
            transmission: false,
            highlight: false,
            lights: scene.lights.len(),
            shadows: scene.render.shadows && !scene.lights.is_empty(),
            depth: 0,
        };
        for inst in &scene.instances {
            f.shapes.insert(inst.shape.kind());
            if let crate::scene::Shape::Mesh { mesh } = inst.shape {
                f.smooth_normals |= scene.meshes[mesh as usize].normals.is_some();
            }
            let m = used(inst.material);
            f.reflection |= m.reflection > 0.0;
            f.transmission |= m.transmission > 0.0;
            f.highlight |= m.specular > 0.0;
        }
        if f.reflection || f.transmission {
            f.depth = scene.render.max_depth;
        }
        f
    }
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
            (self.smooth_normals, "smooth normals"),
            (self.highlight, "highlights"),
            (self.shadows, "shadows"),
            (self.reflection, "reflection"),
            (self.transmission, "refraction"),
            // A transmissive surface between a point and a light lets light through.
            (self.transmission, "transmissive shadows"),
        ] {
            if on {
                used.push(name.to_string());
            }
        }
        used.push(format!("secondary depth {}", self.depth));
        write!(f, "{}", used.join(", "))
    }
}
