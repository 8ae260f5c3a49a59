//! Runs single kernel functions on the GPU so that tests can compare their bits with the CPU port.

use super::device::Gpu;
use super::interface::{
    array_binding, ACCUM_BINDING, COUNTERS_BINDING, MESH_TLAS_BINDING, PARAMS_BINDING, PROBE_GROUP,
    SCENE_ARRAYS,
};
use super::kernel;
use super::layout::Params;
use super::pack::{pack, view_transform};
use super::pipeline;
use super::readback::read_back;
use crate::scene::{RenderSettings, SamplerKind, Scene};
use anyhow::Result;
use bytemuck::Zeroable;

/// One probe dispatch: `invocations` runs of `entry`, reading and writing `io` (the `accum`
/// binding) and reading the scene arrays given by name; the others are bound to zeros.
struct Probe<'a> {
    entry: &'static str,
    sampler: SamplerKind,
    params: Params,
    arrays: Vec<(&'static str, &'a [u8])>,
    io: Vec<[f32; 4]>,
    invocations: u32,
    /// Meshes through ray queries, in these acceleration structures.
    accel: Option<&'a super::accel::MeshAccel>,
}

fn run(gpu: &Gpu, probe: Probe) -> Result<Vec<[f32; 4]>> {
    let mut config = kernel::KernelConfig::generic(1, probe.sampler);
    config.features.ray_query = probe.accel.is_some();
    let kernel = pipeline::kernel(gpu, config, probe.entry, || kernel::probe_source(&config))?;
    // Made unmapped inside an error scope, as a render's are: a buffer the device cannot make
    // is this probe's error, not a panic.
    let (params, io, counters, arrays) = gpu.scoped("making the probe's buffers", || {
        let init = |label, bytes: &[u8], usage| gpu.buffer_with(label, bytes, usage);
        let storage = wgpu::BufferUsages::STORAGE;
        let params = init(
            "probe params",
            bytemuck::bytes_of(&probe.params),
            wgpu::BufferUsages::UNIFORM,
        );
        let io = init(
            "probe io",
            bytemuck::cast_slice(&probe.io),
            storage | wgpu::BufferUsages::COPY_SRC,
        );
        let counters = init("probe counters", &[0; 16], storage);
        let arrays: Vec<(u32, wgpu::Buffer)> = SCENE_ARRAYS
            .iter()
            .enumerate()
            .map(|(i, a)| {
                let zeros = vec![0u8; a.element_size];
                let bytes = probe
                    .arrays
                    .iter()
                    .find(|(name, b)| *name == a.name && !b.is_empty())
                    .map_or(zeros.as_slice(), |(_, b)| b);
                (array_binding(i), init("probe input", bytes, storage))
            })
            .collect();
        (params, io, counters, arrays)
    })?;
    let mut buffers = vec![
        (PARAMS_BINDING, &params),
        (ACCUM_BINDING, &io),
        (COUNTERS_BINDING, &counters),
    ];
    buffers.extend(arrays.iter().map(|(b, buf)| (*b, buf)));
    let tlas = probe.accel.map(|a| (MESH_TLAS_BINDING, &a.tlas));
    let bind_group = pipeline::bind_group(gpu, &kernel, &buffers, tlas)?;
    let mut encoder = gpu.device.create_command_encoder(&Default::default());
    {
        let mut pass = encoder.begin_compute_pass(&Default::default());
        pass.set_pipeline(&kernel.pipeline);
        pass.set_bind_group(0, &bind_group, &[]);
        pass.dispatch_workgroups(probe.invocations.div_ceil(PROBE_GROUP), 1, 1);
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
        arrays: Vec::new(),
        io: vec![[0.0; 4]; n as usize],
        invocations: n,
        accel: None,
    };
    Ok(run(gpu, probe)?.iter().map(|v| [v[0], v[1]]).collect())
}

/// The kernel's `add_carried`: `adds` (each below 2²⁴, at most `PROBE_GROUP` of them) added at
/// once by one workgroup to a count that starts at `start`, as its 32-bit word and carry.
pub fn carried_sum(gpu: &Gpu, start: u32, adds: &[u32]) -> Result<(u32, u32)> {
    assert!(adds.len() <= PROBE_GROUP as usize && adds.iter().all(|&n| n < 1 << 24));
    let mut io = vec![[(start & 0xffff) as f32, (start >> 16) as f32, 0.0, 0.0]];
    io.extend(adds.iter().map(|&n| [n as f32, 0.0, 0.0, 0.0]));
    let params = Params {
        sample_end: adds.len() as u32,
        ..Params::zeroed()
    };
    let probe = Probe {
        entry: "probe_carry",
        sampler: SamplerKind::Uniform,
        params,
        arrays: Vec::new(),
        io,
        invocations: PROBE_GROUP,
        accel: None,
    };
    let out = run(gpu, probe)?[0];
    Ok((out[0] as u32 | (out[1] as u32) << 16, out[2] as u32))
}

/// The kernel's `offset_from_terms` for each (point, normal, terms); zero terms give
/// `offset_ray_origin`'s offset.
pub fn offsets(gpu: &Gpu, cases: &[[[f32; 3]; 3]]) -> Result<Vec<[f32; 3]>> {
    let geometry: Vec<[f32; 4]> = cases
        .iter()
        .flat_map(|c| c.map(|v| [v[0], v[1], v[2], 0.0]))
        .collect();
    let params = Params {
        sample_end: cases.len() as u32,
        ..Params::zeroed()
    };
    let probe = Probe {
        entry: "probe_offsets",
        sampler: SamplerKind::Uniform,
        params,
        arrays: vec![("geometry", bytemuck::cast_slice(&geometry))],
        io: vec![[0.0; 4]; cases.len()],
        invocations: cases.len() as u32,
        accel: None,
    };
    Ok(run(gpu, probe)?
        .iter()
        .map(|v| [v[0], v[1], v[2]])
        .collect())
}

/// The kernel's `closest_hit` for each world-space ray (origin, direction) of the scene packed
/// as for a render. Rays are moved to the view frame in f32 (exactly, when the camera is at the
/// origin: the view scale is a power of two). The hit's t along the given direction, or None.
/// `hardware`: meshes through the adapter's ray queries.
pub fn closest_hits(
    gpu: &Gpu,
    scene: &Scene,
    rays: &[([f32; 3], [f32; 3])],
    hardware: bool,
) -> Result<Vec<Option<f32>>> {
    let tlas = super::plan::uses_tlas(scene, &super::adapter::AdapterFacts::of(gpu)) && !hardware;
    let packed = pack(scene, tlas);
    let accel = match hardware {
        true => Some(super::accel::build(gpu, &packed.arrays)?),
        false => None,
    };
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
        arrays: SCENE_ARRAYS
            .iter()
            .map(|a| a.name)
            .zip(packed.arrays.bytes())
            .collect(),
        io,
        invocations: rays.len() as u32,
        accel: accel.as_ref(),
    };
    Ok(run(gpu, probe)?
        .chunks_exact(2)
        .map(|v| (v[0][1] != 0.0).then_some(v[0][0]))
        .collect())
}
