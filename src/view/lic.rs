//! Line integral convolution (Cabral and Leedom 1993) of the principal direction u: white
//! noise, one value an output pixel, averaged along each pixel's streamline, so the
//! surface's picture shows the flow of u as streaks (the `directions` view's texture; any
//! quantity's colours may carry it). Streamlines stop at silhouettes, creases and the
//! outline, and fade where the direction is undefined (flat or umbilic surface), as the
//! hatching's do.

use crate::analysis::Descriptor;
use crate::gbuffer::GBuffer;
use crate::occlusion::hash;
use crate::view::hatch::{axial, pixel_at, Field};
use glam::Vec2;

/// How far a streamline runs each way, output pixels.
pub const LENGTH: f32 = 8.0;

/// Steps a streamline takes per output pixel.
const STEPS_PER_PIXEL: f32 = 2.0;

/// How far beyond a window's pixels the streamlines of a view supersampled `k` times read
/// (frame pixels).
pub fn reach(k: u32) -> u32 {
    (LENGTH * k as f32).ceil() as u32 + 2
}

/// The brightness factor of each pixel of `desc` (supersampled `k` times; its window starts
/// at frame pixel `origin`): around one, darker and lighter along streaks of u, one where
/// the direction is undefined. The noise belongs to frame pixels, so tiles agree.
pub fn factors(desc: &Descriptor, gb: &GBuffer, range: f32, (k, origin): (u32, (u32, u32))) -> Vec<f32> {
    use rayon::prelude::*;
    let values = Field::values(desc, gb, range);
    let (w, h) = (desc.width as usize, desc.height as usize);
    // One value an output pixel of the frame, so windows of tiles draw the same noise.
    let noise: Vec<f32> = (0..w * h)
        .into_par_iter()
        .map(|j| {
            let (x, y) = ((j % w) as u32 + origin.0, (j / w) as u32 + origin.1);
            (hash((x / k) ^ hash(y / k)) >> 8) as f32 * (1.0 / 16_777_216.0)
        })
        .collect();
    let step = k as f32 / STEPS_PER_PIXEL;
    let steps = (LENGTH * STEPS_PER_PIXEL).round() as usize;
    (0..w * h)
        .into_par_iter()
        .map(|i| {
            // Closed pixels (outline, silhouettes, creases) have no direction: `axial` stops there.
            let (doubled, _, _, strength) = values[i];
            let Some(start) = axial(doubled, Vec2::X) else { return 1.0 };
            // Streamlines step in frame pixels, so every tile rounds as the whole frame does;
            // taking the window's origin off again is exact (an integer, below 2^24).
            let o = Vec2::new(origin.0 as f32, origin.1 as f32);
            let centre = Vec2::new((i % w) as f32 + 0.5, (i / w) as f32 + 0.5) + o;
            let (mut sum, mut count) = (noise[i], 1.0f32);
            for sign in [1.0, -1.0] {
                let (mut p, mut heading) = (centre, start * sign);
                for _ in 0..steps {
                    p += heading * step;
                    let Some(j) = pixel_at(p - o, (w, h)) else { break };
                    let Some(d) = axial(values[j].0, heading) else { break };
                    heading = d;
                    sum += noise[j];
                    count += 1.0;
                }
            }
            // Normalized by the spread of a mean of independent values (one an output pixel,
            // `STEPS_PER_PIXEL` samples each), so short and long streamlines look alike.
            let independent = (count / STEPS_PER_PIXEL).max(1.0);
            let z = ((sum / count - 0.5) * independent.sqrt() / 0.2887).clamp(-2.0, 2.0);
            1.0 + 0.3 * z * strength
        })
        .collect()
}
