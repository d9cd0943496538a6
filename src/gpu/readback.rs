//! Reading GPU buffers and textures back to the CPU. Texture rows are padded to
//! `COPY_BYTES_PER_ROW_ALIGNMENT` (256 bytes) on the way and unpadded here.

use super::Gpu;
use crate::error::{Error, Result};

/// Copies `src` (COPY_SRC) into a mappable buffer and returns its bytes.
pub fn read_buffer(gpu: &Gpu, src: &wgpu::Buffer) -> Result<Vec<u8>> {
    let size = src.size();
    let staging = staging(gpu, size);
    let mut enc = gpu.device.create_command_encoder(&Default::default());
    enc.copy_buffer_to_buffer(src, 0, &staging, 0, size);
    gpu.queue.submit([enc.finish()]);
    map(gpu, &staging)
}

/// Padded row pitch in bytes for `width` texels of `texel_bytes`.
pub fn padded_row(width: u32, texel_bytes: u32) -> u32 {
    let a = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    (width * texel_bytes).div_ceil(a) * a
}

/// Reads a whole 2D texture of `texel_bytes` per texel, rows tightly packed.
pub fn read_texture(gpu: &Gpu, tex: &wgpu::Texture, texel_bytes: u32) -> Result<Vec<u8>> {
    let (w, h) = (tex.width(), tex.height());
    let pitch = padded_row(w, texel_bytes);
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
    let padded = map(gpu, &staging)?;
    let row = (w * texel_bytes) as usize;
    Ok(padded.chunks_exact(pitch as usize).flat_map(|r| &r[..row]).copied().collect())
}

fn staging(gpu: &Gpu, size: u64) -> wgpu::Buffer {
    gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("lightwarp.readback"),
        size,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

fn map(gpu: &Gpu, buf: &wgpu::Buffer) -> Result<Vec<u8>> {
    let (tx, rx) = std::sync::mpsc::channel();
    buf.map_async(wgpu::MapMode::Read, .., move |r| {
        let _ = tx.send(r);
    });
    gpu.wait();
    rx.recv()
        .map_err(|_| Error::Gpu("readback: the device was lost".into()))?
        .map_err(|e| Error::Gpu(format!("readback failed: {e}")))?;
    let bytes = buf.get_mapped_range(..).map_err(|e| Error::Gpu(format!("readback failed: {e:?}")))?.to_vec();
    buf.unmap();
    Ok(bytes)
}
