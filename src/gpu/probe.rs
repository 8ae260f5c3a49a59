//! Runs single kernel functions on the GPU so that tests can compare their bits with the CPU port.

use super::device::Gpu;
use super::kernel;
use super::layout::Params;
use super::pack::{pack, view_transform};
use super::render::{pipeline, read_back};
use crate::scene::{RenderSettings, SamplerKind, Scene};
use anyhow::Result;
use bytemuck::Zeroable;
use wgpu::util::DeviceExt;

/// One probe dispatch: `invocations` runs of `entry`, reading and writing `io` (binding 7) and
/// reading the extra bindings given.
struct Probe<'a> {
    entry: &'static str,
    sampler: SamplerKind,
    params: Params,
    bindings: Vec<(u32, &'a [u8])>,
    io: Vec<[f32; 4]>,
    invocations: u32,
}

fn run(gpu: &Gpu, probe: Probe) -> Result<Vec<[f32; 4]>> {
    let config = kernel::KernelConfig::generic(1, probe.sampler);
    let pipeline = pipeline(gpu, config, probe.entry, || kernel::probe_source(&config))?;
    let init = |label, bytes: &[u8], usage| {
        gpu.device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: bytes,
                usage,
            })
    };
    let params = init(
        "probe params",
        bytemuck::bytes_of(&probe.params),
        wgpu::BufferUsages::UNIFORM,
    );
    let io = init(
        "probe io",
        bytemuck::cast_slice(&probe.io),
        wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
    );
    let inputs: Vec<(u32, wgpu::Buffer)> = probe
        .bindings
        .iter()
        .map(|&(b, bytes)| (b, init("probe input", bytes, wgpu::BufferUsages::STORAGE)))
        .collect();
    let mut entries = vec![
        wgpu::BindGroupEntry {
            binding: 0,
            resource: params.as_entire_binding(),
        },
        wgpu::BindGroupEntry {
            binding: 7,
            resource: io.as_entire_binding(),
        },
    ];
    for (binding, buffer) in &inputs {
        entries.push(wgpu::BindGroupEntry {
            binding: *binding,
            resource: buffer.as_entire_binding(),
        });
    }
    let bind_group = gpu.scoped("binding the probe", || {
        gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(probe.entry),
            layout: &pipeline.get_bind_group_layout(0),
            entries: &entries,
        })
    })?;
    let mut encoder = gpu.device.create_command_encoder(&Default::default());
    {
        let mut pass = encoder.begin_compute_pass(&Default::default());
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &bind_group, &[]);
        pass.dispatch_workgroups(probe.invocations.div_ceil(64), 1, 1);
    }
    gpu.queue.submit([encoder.finish()]);
    gpu.wait()?;
    read_back(gpu, &io)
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
    let probe = Probe {
        entry: "probe_samples",
        sampler: render.sampler,
        params,
        bindings: Vec::new(),
        io: vec![[0.0; 4]; n as usize],
        invocations: n,
    };
    Ok(run(gpu, probe)?.iter().map(|v| [v[0], v[1]]).collect())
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
    let probe = Probe {
        entry: "probe_offsets",
        sampler: SamplerKind::Uniform,
        params,
        bindings: vec![(2, bytemuck::cast_slice(&geometry))],
        io: vec![[0.0; 4]; cases.len()],
        invocations: cases.len() as u32,
    };
    Ok(run(gpu, probe)?
        .iter()
        .map(|v| [v[0], v[1], v[2]])
        .collect())
}

/// The kernel's `closest_hit` for each world-space ray (origin, direction) of the scene packed
/// as for a render. Rays are moved to the view frame in f32 (exactly, when the camera is at the
/// origin: the view scale is a power of two). The hit's t along the given direction, or None.
pub fn closest_hits(
    gpu: &Gpu,
    scene: &Scene,
    rays: &[([f32; 3], [f32; 3])],
) -> Result<Vec<Option<f32>>> {
    let packed = pack(scene);
    let view = view_transform(scene);
    let (eye, scale) = (
        scene.camera.position.as_vec3(),
        view.matrix3.x_axis.x as f32,
    );
    let params = Params {
        sample_end: rays.len() as u32,
        ..packed.params
    };
    let io = rays
        .iter()
        .flat_map(|(o, d)| {
            let o = (glam::Vec3::from_array(*o) - eye) * scale;
            let d = glam::Vec3::from_array(*d) * scale;
            [o.extend(0.0).to_array(), d.extend(0.0).to_array()]
        })
        .collect();
    let probe = Probe {
        entry: "probe_hits",
        sampler: SamplerKind::Uniform,
        params,
        bindings: vec![
            (1, bytemuck::cast_slice(&packed.instances)),
            (2, bytemuck::cast_slice(&packed.geometry)),
            (3, bytemuck::cast_slice(&packed.meshes)),
            (4, bytemuck::cast_slice(&packed.triangles)),
        ],
        io,
        invocations: rays.len() as u32,
    };
    Ok(run(gpu, probe)?
        .chunks_exact(2)
        .map(|v| (v[0][1] != 0.0).then_some(v[0][0]))
        .collect())
}
