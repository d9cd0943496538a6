//! Ambient occlusion on the CPU: every pixel of a G-buffer window, rows in parallel (rayon),
//! rays against the mesh's [`Bvh`].

use super::bvh::Bvh;
use super::RayFrame;
use crate::gbuffer::GBuffer;
use crate::tiles::Rect;
use glam::Vec3;
use rayon::prelude::*;

/// The occlusion of each pixel of `gb`, the G-buffer of `window` of the frame `rays`
/// describes, with its descriptor texels `curv` (κu, κv, ux, uy); 1 off the surface.
pub fn occlusion(bvh: &Bvh, rays: &RayFrame, (gb, curv): (&GBuffer, &[[f32; 4]]), window: Rect) -> Vec<f32> {
    let w = gb.width as usize;
    let mut out = vec![1.0f32; gb.texels.len()];
    out.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
        for (x, value) in row.iter_mut().enumerate() {
            let i = y * w + x;
            let t = gb.texels[i];
            if t[3] <= 0.0 {
                continue;
            }
            let frame_pixel = (window.x + x as u32, window.y + y as u32);
            let normal = (Vec3::new(t[0], t[1], t[2]), t[3]);
            *value = rays.pixel(frame_pixel, normal, curv[i], |o, d, reach| bvh.occluded(o, d, reach));
        }
    });
    out
}
