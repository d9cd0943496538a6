//! The one timing API of every pass: a [`Timing`] handed to a pass's `run` records each of
//! its passes by GPU label, with GPU timestamps where the adapter has TIMESTAMP_QUERY
//! (lavapipe does; the GL backend does not) and, when asked, wall times (each pass then
//! submitted and waited for alone). Used by `lightwarp bench` and the breakdown examples.

use super::{readback, Gpu};
use crate::error::Result;
use std::cell::RefCell;
use std::time::{Duration, Instant};

/// The time of one pass.
#[derive(Clone, Debug)]
pub struct PassTime {
    /// The pass's GPU label.
    pub name: &'static str,
    /// Wall time from recording to completion, when the timing asked for wall times.
    pub wall: Option<Duration>,
    /// GPU time between the pass's timestamps, where the adapter has them.
    pub gpu: Option<Duration>,
}

/// Times of the passes of the calls it is handed to.
pub struct Timing {
    timer: Option<Timer>,
    wall: bool,
    passes: RefCell<Vec<PassTime>>,
    started: RefCell<Option<Instant>>,
}

impl Timing {
    /// Room for `passes` passes; with `wall`, passes that can are submitted and waited for
    /// one by one so that each has a wall time (slower: for per-stage tables).
    pub fn new(gpu: &Gpu, passes: u32, wall: bool) -> Timing {
        Timing {
            timer: Timer::new(gpu, passes),
            wall,
            passes: RefCell::new(Vec::new()),
            started: RefCell::new(None),
        }
    }

    /// Records the start of pass `name`; its timestamp writes, where the adapter has
    /// timestamps and there is room.
    pub fn compute(&self, name: &'static str) -> Option<wgpu::ComputePassTimestampWrites<'_>> {
        let k = self.begin(name);
        self.timer.as_ref().filter(|t| k < t.passes).map(|t| t.compute(k))
    }

    /// [`Timing::compute`] for a render pass.
    pub fn render(&self, name: &'static str) -> Option<wgpu::RenderPassTimestampWrites<'_>> {
        let k = self.begin(name);
        self.timer.as_ref().filter(|t| k < t.passes).map(|t| t.render(k))
    }

    fn begin(&self, name: &'static str) -> u32 {
        let mut passes = self.passes.borrow_mut();
        passes.push(PassTime { name, wall: None, gpu: None });
        *self.started.borrow_mut() = Some(Instant::now());
        passes.len() as u32 - 1
    }

    /// Whether passes should be submitted and waited for one by one.
    pub fn wants_wall(&self) -> bool {
        self.wall
    }

    /// Ends the last pass begun: its wall time is now (the caller has waited for it).
    pub fn end_wall(&self) {
        if let (Some(start), Some(last)) = (*self.started.borrow(), self.passes.borrow_mut().last_mut()) {
            last.wall = Some(start.elapsed());
        }
    }

    /// The passes recorded so far, with their GPU times read back (once their work is done).
    pub fn read(&self, gpu: &Gpu) -> Result<Vec<PassTime>> {
        let mut passes = self.passes.borrow().clone();
        if let Some(t) = &self.timer {
            let times = t.read(gpu, passes.len() as u32)?;
            for (p, d) in passes.iter_mut().zip(times) {
                p.gpu = Some(d);
            }
        }
        Ok(passes)
    }
}

/// Two timestamps (begin, end) per pass.
struct Timer {
    set: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    passes: u32,
}

impl Timer {
    /// A timer for up to `passes` passes, or `None` where the device has no timestamps.
    fn new(gpu: &Gpu, passes: u32) -> Option<Timer> {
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
    fn compute(&self, k: u32) -> wgpu::ComputePassTimestampWrites<'_> {
        wgpu::ComputePassTimestampWrites {
            query_set: &self.set,
            beginning_of_pass_write_index: Some(2 * k),
            end_of_pass_write_index: Some(2 * k + 1),
        }
    }

    /// Timestamp writes for pass `k` of a render pass.
    fn render(&self, k: u32) -> wgpu::RenderPassTimestampWrites<'_> {
        wgpu::RenderPassTimestampWrites {
            query_set: &self.set,
            beginning_of_pass_write_index: Some(2 * k),
            end_of_pass_write_index: Some(2 * k + 1),
        }
    }

    /// Resolves the first `used` passes and reads their durations.
    fn read(&self, gpu: &Gpu, used: u32) -> Result<Vec<Duration>> {
        let used = used.min(self.passes);
        let mut enc = gpu.device.create_command_encoder(&Default::default());
        enc.resolve_query_set(&self.set, 0..used * 2, &self.resolve, 0);
        gpu.queue.submit([enc.finish()]);
        let ticks: Vec<u64> = readback::read_buffer(gpu, &self.resolve)?;
        let period = gpu.queue.get_timestamp_period() as f64;
        Ok((0..used as usize)
            .map(|k| {
                Duration::from_secs_f64(ticks[2 * k + 1].saturating_sub(ticks[2 * k]) as f64 * period * 1e-9)
            })
            .collect())
    }
}
