//! Reading GPU buffers and textures back to the CPU. Texture rows are padded to
//! `COPY_BYTES_PER_ROW_ALIGNMENT` (256 bytes) on the way and unpadded here.

use super::Gpu;
use crate::error::{Error, Result};
use bytemuck::Pod;

/// Copies `src` (COPY_SRC) into a mappable buffer and returns its contents as `T`s.
pub fn read_buffer<T: Pod>(gpu: &Gpu, src: &wgpu::Buffer) -> Result<Vec<T>> {
    let size = src.size();
    let staging = staging(gpu, size);
    let mut enc = gpu.device.create_command_encoder(&Default::default());
    enc.copy_buffer_to_buffer(src, 0, &staging, 0, size);
    gpu.queue.submit([enc.finish()]);
    map(gpu, &staging, bytemuck::pod_collect_to_vec)
}

/// Padded row pitch in bytes for `width` texels of `texel_bytes`.
pub fn padded_row(width: u32, texel_bytes: u32) -> u32 {
    let a = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    (width * texel_bytes).div_ceil(a) * a
}

/// Reads a whole 2D texture whose texels are `T`s, rows tightly packed. Rows are copied
/// straight out of the mapped buffer into the result: a G-buffer is tens of megabytes, and
/// each extra pass over it cost more than the copy on the device (software adapters).
pub fn read_texture<T: Pod>(gpu: &Gpu, tex: &wgpu::Texture) -> Result<Vec<T>> {
    let (w, h) = (tex.width(), tex.height());
    let row = w as usize * std::mem::size_of::<T>();
    let pitch = padded_row(w, std::mem::size_of::<T>() as u32);
    let staging = staging(gpu, pitch as u64 * h as u64);
    let mut enc = gpu.device.create_command_encoder(&Default::default());
    enc.copy_texture_to_buffer(
        tex.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &staging,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(pitch),
                rows_per_image: Some(h),
            },
        },
        tex.size(),
    );
    gpu.queue.submit([enc.finish()]);
    map(gpu, &staging, |padded| {
        let mut out = vec![T::zeroed(); w as usize * h as usize];
        let rows = bytemuck::cast_slice_mut::<T, u8>(&mut out).chunks_exact_mut(row);
        for (to, from) in rows.zip(padded.chunks_exact(pitch as usize)) {
            to.copy_from_slice(&from[..row]);
        }
        out
    })
}

fn staging(gpu: &Gpu, size: u64) -> wgpu::Buffer {
    gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("lightwarp.readback"),
        size,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

/// Maps `buf` once the device is done with it and hands its bytes to `read`.
fn map<R>(gpu: &Gpu, buf: &wgpu::Buffer, read: impl FnOnce(&[u8]) -> R) -> Result<R> {
    let (tx, rx) = std::sync::mpsc::channel();
    buf.map_async(wgpu::MapMode::Read, .., move |r| {
        let _ = tx.send(r);
    });
    gpu.wait();
    rx.recv()
        .map_err(|_| Error::Gpu("readback: the device was lost".into()))?
        .map_err(|e| Error::Gpu(format!("readback failed: {e}")))?;
    let out = read(&buf.get_mapped_range(..).map_err(|e| Error::Gpu(format!("readback failed: {e:?}")))?);
    buf.unmap();
    Ok(out)
}
