//! Runs single kernel functions on the GPU so that tests can compare their bits with the CPU port.

use super::device::Gpu;
use super::kernel;
use super::layout::Params;
use super::render::{pipeline, read_back};
use crate::scene::{RenderSettings, SamplerKind};
use anyhow::Result;
use bytemuck::Zeroable;
use wgpu::util::DeviceExt;

fn run(
    gpu: &Gpu,
    entry: &'static str,
    sampler: SamplerKind,
    params: Params,
    geometry: Option<&[[f32; 4]]>,
    outputs: u32,
) -> Result<Vec<[f32; 4]>> {
    let config = kernel::KernelConfig::generic(1, sampler);
    let pipeline = pipeline(gpu, config, entry, || kernel::probe_source(&config))?;
    let init = |label, bytes: &[u8], usage| {
        gpu.device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: bytes,
                usage,
            })
    };
    let params_buf = init(
        "probe params",
        bytemuck::bytes_of(&params),
        wgpu::BufferUsages::UNIFORM,
    );
    let out = init(
        "probe out",
        &vec![0u8; outputs as usize * 16],
        wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
    );
    let geo = geometry.map(|g| {
        init(
            "probe geometry",
            bytemuck::cast_slice(g),
            wgpu::BufferUsages::STORAGE,
        )
    });
    let mut entries = vec![
        wgpu::BindGroupEntry {
            binding: 0,
            resource: params_buf.as_entire_binding(),
        },
        wgpu::BindGroupEntry {
            binding: 7,
            resource: out.as_entire_binding(),
        },
    ];
    if let Some(g) = &geo {
        entries.push(wgpu::BindGroupEntry {
            binding: 2,
            resource: g.as_entire_binding(),
        });
    }
    let bind_group = gpu.scoped("binding the probe", || {
        gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(entry),
            layout: &pipeline.get_bind_group_layout(0),
            entries: &entries,
        })
    })?;
    let mut encoder = gpu.device.create_command_encoder(&Default::default());
    {
        let mut pass = encoder.begin_compute_pass(&Default::default());
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &bind_group, &[]);
        pass.dispatch_workgroups(outputs.div_ceil(64), 1, 1);
    }
    gpu.queue.submit([encoder.finish()]);
    gpu.wait()?;
    read_back(gpu, &out)
}

/// The kernel's `sample_offset` for every (pixel, sample) with pixel < pixels.
pub fn sample_offsets(gpu: &Gpu, render: &RenderSettings, pixels: u32) -> Result<Vec<[f32; 2]>> {
    let n = pixels * render.samples;
    let params = Params {
        samples: render.samples,
        seed: render.seed,
        grid_side: crate::scene::grid_side(render.samples).unwrap_or(1),
        sample_end: n,
        ..Params::zeroed()
    };
    Ok(run(gpu, "probe_samples", render.sampler, params, None, n)?
        .iter()
        .map(|v| [v[0], v[1]])
        .collect())
}

/// The kernel's `offset_ray_origin` for each (point, normal).
pub fn offsets(gpu: &Gpu, cases: &[([f32; 3], [f32; 3])]) -> Result<Vec<[f32; 3]>> {
    let geometry: Vec<[f32; 4]> = cases
        .iter()
        .flat_map(|(p, n)| [[p[0], p[1], p[2], 0.0], [n[0], n[1], n[2], 0.0]])
        .collect();
    let params = Params {
        sample_end: cases.len() as u32,
        ..Params::zeroed()
    };
    Ok(run(
        gpu,
        "probe_offsets",
        SamplerKind::Uniform,
        params,
        Some(&geometry),
        cases.len() as u32,
    )?
    .iter()
    .map(|v| [v[0], v[1], v[2]])
    .collect())
}
