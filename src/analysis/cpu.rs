//! The CPU twin of the analysis passes: the same arithmetic as `edges.wgsl`,
//! `diffusion.wgsl` and `hessian.wgsl`, in plain Rust (rows in parallel with rayon).
//! Tests hold the GPU to it; on a machine without a GPU it is also the faster path.

use super::{AnalysisParams, Descriptor, Uniforms};
use crate::error::Result;
use crate::gbuffer::GBuffer;
use crate::math::smoothstep;
use rayon::prelude::*;

/// Runs the whole descriptor on the CPU.
pub fn descriptor(gb: &GBuffer, params: &AnalysisParams) -> Result<Descriptor> {
    params.check()?;
    let importance = params.importance_values(gb.width, gb.height)?;
    let u = params.uniforms(gb.width, gb.height, gb.footprint, importance.is_some());
    let (edges_buf, g0) = edges(gb, &u, importance.as_deref());
    let g = diffusion(&u, &edges_buf, g0, u.iterations);
    let curv = hessian(&u, &edges_buf, &g);
    Ok(Descriptor { width: gb.width, height: gb.height, edges: edges_buf, g, curv })
}

fn sobel_weight(d: i32) -> f32 {
    if d == 0 {
        2.0
    } else {
        1.0
    }
}

/// `analysis.edges`: (ws, wc, c, iterations) and g0 per pixel.
pub fn edges(gb: &GBuffer, u: &Uniforms, importance: Option<&[f32]>) -> (Vec<[f32; 4]>, Vec<[f32; 2]>) {
    let (w, h) = (gb.width as i32, gb.height as i32);
    let texel = |x: i32, y: i32| gb.texels[(y.clamp(0, h - 1) * w + x.clamp(0, w - 1)) as usize];
    let mut out = vec![([0.0f32; 4], [0.0f32; 2]); (w * h) as usize];
    out.par_chunks_mut(w as usize).enumerate().for_each(|(y, row)| {
        let y = y as i32;
        for (x, o) in row.iter_mut().enumerate() {
            let x = x as i32;
            let t = texel(x, y);
            if t[3] <= 0.0 {
                *o = ([1.0, 0.0, 0.0, 0.0], [0.0, 0.0]);
                continue;
            }
            let (mut outline, mut min_cos, mut gx, mut gy) = (false, 1.0f32, 0.0f32, 0.0f32);
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let q = texel(x + dx, y + dy);
                    outline |= q[3] <= 0.0;
                    min_cos = min_cos.min(q[0] * t[0] + q[1] * t[1] + q[2] * t[2]);
                    gx += dx as f32 * sobel_weight(dy) * q[3];
                    gy += dy as f32 * sobel_weight(dx) * q[3];
                }
            }
            let slope = (gx * gx + gy * gy).sqrt() / 8.0 / (t[3] * u.footprint[0] + u.footprint[1]);
            let ws = if outline { 1.0 } else { smoothstep(u.slope[0], u.slope[1], slope) };
            let wc = smoothstep(u.angle[0], u.angle[1], min_cos.clamp(-1.0, 1.0).acos());
            let i = (y * w + x) as usize;
            let scale = importance.map_or(1.0, |imp| 1.0 - imp[i].clamp(0.0, 1.0));
            let nz = t[2].max(u.nz_min);
            *o =
                ([ws, wc, 1.0 - ws.max(wc), (u.iterations as f32 * scale).round()], [-t[0] / nz, -t[1] / nz]);
        }
    });
    out.into_iter().unzip()
}

