//! Compiled kernels: one pipeline per configuration and entry point, cached for the life of the
//! process, with the bind-group layout that `interface` declares for it.

use super::device::Gpu;
use super::interface;
use super::kernel::{self, KernelConfig};
use anyhow::Result;
use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

/// A compiled kernel and the layout of its one bind group.
pub struct Kernel {
    pub pipeline: wgpu::ComputePipeline,
    pub layout: wgpu::BindGroupLayout,
}

type Key = (u64, KernelConfig, &'static str);

/// Every kernel compiled in this process, by device, configuration and entry point.
fn cache() -> &'static Mutex<HashMap<Key, Arc<Kernel>>> {
    static KERNELS: OnceLock<Mutex<HashMap<Key, Arc<Kernel>>>> = OnceLock::new();
    KERNELS.get_or_init(Default::default)
}

/// What compiling a kernel on a CPU device is asked to leave free, measured under `ulimit -v`
/// on 2 cores: lavapipe's compiler faulted where less was left.
const COMPILE_MARGIN: u64 = 256 << 20;

/// The kernel for `config` and `entry`, compiled from `source` on first use.
pub fn kernel(
    gpu: &Gpu,
    config: KernelConfig,
    entry: &'static str,
    source: impl FnOnce() -> String,
) -> Result<Arc<Kernel>> {
    let key = (gpu.id, config, entry);
    if let Some(k) = cache().lock().unwrap().get(&key) {
        return Ok(k.clone());
    }
    // lavapipe compiles on this machine, and faults where its allocations fail: the margin is
    // asked first (`COMPILE_MARGIN`).
    if gpu.info.device_type == wgpu::DeviceType::Cpu && !crate::files::can_allocate(COMPILE_MARGIN)
    {
        anyhow::bail!(
            "compiling the kernel on {} needs about {} more, which this machine cannot allocate",
            gpu.info.name,
            crate::files::gib(COMPILE_MARGIN)
        );
    }
    let source = source();
    kernel::validate(&source, config.subgroups, config.features.ray_query)
        .map_err(|e| anyhow::anyhow!("the WGSL kernel does not validate: {e}"))?;
    let compiled = gpu.scoped("compiling the kernel", || {
        let layout = gpu
            .device
            .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("traco bindings"),
                entries: &interface::layout_entries(&config.arrays, config.features.ray_query),
            });
        let pipeline_layout = gpu
            .device
            .create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("traco"),
                bind_group_layouts: &[Some(&layout)],
                immediate_size: 0,
            });
        let module = gpu
            .device
            .create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("traco kernel"),
                source: wgpu::ShaderSource::Wgsl(source.into()),
            });
        let pipeline = gpu
            .device
            .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(entry),
                layout: Some(&pipeline_layout),
                module: &module,
                entry_point: Some(entry),
                compilation_options: Default::default(),
                cache: None,
            });
        Kernel { pipeline, layout }
    })?;
    let compiled = Arc::new(compiled);
    cache().lock().unwrap().insert(key, compiled.clone());
    Ok(compiled)
}

/// The bind group of `kernel`: `buffers` holds a buffer for each of its bindings, by number.
pub fn bind_group(
    gpu: &Gpu,
    kernel: &Kernel,
    buffers: &[(u32, &wgpu::Buffer)],
    tlas: Option<(u32, &wgpu::Tlas)>,
) -> Result<wgpu::BindGroup> {
    let mut entries: Vec<wgpu::BindGroupEntry> = buffers
        .iter()
        .map(|(binding, buffer)| wgpu::BindGroupEntry {
            binding: *binding,
            resource: buffer.as_entire_binding(),
        })
        .collect();
    if let Some((binding, tlas)) = tlas {
        entries.push(wgpu::BindGroupEntry {
            binding,
            resource: tlas.as_binding(),
        });
    }
    gpu.scoped("binding the scene", || {
        gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("traco scene"),
            layout: &kernel.layout,
            entries: &entries,
        })
    })
}
