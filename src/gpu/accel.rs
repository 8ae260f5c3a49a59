//! The acceleration structures of ray queries (`--traversal hardware`): a BLAS per mesh, built
//! once and shared by its instances, and a TLAS over the mesh instances with their transforms in
//! the view frame, each instance's custom data its index in the kernel's `instances`.

use super::device::Gpu;
use super::interface::SceneArrays;
use crate::scene::ShapeKind;
use anyhow::{bail, Result};
use wgpu::util::DeviceExt;

/// What the bind group holds, and the buffers and BLASes it needs alive.
pub struct MeshAccel {
    pub tlas: wgpu::Tlas,
    _blas: Vec<wgpu::Blas>,
    _buffers: Vec<wgpu::Buffer>,
}

/// Ray queries report an instance's custom data in 24 bits.
const MAX_CUSTOM_DATA: usize = 1 << 24;

pub fn build(gpu: &Gpu, arrays: &SceneArrays) -> Result<MeshAccel> {
    if arrays.instances.len() > MAX_CUSTOM_DATA {
        bail!("ray queries address at most {MAX_CUSTOM_DATA} instances");
    }
    let device = &gpu.device;
    let input = |contents: &[u8]| {
        device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("ray-query input"),
            contents,
            usage: wgpu::BufferUsages::BLAS_INPUT,
        })
    };
    // Every mesh's triangles index the one vertex array (vec4 per vertex, as the kernel's
    // `geometry`): the BLAS reads xyz with a 16-byte stride.
    let vertices = input(bytemuck::cast_slice(&arrays.geometry));
    let mut buffers = Vec::new();
    let mut sizes = Vec::new();
    for m in &arrays.meshes {
        let tris = &arrays.triangles
            [m.first_triangle as usize..(m.first_triangle + m.triangle_count) as usize];
        let indices: Vec<u32> = tris.iter().flat_map(|t| [t[0], t[1], t[2]]).collect();
        buffers.push(input(bytemuck::cast_slice(&indices)));
        sizes.push(wgpu::BlasTriangleGeometrySizeDescriptor {
            vertex_format: wgpu::VertexFormat::Float32x3,
            vertex_count: arrays.geometry.len() as u32,
            index_format: Some(wgpu::IndexFormat::Uint32),
            index_count: Some(indices.len() as u32),
            // Closest-hit queries force opacity per ray; shadow queries force it off and must
            // meet each triangle once.
            flags: wgpu::AccelerationStructureGeometryFlags::OPAQUE
                | wgpu::AccelerationStructureGeometryFlags::NO_DUPLICATE_ANY_HIT_INVOCATION,
        });
    }
    let as_flags = wgpu::AccelerationStructureFlags::PREFER_FAST_TRACE;
    let blas: Vec<wgpu::Blas> = sizes
        .iter()
        .map(|size| {
            device.create_blas(
                &wgpu::CreateBlasDescriptor {
                    label: Some("mesh BLAS"),
                    flags: as_flags,
                    update_mode: wgpu::AccelerationStructureUpdateMode::Build,
                },
                wgpu::BlasGeometrySizeDescriptors::Triangles {
                    descriptors: vec![size.clone()],
                },
            )
        })
        .collect();
    let mesh_instances: Vec<(usize, &super::layout::Instance)> = arrays
        .instances
        .iter()
        .enumerate()
        .filter(|(_, i)| i.kind == ShapeKind::Mesh as u32)
        .collect();
    let mut tlas = device.create_tlas(&wgpu::CreateTlasDescriptor {
        label: Some("mesh TLAS"),
        max_instances: mesh_instances.len().max(1) as u32,
        flags: as_flags,
        update_mode: wgpu::AccelerationStructureUpdateMode::Build,
    });
    for (slot, (index, inst)) in mesh_instances.iter().enumerate() {
        // The TLAS takes three rows of (linear part | translation), as `instances` holds them.
        let transform: [f32; 12] = bytemuck::cast(inst.object_to_world);
        tlas[slot] = Some(wgpu::TlasInstance::new(
            &blas[inst.mesh as usize],
            transform,
            *index as u32,
            0xff,
        ));
    }
    let entries: Vec<wgpu::BlasBuildEntry> = blas
        .iter()
        .zip(&sizes)
        .zip(&buffers)
        .map(|((blas, size), indices)| wgpu::BlasBuildEntry {
            blas,
            geometry: wgpu::BlasGeometries::TriangleGeometries(vec![wgpu::BlasTriangleGeometry {
                size,
                vertex_buffer: &vertices,
                first_vertex: 0,
                vertex_stride: 16,
                index_buffer: Some(indices),
                first_index: Some(0),
                transform_buffer: None,
                transform_buffer_offset: None,
            }]),
        })
        .collect();
    gpu.scoped("building the ray-query acceleration structures", || {
        let mut encoder = device.create_command_encoder(&Default::default());
        encoder.build_acceleration_structures(&entries, [&tlas]);
        gpu.queue.submit([encoder.finish()]);
    })?;
    drop(entries);
    buffers.push(vertices);
    Ok(MeshAccel {
        tlas,
        _blas: blas,
        _buffers: buffers,
    })
}
