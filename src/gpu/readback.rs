//! Copies buffers from the GPU to the host.

use super::device::Gpu;
use anyhow::{Context, Result};

/// Copies a storage buffer to the host.
pub fn read_back<T: bytemuck::Pod>(gpu: &Gpu, buffer: &wgpu::Buffer) -> Result<Vec<T>> {
    read_back_range(gpu, buffer, 0, buffer.size())
}

/// Copies `size` bytes from `offset` (both multiples of 4) of a buffer to the host.
pub fn read_back_range<T: bytemuck::Pod>(
    gpu: &Gpu,
    buffer: &wgpu::Buffer,
    offset: u64,
    size: u64,
) -> Result<Vec<T>> {
    let staging = gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback"),
        size,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut encoder = gpu.device.create_command_encoder(&Default::default());
    encoder.copy_buffer_to_buffer(buffer, offset, &staging, 0, size);
    gpu.queue.submit([encoder.finish()]);
    let (tx, rx) = std::sync::mpsc::channel();
    staging.map_async(wgpu::MapMode::Read, .., move |r| {
        let _ = tx.send(r);
    });
    gpu.wait()?;
    rx.recv()
        .context("readback was never mapped")?
        .context("cannot map the readback buffer")?;
    let view = staging
        .get_mapped_range(..)
        .map_err(|e| anyhow::anyhow!("cannot read the readback buffer: {e:?}"))?;
    let data = bytemuck::cast_slice(&view).to_vec();
    drop(view);
    staging.unmap();
    Ok(data)
}
