//! Lines of a frame cut into tiles ([`crate::tiles`]). Each tile adds the cracks whose
//! first pixel lies in its core and the depths of the pixels near them; the lines are
//! chained once over the whole frame, with the cracks in the order a scan of the whole
//! frame finds them, so they are the lines of the frame in one piece.

use super::extract::{cracks, depth_near, outlines, Crack, LineParams, Polyline};
use super::features::{segments, FeatureParams, Segments};
use crate::analysis::Descriptor;
use crate::gbuffer::GBuffer;
use crate::tiles::Rect;
use std::collections::HashMap;

/// Silhouette and crease cracks, and feature segments, gathered tile by tile.
#[derive(Debug, Default)]
pub struct Stitch {
    frame: (u32, u32),
    cracks: Vec<Crack>,
    features: Segments,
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
        let lattice = self.frame.0 + 1;
        let nodes = found.iter().flat_map(|c| [c.a, c.b]).map(|c| (c % lattice, c / lattice));
        self.keep_depths(gb, window, nodes, params);
        self.cracks.extend(found);
    }

    /// Adds the ridges, valleys and suggestive contours of the cells whose top-left pixel
    /// lies in `core`, found in `gb` and `desc` (the `window` of the frame); the window
    /// holds `core` grown by [`FeatureParams::reach`] and the descriptor's own reach.
    pub fn add_features(
        &mut self,
        (gb, desc): (&GBuffer, &Descriptor),
        (window, core): (Rect, Rect),
        (params, features): (&LineParams, &FeatureParams),
    ) {
        let found = segments(gb, desc, features, (window, core, self.frame));
        let w = self.frame.0;
        self.keep_depths(gb, window, found.at.iter().map(|c| (c.0 / 2 % w, c.0 / 2 / w)), params);
        self.features.extend(found);
    }

    /// Keeps the depths of the covered pixels of `gb` (the `window` of the frame) around
    /// `nodes` (frame pixels), as far as the lines' points may read them.
    fn keep_depths(
        &mut self,
        gb: &GBuffer,
        window: Rect,
        nodes: impl Iterator<Item = (u32, u32)>,
        params: &LineParams,
    ) {
        let r = params.depth_reach() as i64 + 1;
        let mut near = vec![false; gb.texels.len()];
        for (nx, ny) in nodes {
            let (cx, cy) = (nx as i64 - window.x as i64, ny as i64 - window.y as i64);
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
    }

    /// The lines of the frame: feature lines, then silhouettes and creases (as
    /// [`crate::lines::extract()`] and [`crate::lines::features::extract`] find them).
    pub fn lines(mut self, params: &LineParams) -> Vec<Polyline> {
        self.cracks.sort_unstable_by_key(|c| c.order);
        let (w, h) = (self.frame.0 as i64, self.frame.1 as i64);
        let depths = &self.depths;
        let texel = |x: i64, y: i64| match x >= 0 && y >= 0 && x < w && y < h {
            true => depths.get(&((y * w + x) as u64)).copied().unwrap_or(0.0),
            false => 0.0,
        };
        let depth = |p| depth_near(p, texel);
        let mut out = std::mem::take(&mut self.features).lines(params, &depth);
        out.extend(outlines(&self.cracks, self.frame.0, &depth, params));
        out
    }
}
