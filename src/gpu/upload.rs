//! The scene on the GPU: its arrays uploaded, the kernel compiled and bound, and the tile's
//! accumulator and the counters allocated. Built once per render; every tile reuses it.

use super::device::{Gpu, WRITE_PIECE};
use super::interface::{
    array_binding, part_binding, ArrayBinding, ACCUM_BINDING, COUNTERS_BINDING, MESH_TLAS_BINDING,
    PARAMS_BINDING,
};
use super::kernel::{self, ENTRY_POINT};
use super::layout::Params;
use super::pipeline::{self, Kernel};
use super::plan::Plan;
use anyhow::Result;
use std::sync::Arc;

pub struct UploadedScene {
    pub kernel: Arc<Kernel>,
    pub bind_group: wgpu::BindGroup,
    pub params: wgpu::Buffer,
    /// Sums of the samples traced so far, per pixel of one tile (or per slot of a pixel where a
    /// pass traces an invocation per sample: `Plan::accum_bytes`).
    pub accum: wgpu::Buffer,
    pub counters: wgpu::Buffer,
    /// Kept alive for the bind group.
    _arrays: Vec<wgpu::Buffer>,
    _accel: Option<super::accel::MeshAccel>,
}

impl UploadedScene {
    pub fn new(gpu: &Gpu, plan: &Plan) -> Result<UploadedScene> {
        let config = plan.config;
        let kernel = pipeline::kernel(gpu, config, ENTRY_POINT, || kernel::source(&config))?;
        host_memory_for(gpu, plan)?;
        let (params, accum, counters, arrays) = gpu.scoped("uploading the scene", || {
            let storage = wgpu::BufferUsages::STORAGE
                | wgpu::BufferUsages::COPY_SRC
                | wgpu::BufferUsages::COPY_DST;
            let buffer = |label, size, usage| {
                gpu.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some(label),
                    size,
                    usage,
                    mapped_at_creation: false,
                })
            };
            let params = buffer(
                "params",
                std::mem::size_of::<Params>() as u64,
                wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            );
            let accum = buffer("accum", plan.accum_bytes(), storage);
            let counters = buffer("counters", plan.counter_bytes(), storage);
            let mut arrays = Vec::new();
            let packed = plan.packed.arrays.bytes();
            for (i, a) in plan.arrays.iter().enumerate() {
                for (part, p) in a.parts.iter().enumerate() {
                    let binding = match part {
                        0 => array_binding(i),
                        p => part_binding(i, p as u32),
                    };
                    let usage = match a.binding {
                        ArrayBinding::Uniform(_) => wgpu::BufferUsages::UNIFORM,
                        _ => wgpu::BufferUsages::STORAGE,
                    };
                    let b = gpu.buffer_with("scene array", &p.bytes(packed[i]), usage);
                    arrays.push((binding, b));
                }
            }
            (params, accum, counters, arrays)
        })?;
        let mut buffers: Vec<(u32, &wgpu::Buffer)> = vec![
            (PARAMS_BINDING, &params),
            (ACCUM_BINDING, &accum),
            (COUNTERS_BINDING, &counters),
        ];
        buffers.extend(arrays.iter().map(|(b, buf)| (*b, buf)));
        let accel = match config.features.ray_query {
            true => Some(super::accel::build(gpu, &plan.packed.arrays)?),
            false => None,
        };
        let tlas = accel.as_ref().map(|a| (MESH_TLAS_BINDING, &a.tlas));
        let bind_group = pipeline::bind_group(gpu, &kernel, &buffers, tlas)?;
        Ok(UploadedScene {
            kernel,
            bind_group,
            params,
            accum,
            counters,
            _arrays: arrays.into_iter().map(|(_, b)| b).collect(),
            _accel: accel,
        })
    }
}

/// The buffers, in this machine's memory where the device is its CPU (lavapipe), and wgpu's
/// staging (at most two pieces, `Gpu::buffer_with`), asked of the allocator first: where it
/// cannot grant them, wgpu writes into a staging buffer that was not mapped, a segmentation
/// fault. On a CPU device three pieces: with one, a cap 50 MB above the refusal still faulted.
fn host_memory_for(gpu: &Gpu, plan: &Plan) -> Result<()> {
    let parts = || plan.arrays.iter().flat_map(|a| &a.parts).map(|p| p.size);
    let buffers = parts().sum::<u64>() + plan.accum_bytes() + plan.counter_bytes();
    let piece = parts().max().unwrap_or(0).min(WRITE_PIECE as u64);
    let host = match gpu.info.device_type {
        wgpu::DeviceType::Cpu => buffers + 3 * piece,
        _ => 2 * piece,
    };
    if !crate::files::can_allocate(host) {
        return Err(crate::files::Unaffordable(format!(
            "the scene's buffers need about {} of this machine's memory on {}, which it \
             cannot allocate",
            crate::files::gib(host),
            gpu.info.name
        ))
        .into());
    }
    Ok(())
}
