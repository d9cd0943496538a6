//! The CPU twin of the analysis passes: the same arithmetic as `edges.wgsl`,
//! `diffusion.wgsl` and `hessian.wgsl`, in plain Rust (rows in parallel with rayon).
//! Tests hold the GPU to it; on a machine without a GPU it is also the faster path.

use super::{AnalysisParams, Descriptor, Pyramid, Uniforms, SMOOTH_STEPS};
use crate::error::Result;
use crate::gbuffer::GBuffer;
use crate::math::smoothstep;
use crate::tiles::Rect;
use rayon::prelude::*;

/// Runs the whole descriptor on the CPU.
pub fn descriptor(gb: &GBuffer, params: &AnalysisParams) -> Result<Descriptor> {
    params.check()?;
    let importance = params.importance_values(gb.width, gb.height)?;
    let u = params.uniforms(gb.width, gb.height, gb.footprint, importance.is_some());
    let (edges_buf, g0) = edges(gb, &u, importance.as_deref());
    let g = diffusion(&u, &edges_buf, g0, u.iterations, params.pyramid(u.iterations));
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

/// `analysis.diffusion`: `steps` Perona–Malik iterations of g, or their [`Pyramid`].
pub fn diffusion(
    u: &Uniforms,
    edges: &[[f32; 4]],
    g: Vec<[f32; 2]>,
    steps: u32,
    pyramid: Option<Pyramid>,
) -> Vec<[f32; 2]> {
    let (w, h) = (u.size[0] as usize, u.size[1] as usize);
    if let Some(p) = pyramid {
        return coarse_to_fine(Level::full(w, h, edges, g), p).g;
    }
    // Conductance and iteration count as their own arrays: a quarter of the memory traffic.
    let c: Vec<f32> = edges.iter().map(|e| e[2]).collect();
    let n: Vec<f32> = edges.iter().map(|e| e[3]).collect();
    let mut g = g;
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

/// A cell's four neighbours, in the shaders' order: left, right, up, down.
const NEIGHBOURS: [(isize, isize); 4] = [(-1, 0), (1, 0), (0, -1), (0, 1)];

/// One level of a [`Pyramid`]: per cell g, the conductance of the links to the right and
/// down neighbours, and its mass: the share of its pixels that its members
/// ([`Level::members`]) hold, 0 for background.
#[derive(Clone)]
struct Level {
    w: usize,
    h: usize,
    g: Vec<[f32; 2]>,
    links: Vec<[f32; 2]>,
    mass: Vec<f32>,
    /// Whether the coarser level's cell stands for this one (set when coarsening).
    member: Vec<bool>,
}

impl Level {
    /// Full resolution: the links are the plain step's min(c_p, c_q), so its steps are the
    /// exact diffusion's.
    fn full(w: usize, h: usize, edges: &[[f32; 4]], g: Vec<[f32; 2]>) -> Level {
        let c = |x: usize, y: usize| if x < w && y < h { edges[y * w + x][2] } else { 0.0 };
        let links = (0..w * h).map(|i| (i % w, i / w)).map(|(x, y)| {
            let own = c(x, y);
            [own.min(c(x + 1, y)), own.min(c(x, y + 1))]
        });
        let mass = edges.iter().map(|e| if e[2] > 0.0 { 1.0 } else { 0.0 }).collect();
        Level { w, h, g, links: links.collect(), mass, member: Vec::new() }
    }

    fn at(&self, x: isize, y: isize) -> Option<usize> {
        (x >= 0 && y >= 0 && (x as usize) < self.w && (y as usize) < self.h)
            .then(|| y as usize * self.w + x as usize)
    }

    /// The conductance between cell `i` and its neighbour `dx, dy` (one step on one axis).
    fn link(&self, x: isize, y: isize, dx: isize, dy: isize) -> f32 {
        let (ox, oy) = (x + dx.min(0), y + dy.min(0));
        self.at(ox, oy).map_or(0.0, |j| if dx != 0 { self.links[j][0] } else { self.links[j][1] })
    }

    /// The level after `steps` finite-volume steps: the flux through each link over the
    /// cell's mass (a cell that is half background changes twice as fast, as its pixels
    /// would), the mass raised where needed to keep the step stable. At full resolution
    /// (masses 1) this is the plain step.
    fn diffused(mut self, steps: u32) -> Level {
        let rates = self.rates();
        let mut next = self.g.clone();
        for _ in 0..steps {
            let level = &self;
            next.par_chunks_mut(self.w).enumerate().for_each(|(y, row)| level.stepped_row(y, &rates, row));
            std::mem::swap(&mut self.g, &mut next);
        }
        self
    }

    /// Each cell's step rate, 1/4 over its mass raised to a quarter of its open links' sum
    /// where needed for stability (0 for a cell with none): it does not change from step to
    /// step, and its division was a third of a step's time.
    fn rates(&self) -> Vec<f32> {
        (0..self.w * self.h)
            .map(|i| {
                let (x, y) = ((i % self.w) as isize, (i / self.w) as isize);
                let links = NEIGHBOURS.map(|(dx, dy)| self.link(x, y, dx, dy));
                let open = links.into_iter().filter(|&k| k > 0.0).fold(0.0f32, |sum, k| sum + k);
                if open <= 0.0 {
                    0.0
                } else {
                    0.25 / self.mass[i].max(0.25 * open)
                }
            })
            .collect()
    }

    /// One step of row `y` into `out`: per cell, the flux through its links in the
    /// shaders' order (left, right, up, down; a link is the left or upper cell's) times the
    /// cell's rate ([`Level::rates`]).
    fn stepped_row(&self, y: usize, rates: &[f32], out: &mut [[f32; 2]]) {
        let w = self.w;
        let rows = |y: usize| y * w..(y + 1) * w;
        let (g, links, rates) = (&self.g[rows(y)], &self.links[rows(y)], &rates[rows(y)]);
        let up = (y > 0).then(|| (&self.g[rows(y - 1)], &self.links[rows(y - 1)]));
        let down = (y + 1 < self.h).then(|| &self.g[rows(y + 1)]);
        for (x, o) in out[..w].iter_mut().enumerate() {
            let (gp, rate) = (g[x], rates[x]);
            if rate == 0.0 {
                *o = gp;
                continue;
            }
            let mut sum = [0.0f32; 2];
            let mut flux = |k: f32, q: [f32; 2]| {
                if k > 0.0 {
                    sum = [sum[0] + k * (q[0] - gp[0]), sum[1] + k * (q[1] - gp[1])];
                }
            };
            if x > 0 {
                flux(links[x - 1][0], g[x - 1]);
            }
            if x + 1 < w {
                flux(links[x][0], g[x + 1]);
            }
            if let Some((g_up, links_up)) = up {
                flux(links_up[x][1], g_up[x]);
            }
            if let Some(g_down) = down {
                flux(links[x][1], g_down[x]);
            }
            *o = [gp[0] + rate * sum[0], gp[1] + rate * sum[1]];
        }
    }

    /// Cell `to` takes cell `from` of `level` (g, links and mass; a tile's cells to and from
    /// the frame's coarsest level).
    fn set_cell(&mut self, to: usize, level: &Level, from: usize) {
        self.g[to] = level.g[from];
        self.links[to] = level.links[from];
        self.mass[to] = level.mass[from];
    }

    /// Which of the 2x2 cells at (x, y) (even) the coarser cell stands for: of the groups
    /// of surface cells that its inner links join, the one with the most mass. A cell that
    /// a silhouette or crease splits would otherwise mix both sides; the cells left out
    /// take their values from their neighbours when the pyramid comes back up.
    fn members(&self, x: isize, y: isize) -> [bool; 4] {
        let mass = [(0, 0), (1, 0), (0, 1), (1, 1)]
            .map(|(dx, dy)| self.at(x + dx, y + dy).map_or(0.0, |j| self.mass[j]));
        // Inner links: top, bottom, left, right.
        let open = [
            (0, 1, self.link(x, y, 1, 0)),
            (2, 3, self.link(x, y + 1, 1, 0)),
            (0, 2, self.link(x, y, 0, 1)),
            (1, 3, self.link(x + 1, y, 0, 1)),
        ];
        let mut group = [0usize, 1, 2, 3];
        for _ in 0..2 {
            for &(a, b, k) in &open {
                if k > 0.0 && mass[a] > 0.0 && mass[b] > 0.0 {
                    let low = group[a].min(group[b]);
                    (group[a], group[b]) = (low, low);
                }
            }
        }
        let weight = |g: usize| (0..4).filter(|&i| group[i] == g).map(|i| mass[i]).sum::<f32>();
        let best = (0..4).fold(0, |best, g| if weight(g) > weight(best) { g } else { best });
        [0, 1, 2, 3].map(|i| mass[i] > 0.0 && group[i] == best)
    }

    /// `analysis.diffusion.coarsen`: the level of 2x2 cells, and which cells of this
    /// level each stands for ([`Level::members`]). g is its members' mean weighted by mass,
    /// the mass their mean over the four; a link is the mean of the two it stands for (the
    /// open share of the border), counting those between members only.
    fn coarsened(&mut self) -> Level {
        let (w, h) = (self.w.div_ceil(2), self.h.div_ceil(2));
        let members: Vec<[bool; 4]> = (0..w * h)
            .into_par_iter()
            .map(|i| self.members(2 * (i % w) as isize, 2 * (i / w) as isize))
            .collect();
        let level = &*self;
        let cells: Vec<_> = (0..w * h)
            .into_par_iter()
            .map(|i| {
                let (cx, cy) = (i % w, i / w);
                let (x, y) = (2 * cx as isize, 2 * cy as isize);
                let (mut sum, mut mass) = ([0.0f32; 2], 0.0f32);
                for (k, (dx, dy)) in [(0, 0), (1, 0), (0, 1), (1, 1)].into_iter().enumerate() {
                    if let Some(j) = level.at(x + dx, y + dy).filter(|_| members[i][k]) {
                        let m = level.mass[j];
                        sum = [sum[0] + m * level.g[j][0], sum[1] + m * level.g[j][1]];
                        mass += m;
                    }
                }
                let g = if mass > 0.0 { [sum[0] / mass, sum[1] / mass] } else { [0.0; 2] };
                // Right: this cell's children 1 and 3 to the neighbour's 0 and 2; down: 2 and 3 to 0 and 1.
                let border = |next: Option<usize>, pairs: [(usize, usize, isize, isize); 2], (dx, dy)| {
                    next.map_or(0.0, |n| {
                        let open = pairs.iter().filter(|&&(a, b, ..)| members[i][a] && members[n][b]);
                        0.5 * open.map(|&(.., ox, oy)| level.link(x + ox, y + oy, dx, dy)).sum::<f32>()
                    })
                };
                let right = border((cx + 1 < w).then_some(i + 1), [(1, 0, 1, 0), (3, 2, 1, 1)], (1, 0));
                let down = border((cy + 1 < h).then_some(i + w), [(2, 0, 0, 1), (3, 1, 1, 1)], (0, 1));
                (g, [right, down], 0.25 * mass)
            })
            .collect();
        self.member = vec![false; self.w * self.h];
        for (i, m) in members.iter().enumerate() {
            let (x, y) = (2 * (i % w) as isize, 2 * (i / w) as isize);
            for (k, (dx, dy)) in [(0, 0), (1, 0), (0, 1), (1, 1)].into_iter().enumerate() {
                if let Some(j) = self.at(x + dx, y + dy) {
                    self.member[j] = m[k];
                }
            }
        }
        let mut out = Level::empty(w, h);
        for (g, l, m) in cells {
            out.g.push(g);
            out.links.push(l);
            out.mass.push(m);
        }
        out
    }

    fn empty(w: usize, h: usize) -> Level {
        let n = w * h;
        Level {
            w,
            h,
            g: Vec::with_capacity(n),
            links: Vec::with_capacity(n),
            mass: Vec::with_capacity(n),
            member: Vec::new(),
        }
    }

    /// The value at this (finer) level's member cell (x, y) interpolated from `coarse`:
    /// bilinear over its parent and the parent's three neighbours towards it, each weighted
    /// by its mass and only if linked to the parent (the diagonal one through either
    /// side), so no value comes from across a silhouette or crease. `None` for a cell
    /// outside, or one that its parent does not stand for.
    fn interpolated(&self, coarse: &Level, x: isize, y: isize) -> Option<[f32; 2]> {
        self.at(x, y).filter(|&i| self.member[i])?;
        let (px, py) = (x.div_euclid(2), y.div_euclid(2));
        let (sx, sy) = (if x % 2 == 1 { 1 } else { -1 }, if y % 2 == 1 { 1 } else { -1 });
        let side_x = coarse.link(px, py, sx, 0) > 0.0;
        let side_y = coarse.link(px, py, 0, sy) > 0.0;
        let diagonal = (side_x && coarse.link(px + sx, py, 0, sy) > 0.0)
            || (side_y && coarse.link(px, py + sy, sx, 0) > 0.0);
        let (mut sum, mut weight) = ([0.0f32; 2], 0.0f32);
        for (dx, dy, b, linked) in
            [(0, 0, 9.0, true), (sx, 0, 3.0, side_x), (0, sy, 3.0, side_y), (sx, sy, 1.0, diagonal)]
        {
            if let Some(j) = coarse.at(px + dx, py + dy).filter(|_| linked) {
                let k = b * coarse.mass[j];
                sum = [sum[0] + k * coarse.g[j][0], sum[1] + k * coarse.g[j][1]];
                weight += k;
            }
        }
        (weight > 0.0).then(|| [sum[0] / weight, sum[1] / weight])
    }

    /// `analysis.diffusion.prolong`: this level (coarsened from, not diffused) with each member
    /// cell interpolated from `coarse`. A surface cell that no coarser cell stands for
    /// takes the mean of its linked neighbours' interpolations, or keeps its own value
    /// where none has one.
    fn prolonged(self, coarse: &Level) -> Level {
        let g = (0..self.w * self.h)
            .into_par_iter()
            .map(|i| {
                let (x, y) = ((i % self.w) as isize, (i / self.w) as isize);
                if self.mass[i] <= 0.0 {
                    return self.g[i];
                }
                if let Some(v) = self.interpolated(coarse, x, y) {
                    return v;
                }
                let (mut sum, mut weight) = ([0.0f32; 2], 0.0f32);
                for (dx, dy) in NEIGHBOURS {
                    let k = self.link(x, y, dx, dy);
                    if let Some(v) = self.interpolated(coarse, x + dx, y + dy).filter(|_| k > 0.0) {
                        sum = [sum[0] + k * v[0], sum[1] + k * v[1]];
                        weight += k;
                    }
                }
                if weight > 0.0 {
                    [sum[0] / weight, sum[1] / weight]
                } else {
                    self.g[i]
                }
            })
            .collect();
        Level { g, ..self }
    }
}

/// The diffusion coarse to fine: coarsen `p.levels` times, diffuse the coarsest, then
/// interpolate and smooth level by level back to full resolution.
fn coarse_to_fine(full: Level, p: Pyramid) -> Level {
    let (levels, coarsest) = coarsened(full, p);
    back_down(levels, coarsest.diffused(p.coarse_steps))
}

/// The finer levels of a pyramid (full resolution first, each marked with the members
/// its coarser cells stand for), and its coarsest level, not diffused.
fn coarsened(full: Level, p: Pyramid) -> (Vec<Level>, Level) {
    let mut levels = vec![full];
    for _ in 0..p.levels {
        let next = levels.last_mut().expect("one level").coarsened();
        levels.push(next);
    }
    let coarsest = levels.pop().expect("the coarsest level");
    (levels, coarsest)
}

/// The pyramid's way back up from its diffused coarsest level `coarse`: each finer level
/// interpolated and smoothed.
fn back_down(mut levels: Vec<Level>, mut coarse: Level) -> Level {
    while let Some(level) = levels.pop() {
        coarse = level.prolonged(&coarse).diffused(SMOOTH_STEPS);
    }
    coarse
}

/// A frame's coarsest pyramid level, made from the windows of its tiles before any tile is
/// finished ([`Coarse::add`]) and then diffused frame-wide ([`Coarse::diffused`]); tiles
/// then come back down from it ([`descriptor_from`]) with halos of a few cells instead of
/// the coarse steps' reach (ARCHITECTURE.md, "Tiles of a pyramid").
pub struct Coarse {
    level: Level,
    pyramid: Pyramid,
}

impl Coarse {
    /// An empty coarsest level of a `width` x `height` frame.
    pub fn new((width, height): (u32, u32), pyramid: Pyramid) -> Coarse {
        let cell = pyramid.cell();
        let (w, h) = (width.div_ceil(cell) as usize, height.div_ceil(cell) as usize);
        let level = Level {
            w,
            h,
            g: vec![[0.0; 2]; w * h],
            links: vec![[0.0; 2]; w * h],
            mass: vec![0.0; w * h],
            member: Vec::new(),
        };
        Coarse { level, pyramid }
    }

    /// Adds the cells whose first pixel lies in `core` from `gb`, the `window` of the frame
    /// (starting on a multiple of the cell and reaching a cell and the edge stencil beyond
    /// `core`, [`Coarse::margin`]).
    pub fn add(&mut self, gb: &GBuffer, params: &AnalysisParams, (window, core): (Rect, Rect)) {
        let cell = self.pyramid.cell();
        debug_assert!(window.x % cell == 0 && window.y % cell == 0);
        let u = params.uniforms(gb.width, gb.height, gb.footprint, false);
        let (edges_buf, g0) = edges(gb, &u, None);
        let (_, part) =
            coarsened(Level::full(gb.width as usize, gb.height as usize, &edges_buf, g0), self.pyramid);
        let cells = |from: u32, len: u32| from.div_ceil(cell)..(from + len).div_ceil(cell);
        let (xs, ys) = (cells(core.x, core.w), cells(core.y, core.h));
        let (ox, oy) = ((window.x / cell) as usize, (window.y / cell) as usize);
        for cy in ys.map(|y| y as usize) {
            for cx in xs.clone().map(|x| x as usize) {
                self.level.set_cell(cy * self.level.w + cx, &part, (cy - oy) * part.w + cx - ox);
            }
        }
    }

    /// How far beyond a core (frame pixels) a window must reach for [`Coarse::add`]: a
    /// cell's links read its right and lower neighbours' children, and the conductance of
    /// a pixel beyond them reads its own neighbours.
    pub fn margin(pyramid: Pyramid) -> u32 {
        pyramid.cell() + 2
    }

    /// The level after the pyramid's coarse steps.
    pub fn diffused(self) -> Coarse {
        let steps = self.pyramid.coarse_steps;
        Coarse { level: self.level.diffused(steps), ..self }
    }

    /// The cells of `window` (frame pixels, starting on a multiple of the cell) into
    /// `part`, that window's coarsest level.
    fn fill(&self, part: &mut Level, window: Rect) {
        let cell = self.pyramid.cell() as usize;
        let (ox, oy) = (window.x as usize / cell, window.y as usize / cell);
        for y in 0..part.h {
            for x in 0..part.w {
                part.set_cell(y * part.w + x, &self.level, (y + oy) * self.level.w + x + ox);
            }
        }
    }
}

/// [`descriptor`] of a tile's window whose frame's coarsest level, diffused, is `coarse`:
/// the window is coarsened as the frame is, its coarsest cells are replaced by the frame's,
/// and the pyramid comes back down; its pixels farther than [`Pyramid::fine_reach`] from
/// the window's border are the whole frame's, bit for bit.
pub fn descriptor_from(gb: &GBuffer, params: &AnalysisParams, coarse: &Coarse) -> Result<Descriptor> {
    params.check()?;
    let window = params.window.map_or(Rect::whole(gb.width, gb.height), |w| w.rect);
    let u = params.uniforms(gb.width, gb.height, gb.footprint, false);
    let (edges_buf, g0) = edges(gb, &u, None);
    let (w, h) = (gb.width as usize, gb.height as usize);
    let (levels, mut coarsest) = coarsened(Level::full(w, h, &edges_buf, g0), coarse.pyramid);
    coarse.fill(&mut coarsest, window);
    let g = back_down(levels, coarsest).g;
    let curv = hessian(&u, &edges_buf, &g);
    Ok(Descriptor { width: gb.width, height: gb.height, edges: edges_buf, g, curv })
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