/// `analysis.diffusion`: `steps` Perona–Malik iterations of g.
pub fn diffusion(u: &Uniforms, edges: &[[f32; 4]], mut g: Vec<[f32; 2]>, steps: u32) -> Vec<[f32; 2]> {
    let (w, h) = (u.size[0] as usize, u.size[1] as usize);
    // Conductance and iteration count as their own arrays: a quarter of the memory traffic.
    let c: Vec<f32> = edges.iter().map(|e| e[2]).collect();
    let n: Vec<f32> = edges.iter().map(|e| e[3]).collect();
    let mut next = g.clone();
    const ROWS: usize = 8; // rows per rayon task
    for step in 0..steps {
        let s = step as f32;
        next.par_chunks_mut(w * ROWS).enumerate().for_each(|(chunk, out)| {
            for (r, row) in out.chunks_mut(w).enumerate() {
                diffuse_row(s, w, h, chunk * ROWS + r, &g, &c, &n, row);
            }
        });
        std::mem::swap(&mut g, &mut next);
    }
    g
}

/// One row of one diffusion step; neighbours outside the image have c = 0 (no flux).
#[allow(clippy::too_many_arguments)]
fn diffuse_row(
    s: f32,
    w: usize,
    h: usize,
    y: usize,
    g: &[[f32; 2]],
    c: &[f32],
    n: &[f32],
    out: &mut [[f32; 2]],
) {
    let base = y * w;
    let row = |dy: isize| {
        let yy = y as isize + dy;
        (yy >= 0 && (yy as usize) < h).then(|| yy as usize * w)
    };
    let (up, dn) = (row(-1), row(1));
    for (x, o) in out.iter_mut().enumerate() {
        let i = base + x;
        let (gp, cp) = (g[i], c[i]);
        if s >= n[i] || cp <= 0.0 {
            *o = gp;
            continue;
        }
        let mut sum = [0.0f32; 2];
        let mut flux = |j: usize| {
            let k = cp.min(c[j]);
            sum[0] += k * (g[j][0] - gp[0]);
            sum[1] += k * (g[j][1] - gp[1]);
        };
        // Same order as the shader: left, right, up, down.
        if x > 0 {
            flux(i - 1);
        }
        if x + 1 < w {
            flux(i + 1);
        }
        if let Some(r) = up {
            flux(r + x);
        }
        if let Some(r) = dn {
            flux(r + x);
        }
        *o = [gp[0] + 0.25 * sum[0], gp[1] + 0.25 * sum[1]];
    }
}

/// `analysis.hessian`: (κu, κv, ux, uy) per pixel.
pub fn hessian(u: &Uniforms, edges: &[[f32; 4]], g: &[[f32; 2]]) -> Vec<[f32; 4]> {
    let (w, h) = (u.size[0] as i32, u.size[1] as i32);
    let mut out = vec![[0.0f32; 4]; (w * h) as usize];
    out.par_chunks_mut(w as usize).enumerate().for_each(|(y, row)| {
        let y = y as i32;
        for (x, o) in row.iter_mut().enumerate() {
            let x = x as i32;
            let (mut c_min, mut d_col, mut d_row) = (1.0f32, [0.0f32; 2], [0.0f32; 2]);
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let j = ((y + dy).clamp(0, h - 1) * w + (x + dx).clamp(0, w - 1)) as usize;
                    c_min = c_min.min(edges[j][2]);
                    let (a, b) = (dx as f32 * sobel_weight(dy), dy as f32 * sobel_weight(dx));
                    for k in 0..2 {
                        d_col[k] += a * g[j][k];
                        d_row[k] += b * g[j][k];
                    }
                }
            }
            let gx = d_col.map(|v| v * u.per_height);
            let gy = d_row.map(|v| -v * u.per_height);
            *o = eigen(gx[0] * c_min, gy[1] * c_min, 0.5 * (gy[0] + gx[1]) * c_min);
        }
    });
    out
}

/// Eigen-decomposition of the symmetric [[hxx, hxy], [hxy, hyy]]: (κu, κv, ux, uy).
pub fn eigen(hxx: f32, hyy: f32, hxy: f32) -> [f32; 4] {
    let m = 0.5 * (hxx + hyy);
    let r = (0.25 * (hxx - hyy) * (hxx - hyy) + hxy * hxy).sqrt();
    let theta = 0.5 * (2.0 * hxy).atan2(hxx - hyy);
    [m + r, m - r, theta.cos(), theta.sin()]
}
