//! Lines of a frame cut into tiles ([`crate::tiles`]). Each tile adds the cracks whose
//! first pixel lies in its core and the depths of the pixels near them; the lines are
//! chained once over the whole frame, with the cracks in the order a scan of the whole
//! frame finds them, so they are the lines of the frame in one piece.

use super::extract::{cracks, depth_near, outlines, Crack, LineParams, Polyline};
use crate::gbuffer::GBuffer;
use crate::tiles::Rect;
use std::collections::HashMap;

/// Silhouette and crease cracks gathered tile by tile.
#[derive(Debug, Default)]
pub struct Stitch {
    frame: (u32, u32),
    cracks: Vec<Crack>,
    /// Depth of the covered pixels near the cracks, by index in the frame.
    depths: HashMap<u64, f32>,
}

impl Stitch {
    /// Nothing gathered yet, for a frame of `frame` pixels.
    pub fn new(frame: (u32, u32)) -> Stitch {
        Stitch { frame, ..Default::default() }
    }

    /// Adds the cracks of `gb`, the `window` of the frame, whose first pixel lies in `core`
    /// (frame pixels): the window holds `core` grown by [`LineParams::reach`].
    pub fn add(&mut self, gb: &GBuffer, window: Rect, core: Rect, params: &LineParams) {
        let found = cracks(gb, (window, core, self.frame.0), params);
        let r = params.depth_reach() as i64;
        let mut near = vec![false; gb.texels.len()];
        let lattice = self.frame.0 as i64 + 1;
        for corner in found.iter().flat_map(|c| [c.a, c.b]) {
            let (cx, cy) =
                (corner as i64 % lattice - window.x as i64, corner as i64 / lattice - window.y as i64);
            for y in (cy - r).max(0)..(cy + r).min(window.h as i64) {
                for x in (cx - r).max(0)..(cx + r).min(window.w as i64) {
                    near[(y * window.w as i64 + x) as usize] = true;
                }
            }
        }
        for (i, _) in near.iter().enumerate().filter(|(_, n)| **n) {
            let d = gb.texels[i][3];
            if d > 0.0 {
                let (x, y) = (
                    window.x as u64 + (i as u64 % window.w as u64),
                    window.y as u64 + i as u64 / window.w as u64,
                );
                self.depths.insert(y * self.frame.0 as u64 + x, d);
            }
        }
        self.cracks.extend(found);
    }

    /// The silhouettes and creases of the frame.
    pub fn outlines(mut self, params: &LineParams) -> Vec<Polyline> {
        self.cracks.sort_unstable_by_key(|c| c.order);
        let (w, h) = (self.frame.0 as i64, self.frame.1 as i64);
        let depth = |x: i64, y: i64| match x >= 0 && y >= 0 && x < w && y < h {
            true => self.depths.get(&((y * w + x) as u64)).copied().unwrap_or(0.0),
            false => 0.0,
        };
        outlines(&self.cracks, self.frame.0, &|p| depth_near(p, depth), params)
    }
}
