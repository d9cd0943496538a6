//! GPU timestamps around passes, where the adapter has TIMESTAMP_QUERY (lavapipe does;
//! the GL backend does not). Used by `lightwarp bench`.

use super::{readback, Gpu};
use crate::error::Result;
use std::time::Duration;

/// Two timestamps (begin, end) per pass.
pub struct Timer {
    set: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    passes: u32,
}

impl Timer {
    /// A timer for up to `passes` passes, or `None` where the device has no timestamps.
    pub fn new(gpu: &Gpu, passes: u32) -> Option<Timer> {
        if !gpu.device.features().contains(wgpu::Features::TIMESTAMP_QUERY) {
            return None;
        }
        let set = gpu.device.create_query_set(&wgpu::QuerySetDescriptor {
            label: Some("lightwarp.timer"),
            ty: wgpu::QueryType::Timestamp,
            count: passes * 2,
        });
        let resolve = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("lightwarp.timer"),
            size: passes as u64 * 16,
            usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        Some(Timer { set, resolve, passes })
    }

    /// Timestamp writes for pass `k` of a compute pass.
    pub fn compute(&self, k: u32) -> wgpu::ComputePassTimestampWrites<'_> {
        wgpu::ComputePassTimestampWrites {
            query_set: &self.set,
            beginning_of_pass_write_index: Some(2 * k),
            end_of_pass_write_index: Some(2 * k + 1),
        }
    }

    /// Timestamp writes for pass `k` of a render pass.
    pub fn render(&self, k: u32) -> wgpu::RenderPassTimestampWrites<'_> {
        wgpu::RenderPassTimestampWrites {
            query_set: &self.set,
            beginning_of_pass_write_index: Some(2 * k),
            end_of_pass_write_index: Some(2 * k + 1),
        }
    }

    /// Resolves the first `used` passes and reads their durations.
    pub fn read(&self, gpu: &Gpu, used: u32) -> Result<Vec<Duration>> {
        let used = used.min(self.passes);
        let mut enc = gpu.device.create_command_encoder(&Default::default());
        enc.resolve_query_set(&self.set, 0..used * 2, &self.resolve, 0);
        gpu.queue.submit([enc.finish()]);
        let ticks: Vec<u64> = bytemuck::pod_collect_to_vec(&readback::read_buffer(gpu, &self.resolve)?);
        let period = gpu.queue.get_timestamp_period() as f64;
        Ok((0..used as usize)
            .map(|k| {
                Duration::from_secs_f64(ticks[2 * k + 1].saturating_sub(ticks[2 * k]) as f64 * period * 1e-9)
            })
            .collect())
    }
}
