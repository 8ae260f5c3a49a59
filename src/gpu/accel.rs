//! The acceleration structures of ray queries (`--traversal hardware`): a BLAS per mesh, built
//! once and shared by its instances, and a TLAS over the mesh instances with their transforms in
//! the view frame, each instance's custom data its index in the kernel's `instances`.

use super::binding::byte_size;
use super::device::Gpu;
use super::interface::SceneArrays;
use super::layout::Instance;
use crate::scene::ShapeKind;
use anyhow::{anyhow, Result};

/// What the bind group holds, and the buffers and BLASes it needs alive.
pub struct MeshAccel {
    pub tlas: wgpu::Tlas,
    _blas: Vec<wgpu::Blas>,
    _buffers: Vec<wgpu::Buffer>,
}

/// Ray queries report an instance's custom data in 24 bits.
const MAX_CUSTOM_DATA: usize = 1 << 24;

/// The mesh instances, with their indices in the kernel's `instances`: the TLAS's instances.
fn mesh_instances(arrays: &SceneArrays) -> impl Iterator<Item = (usize, &Instance)> {
    (arrays.instances.iter().enumerate()).filter(|(_, i)| i.kind == ShapeKind::Mesh as u32)
}

/// Why the ray queries cannot hold a scene, and the mesh that goes beyond, where one does.
#[derive(Debug)]
pub struct Unfit {
    pub message: String,
    pub mesh: Option<usize>,
}

/// Whether the scene's meshes fit the adapter's ray queries as `build` makes them: one BLAS a
/// mesh over the one vertex buffer, its indices a buffer of their own, and one TLAS over the
/// mesh instances. The plan asks before it chooses them, so that `--traversal auto` can take the
/// kernel's own walks instead and `hardware` is refused as beyond the adapter.
pub fn fits(
    arrays: &SceneArrays,
    limits: &wgpu::Limits,
    device: &str,
    mesh_name: &dyn Fn(usize) -> String,
) -> Result<(), Unfit> {
    let whole = |message| {
        Err(Unfit {
            message,
            mesh: None,
        })
    };
    let instances = arrays.instances.len();
    if instances > MAX_CUSTOM_DATA {
        return whole(format!(
            "the scene has {instances} instances, but ray queries address at most {MAX_CUSTOM_DATA}"
        ));
    }
    let count = mesh_instances(arrays).count();
    if count as u64 > limits.max_tlas_instance_count as u64 {
        return whole(format!(
            "the scene has {count} mesh instances, but {device}'s ray queries take at most {} in one TLAS",
            limits.max_tlas_instance_count
        ));
    }
    if !arrays.meshes.is_empty() && limits.max_blas_geometry_count == 0 {
        return whole(format!("{device}'s ray queries take no BLAS geometry"));
    }
    let vertices = std::mem::size_of_val(arrays.geometry.as_slice()) as u64;
    if vertices > limits.max_buffer_size || arrays.geometry.len() > u32::MAX as usize {
        return whole(format!(
            "the ray queries' vertex buffer would take {}, but {device} allows {} per buffer",
            byte_size(vertices),
            byte_size(limits.max_buffer_size)
        ));
    }
    for (i, m) in arrays.meshes.iter().enumerate() {
        let indices = m.triangle_count as u64 * 12;
        if m.triangle_count > limits.max_blas_primitive_count || indices > limits.max_buffer_size {
            let most = (limits.max_blas_primitive_count)
                .min((limits.max_buffer_size / 12).min(u32::MAX as u64) as u32);
            return Err(Unfit {
                message: format!(
                    "{} has {} triangles, but {device}'s ray queries take at most {most} in one BLAS",
                    mesh_name(i),
                    m.triangle_count,
                ),
                mesh: Some(i),
            });
        }
    }
    Ok(())
}

/// The acceleration structures, built inside one error scope: a buffer or structure the device
/// cannot make is this render's error. What `fits` refuses is refused here too, for callers
/// without a plan (the probes).
pub fn build(gpu: &Gpu, arrays: &SceneArrays) -> Result<MeshAccel> {
    let mesh_name = |i| format!("mesh {i}");
    fits(arrays, &gpu.limits, &gpu.info.name, &mesh_name).map_err(|e| anyhow!(e.message))?;
    gpu.scoped("building the ray-query acceleration structures", || {
        build_in_scope(gpu, arrays)
    })
}

fn build_in_scope(gpu: &Gpu, arrays: &SceneArrays) -> MeshAccel {
    let device = &gpu.device;
    let input = |contents: &[u8]| {
        gpu.buffer_with("ray-query input", contents, wgpu::BufferUsages::BLAS_INPUT)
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
    let listed: Vec<(usize, &Instance)> = mesh_instances(arrays).collect();
    let mut tlas = device.create_tlas(&wgpu::CreateTlasDescriptor {
        label: Some("mesh TLAS"),
        max_instances: listed.len().max(1) as u32,
        flags: as_flags,
        update_mode: wgpu::AccelerationStructureUpdateMode::Build,
    });
    for (slot, (index, inst)) in listed.iter().enumerate() {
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
    let mut encoder = device.create_command_encoder(&Default::default());
    encoder.build_acceleration_structures(&entries, [&tlas]);
    gpu.queue.submit([encoder.finish()]);
    drop(entries);
    buffers.push(vertices);
    MeshAccel {
        tlas,
        _blas: blas,
        _buffers: buffers,
    }
}
