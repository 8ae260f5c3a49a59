//! The GPU data layout, declared once: `#[repr(C)]` structs that mirror `shaders/layout.wgsl`.
//! `tests` below checks every size and member offset against the WGSL as naga lays it out.

use bytemuck::{Pod, Zeroable};

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct Params {
    pub origin: [f32; 3],
    pub width: u32,
    pub forward: [f32; 3],
    pub height: u32,
    pub right: [f32; 3],
    pub samples: u32,
    pub up: [f32; 3],
    pub max_depth: u32,
    pub background: [f32; 3],
    pub shadows: u32,
    pub ambient_light: [f32; 3],
    pub seed: u32,
    pub grid_side: u32,
    pub instance_count: u32,
    pub light_count: u32,
    pub block_count: u32,
    pub tile_origin: [u32; 2],
    pub tile_size: [u32; 2],
    pub sample_begin: u32,
    pub sample_end: u32,
    pub counter_slot: u32,
    pub blocks_x: u32,
    pub kind_start: [u32; 4],
    pub min_weight: f32,
    pub use_bvh: u32,
    pub tlas_first_node: u32,
    pub unbounded_count: u32,
    pub entries: u32,
    pub pad: [u32; 3],
}

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct Instance {
    pub object_to_world: [[f32; 4]; 3],
    pub world_to_object: [[f32; 4]; 3],
    pub shape: [[f32; 4]; 2],
    pub kind: u32,
    pub mesh: u32,
    pub material: u32,
    pub transmission: f32,
    pub order: u32,
    pub pad0: u32,
    pub pad1: u32,
    pub pad2: u32,
}

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct Mesh {
    pub first_triangle: u32,
    pub triangle_count: u32,
    pub first_node: u32,
    pub normal_offset: u32,
    pub uv_offset: u32,
    pub pad0: u32,
    pub pad1: u32,
    pub pad2: u32,
}

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct Material {
    pub color: [f32; 3],
    pub ambient: f32,
    pub specular_color: [f32; 3],
    pub specular: f32,
    pub diffuse: f32,
    pub shininess: f32,
    pub reflection: f32,
    pub transmission: f32,
    pub ior: f32,
    pub color_texture: u32,
    pub pad1: f32,
    pub pad2: f32,
}

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct Texture {
    pub to_texture: [[f32; 4]; 3],
    pub color0: [f32; 3],
    pub kind: u32,
    pub color1: [f32; 3],
    pub mapping: u32,
    pub width: u32,
    pub height: u32,
    pub first_texel: u32,
    pub sampling: u32,
}

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct Light {
    pub position: [f32; 3],
    pub falloff: u32,
    pub emission: [f32; 3],
    /// In view units; 0 where the light reaches everywhere.
    pub range: f32,
}

/// A shared struct as Rust lays it out: name, size, and each member's name and byte offset.
#[cfg(test)]
pub type DeclaredLayout = (&'static str, usize, Vec<(&'static str, usize)>);

/// Every shared struct, for the layout test.
#[cfg(test)]
pub fn declared_layouts() -> Vec<DeclaredLayout> {
    macro_rules! layout {
        ($t:ident { $($f:ident),* $(,)? }) => {
            (stringify!($t), std::mem::size_of::<$t>(), vec![$((stringify!($f), std::mem::offset_of!($t, $f))),*])
        };
    }
    vec![
        layout!(Params {
            origin,
            width,
            forward,
            height,
            right,
            samples,
            up,
            max_depth,
            background,
            shadows,
            ambient_light,
            seed,
            grid_side,
            instance_count,
            light_count,
            block_count,
            tile_origin,
            tile_size,
            sample_begin,
            sample_end,
            counter_slot,
            blocks_x,
            kind_start,
            min_weight,
            use_bvh,
            tlas_first_node,
            unbounded_count,
            entries
        }),
        layout!(Instance {
            object_to_world,
            world_to_object,
            shape,
            kind,
            mesh,
            material,
            transmission,
            order,
            pad0,
            pad1,
            pad2
        }),
        layout!(Mesh {
            first_triangle,
            triangle_count,
            first_node,
            normal_offset,
            uv_offset,
            pad0,
            pad1,
            pad2
        }),
        layout!(Material {
            color,
            ambient,
            specular_color,
            specular,
            diffuse,
            shininess,
            reflection,
            transmission,
            ior,
            color_texture,
            pad1,
            pad2
        }),
        layout!(Texture {
            to_texture,
            color0,
            kind,
            color1,
            mapping,
            width,
            height,
            first_texel,
            sampling
        }),
        layout!(Light {
            position,
            falloff,
            emission,
            range
        }),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rust_structs_match_the_wgsl_structs() {
        let module = super::super::kernel::parse_module(&super::super::kernel::source(
            &super::super::kernel::KernelConfig::generic(1, crate::scene::SamplerKind::Grid),
        ))
        .unwrap();
        let mut layouter = naga::proc::Layouter::default();
        layouter.update(module.to_ctx()).unwrap();
        for (name, size, fields) in declared_layouts() {
            let (handle, ty) = module
                .types
                .iter()
                .find(|(_, t)| t.name.as_deref() == Some(name))
                .unwrap_or_else(|| panic!("struct {name} is not in the WGSL"));
            let naga::TypeInner::Struct { members, span } = &ty.inner else {
                panic!("{name} is not a struct in the WGSL");
            };
            assert_eq!(*span as usize, size, "size of {name}");
            assert_eq!(layouter[handle].size as usize, size, "size of {name}");
            let wgsl: Vec<(&str, usize)> = members
                .iter()
                .map(|m| (m.name.as_deref().unwrap_or("?"), m.offset as usize))
                .collect();
            assert_eq!(wgsl, fields, "members and offsets of {name}");
            assert_eq!(
                size % layouter[handle].alignment.round_up(1) as usize,
                0,
                "alignment of {name}"
            );
        }
    }
}
