//! Feature lines from the descriptor: **ridges and valleys**, where the principal curvature
//! of larger magnitude is extremal along its own principal direction (convex: ridge,
//! concave: valley), and **suggestive contours**, image-space valleys of n·v (DeCarlo et
//! al. 2004's approximation: n_z is minimal across the direction in which it curves most),
//! away from silhouettes. Being the descriptor's, they are view-centred and take its scale
//! and importance map: a coarse scale draws fewer, longer lines.
//!
//! Each kind is a scalar field `g` (a directional derivative) whose zero crossings on the
//! sides between neighbouring pixels, found to sub-pixel position by linear interpolation,
//! are joined cell by cell (marching squares) and then chained, pruned, smoothed and
//! simplified as the silhouettes and creases are.

use super::extract::{chain_polylines, depth_at, LineKind, LineParams, Polyline};
use crate::analysis::Descriptor;
use crate::gbuffer::GBuffer;
use crate::tiles::Rect;
use glam::Vec2;
use std::collections::HashMap;

/// Which feature lines to find, and their thresholds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FeatureParams {
    /// Ridges (convex extrema).
    pub ridges: bool,
    /// Valleys (concave extrema).
    pub valleys: bool,
    /// Suggestive contours.
    pub suggestive: bool,
    /// |κ| (per image height) a ridge or valley must exceed.
    pub curvature_threshold: f32,
    /// How strongly n·v must curve across a suggestive contour (per image height²).
    pub suggestive_threshold: f32,
    /// How far (pixels) lines keep from silhouettes, creases and the background: the
    /// descriptor's curvature is blended to zero towards them over about the diffusion's
    /// reach, which makes a false extremum just inside the outline. At least 4.
    pub margin: f32,
}

impl Default for FeatureParams {
    fn default() -> Self {
        FeatureParams {
            ridges: false,
            valleys: false,
            suggestive: false,
            curvature_threshold: 6.0,
            suggestive_threshold: 60.0,
            margin: 4.0,
        }
    }
}

impl FeatureParams {
    /// These thresholds with the kinds `kinds` asks for.
    pub fn for_kinds(self, kinds: super::LineKinds) -> FeatureParams {
        FeatureParams {
            ridges: kinds.has(LineKind::Ridge),
            valleys: kinds.has(LineKind::Valley),
            suggestive: kinds.has(LineKind::Suggestive),
            ..self
        }
    }

    /// Whether any kind is asked for.
    pub fn any(&self) -> bool {
        self.ridges || self.valleys || self.suggestive
    }

    /// How far beyond a frame's part the G-buffer and the silhouette and crease weights
    /// must be known to find the part's lines: the margin's dilation, the fields' stencils
    /// (one pixel), the cells' far sides (one) and the weights' own stencil (one).
    pub fn reach(&self) -> u32 {
        self.margin.max(4.0).round() as u32 + 4
    }
}

/// Below this (|κ1| − |κ2|) / (|κ1| + |κ2|) the principal directions are not followed.
const ANISOTROPY: f32 = 0.2;

/// Per pixel: the derivative whose zero crossings are the lines, the direction it is taken
/// along (axial, image axes, y down), the kind a crossing there would be, and the value a
/// crossing must exceed (already compared with the threshold: `None` below it).
struct Field {
    /// (g, direction, kind) per pixel, together: one pass writes them.
    px: Vec<(f32, Vec2, Option<LineKind>)>,
    /// Maxima (ridges, valleys) or minima (suggestive contours) of the underlying value.
    maxima: bool,
}

/// Feature polylines in the pixels of `gb` (the descriptor's size).
pub fn extract(gb: &GBuffer, desc: &Descriptor, params: &FeatureParams, lines: &LineParams) -> Vec<Polyline> {
    let whole = Rect::whole(gb.width, gb.height);
    let found = segments(gb, desc, params, (whole, whole, (gb.width, gb.height)));
    found.lines(lines, &|p| depth_at(gb, p))
}

/// The segments of feature lines joined in cells, with their ends' positions, in frame
/// terms: side ids `2i` (between frame pixel `i` and its right neighbour) and `2i + 1` (its
/// lower one), and for each segment where a scan of the whole frame finds it.
#[derive(Debug, Default)]
pub(crate) struct Segments {
    pub(crate) at: HashMap<u32, (Vec2, LineKind)>,
    pub(crate) list: Vec<(u64, LineKind, u32, u32)>,
}

impl Segments {
    /// The chained polylines of every kind; `depth` gives a point's depth.
    pub(crate) fn lines(
        mut self,
        params: &LineParams,
        depth: &(dyn Fn(Vec2) -> f32 + Sync),
    ) -> Vec<Polyline> {
        self.list.sort_unstable_by_key(|s| s.0);
        let pos = |id: u32| self.at.get(&id).map_or(Vec2::ZERO, |c| c.0);
        // Kinds chain independently: in parallel, gathered in `LineKind::ALL` order.
        use rayon::prelude::*;
        let per_kind: Vec<Vec<Polyline>> = LineKind::ALL
            .par_iter()
            .map(|&kind| {
                let edges: Vec<(u32, u32)> =
                    self.list.iter().filter(|s| s.1 == kind).map(|s| (s.2, s.3)).collect();
                match edges.is_empty() {
                    true => vec![],
                    false => chain_polylines(edges, &pos, depth, params, kind),
                }
            })
            .collect();
        per_kind.into_iter().flatten().collect()
    }

    /// Adds `other`'s segments and positions.
    pub(crate) fn extend(&mut self, other: Segments) {
        self.at.extend(other.at);
        self.list.extend(other.list);
    }
}

/// The feature segments of the cells whose top-left pixel lies in `core`, found in `gb`,
/// the `window` of a frame of `frame` pixels (the window holds `core` grown by the
/// margin and three pixels: the fields' stencils and the cells' far sides).
pub(crate) fn segments(
    gb: &GBuffer,
    desc: &Descriptor,
    params: &FeatureParams,
    (window, core, frame): (Rect, Rect, (u32, u32)),
) -> Segments {
    let interior = interior_mask(gb, desc, params.margin);
    let part = (window, core, frame.0);
    // The two fields are independent: found side by side.
    let (mut out, suggestive) = rayon::join(
        || match params.ridges || params.valleys {
            true => cell_segments(&curvature_field(gb, desc, params, &interior), gb, part),
            false => Segments::default(),
        },
        || match params.suggestive {
            true => cell_segments(&suggestive_field(gb, params, &interior, frame.1), gb, part),
            false => Segments::default(),
        },
    );
    out.extend(suggestive);
    out
}

/// Per pixel: surface farther than `margin` from an outline, crease or the frame's border.
fn interior_mask(gb: &GBuffer, desc: &Descriptor, margin: f32) -> Vec<bool> {
    use rayon::prelude::*;
    let (w, h) = (gb.width as usize, gb.height as usize);
    let r = margin.max(4.0).round() as usize;
    let edge: Vec<u32> =
        (0..w * h).map(|j| (!gb.covered(j) || desc.ws(j) > 0.01 || desc.wc(j) > 0.5) as u32).collect();
    // Box dilation by running counts (the frame's border counts as an edge too): along each
    // row, rows in parallel; then down the columns, a row at a time with a count a column.
    let mut across = vec![0u32; w * h];
    across.par_chunks_mut(w).zip(edge.par_chunks(w)).for_each(|(out, row)| {
        let mut count: u32 = row[..r.min(w)].iter().sum();
        for k in 0..w {
            if k + r < w {
                count += row[k + r];
            }
            if k > r {
                count -= row[k - r - 1];
            }
            out[k] = (count > 0 || k < r || k + r >= w) as u32;
        }
    });
    let mut count = vec![0u32; w];
    for row in across.chunks(w).take(r.min(h)) {
        count.iter_mut().zip(row).for_each(|(c, v)| *c += v);
    }
    let mut interior = vec![false; w * h];
    for k in 0..h {
        if k + r < h {
            count.iter_mut().zip(&across[(k + r) * w..][..w]).for_each(|(c, v)| *c += v);
        }
        if k > r {
            count.iter_mut().zip(&across[(k - r - 1) * w..][..w]).for_each(|(c, v)| *c -= v);
        }
        let border = k < r || k + r >= h;
        interior[k * w..][..w].iter_mut().zip(&count).for_each(|(o, c)| *o = !border && *c == 0);
    }
    interior
}

/// Central differences of `v` at pixel `i` (x right, y down), per pixel.
fn gradient(v: &[f32], w: usize, i: usize) -> Vec2 {
    Vec2::new(0.5 * (v[i + 1] - v[i - 1]), 0.5 * (v[i + w] - v[i - w]))
}

fn curvature_field(gb: &GBuffer, desc: &Descriptor, p: &FeatureParams, interior: &[bool]) -> Field {
    use rayon::prelude::*;
    let n = gb.texels.len();
    let w = gb.width as usize;
    // The principal curvature of larger magnitude, and its direction in image axes.
    let larger = |i: usize| {
        let (ku, kv, u) = (desc.ku(i), desc.kv(i), desc.u(i));
        if ku.abs() >= kv.abs() {
            (ku, Vec2::new(u.x, -u.y))
        } else {
            (kv, Vec2::new(u.y, u.x))
        }
    };
    let mag: Vec<f32> = (0..n).into_par_iter().map(|i| larger(i).0.abs()).collect();
    let texel = |i: usize| {
        let (k, d) = larger(i);
        let (a, b) = (desc.ku(i).abs(), desc.kv(i).abs());
        // Near an umbilic (a round cap, a sphere) the principal direction is arbitrary and
        // every direction crosses zero: no line there.
        if !interior[i] || mag[i] < p.curvature_threshold || (a - b).abs() < ANISOTROPY * (a + b) {
            return (0.0, d, None);
        }
        let kind = match k > 0.0 {
            true if p.valleys => Some(LineKind::Valley),
            false if p.ridges => Some(LineKind::Ridge),
            _ => None,
        };
        (gradient(&mag, w, i).dot(d), d, kind)
    };
    Field { px: (0..n).into_par_iter().map(texel).collect(), maxima: true }
}

/// Suggestive contours of `gb`, a G-buffer of (or in) a frame `height` pixels tall.
fn suggestive_field(gb: &GBuffer, p: &FeatureParams, interior: &[bool], height: u32) -> Field {
    use rayon::prelude::*;
    let (w, h) = (gb.width as usize, height as f32);
    let nz: Vec<f32> = gb.texels.iter().map(|t| t[2]).collect();
    let texel = |i: usize| {
        if !interior[i] {
            return (0.0, Vec2::ZERO, None);
        }
        // The Hessian of n_z (per pixel²) and its eigenvector of largest eigenvalue.
        let (xx, yy) = (nz[i + 1] - 2.0 * nz[i] + nz[i - 1], nz[i + w] - 2.0 * nz[i] + nz[i - w]);
        let xy = 0.25 * (nz[i + w + 1] - nz[i + w - 1] - nz[i - w + 1] + nz[i - w - 1]);
        let (mean, diff) = (0.5 * (xx + yy), (0.25 * (xx - yy) * (xx - yy) + xy * xy).sqrt());
        if (mean + diff) * h * h < p.suggestive_threshold {
            return (0.0, Vec2::ZERO, None);
        }
        let d = half_angle(Vec2::new(xx - yy, 2.0 * xy));
        (gradient(&nz, w, i).dot(d), d, Some(LineKind::Suggestive))
    };
    Field { px: (0..nz.len()).into_par_iter().map(texel).collect(), maxima: false }
}

/// The unit vector at half the angle of `doubled` (x ≥ 0, as `from_angle(atan2 / 2)` gives),
/// without trigonometry: (a + r, b) halves the angle of (a, b) of length r; near the
/// negative x axis (|b|, ±(r − a)) does, without cancellation.
fn half_angle(doubled: Vec2) -> Vec2 {
    let (a, b, r) = (doubled.x, doubled.y, doubled.length());
    let v = if a >= 0.0 { Vec2::new(a + r, b) } else { Vec2::new(b.abs(), (r - a).copysign(b)) };
    v.try_normalize().unwrap_or(Vec2::X)
}

/// Where `g` crosses zero between pixels `a` and `b` (`step` from a to b), as the fraction
/// of the way, if that crossing is an extremum of the kind the field wants.
fn crossing(f: &Field, a: usize, b: usize, step: Vec2) -> Option<(f32, LineKind)> {
    let ((ga, da, ka), (gb, db, kb)) = (f.px[a], f.px[b]);
    let kind = ka?;
    if kb != Some(kind) {
        return None;
    }
    // Directions are axial: g is odd in the direction, so b's is read along a's.
    let gb = if da.dot(db) < 0.0 { -gb } else { gb };
    let along = da.dot(step);
    if along.abs() < 0.2 {
        return None;
    }
    // A maximum: g falls through zero moving along +dir (a minimum: it rises).
    let s = along.signum() * if f.maxima { 1.0 } else { -1.0 };
    (ga * s > 0.0 && gb * s < 0.0).then(|| (ga / (ga - gb), kind))
}

/// The segments of one field: crossings on pixel sides, joined inside each 2x2 cell whose
/// top-left pixel lies in `core`, in frame terms (see [`segments`]).
fn cell_segments(f: &Field, gb: &GBuffer, (window, core, frame_w): (Rect, Rect, u32)) -> Segments {
    use rayon::prelude::*;
    let (w, h) = (gb.width as usize, gb.height as usize);
    let at_frame = |i: usize| ((i % w) as u32 + window.x, (i / w) as u32 + window.y);
    let frame_index = |i: usize| {
        let (x, y) = at_frame(i);
        y as u64 * frame_w as u64 + x as u64
    };
    let side = |i: usize, down: bool| (2 * frame_index(i) + down as u64) as u32;
    let centre = |i: usize| {
        let (x, y) = at_frame(i);
        Vec2::new(x as f32 + 0.5, y as f32 + 0.5)
    };
    // Only pixels of some kind can start a crossing: a sparse list, then a map by side.
    let found: Vec<(usize, bool, Vec2, LineKind)> = (0..w * h)
        .into_par_iter()
        .filter(|&i| f.px[i].2.is_some())
        .flat_map_iter(|i| {
            let (x, y) = (i % w, i / w);
            let right = (x + 1 < w).then(|| (false, i + 1, Vec2::X));
            let down = (y + 1 < h).then(|| (true, i + w, Vec2::Y));
            [right, down].into_iter().flatten().filter_map(move |(down, j, step)| {
                crossing(f, i, j, step).map(|(t, k)| (i, down, centre(i) + step * t, k))
            })
        })
        .collect();
    let at: HashMap<u32, (Vec2, LineKind)> = found.iter().map(|&(i, d, p, k)| (side(i, d), (p, k))).collect();
    // The cells touching a crossing: a right side bounds the cells above and below it, a
    // lower side those left and right of it (cell (x, y) spans pixels x..x+1, y..y+1).
    let mut cells: Vec<usize> = Vec::new();
    for &(i, down, _, _) in &found {
        cells.push(i);
        if down && i % w > 0 {
            cells.push(i - 1);
        } else if !down && i >= w {
            cells.push(i - w);
        }
    }
    cells.sort_unstable();
    cells.dedup();
    let inside = window.local(&core);
    let in_core = |i: usize| {
        let (x, y) = ((i % w) as u32, (i / w) as u32);
        x >= inside.x && y >= inside.y && x < inside.x + inside.w && y < inside.y + inside.h
    };
    let mut out = Segments::default();
    for i in cells.into_iter().filter(|&i| in_core(i)) {
        if i % w + 1 >= w || i / w + 1 >= h {
            continue;
        }
        // The cell's four sides: top, bottom, left, right.
        let sides = [side(i, false), side(i + w, false), side(i, true), side(i + 1, true)];
        for (j, &(a, b)) in cell_pairs(&sides, &at).iter().enumerate() {
            out.list.push((4 * frame_index(i) + j as u64, at[&a].1, a, b));
            for s in [a, b] {
                out.at.insert(s, at[&s]);
            }
        }
    }
    out
}

/// The crossings of one cell joined in pairs of one kind: two join; four (a saddle) join as
/// the two shortest pairs.
fn cell_pairs(sides: &[u32; 4], at: &HashMap<u32, (Vec2, LineKind)>) -> smallvec::SmallVec<[(u32, u32); 2]> {
    let mut found = smallvec::SmallVec::<[(u32, Vec2, LineKind); 4]>::new();
    for &s in sides {
        if let Some(&(p, k)) = at.get(&s) {
            found.push((s, p, k));
        }
    }
    let same = |a: usize, b: usize| found[a].2 == found[b].2;
    let pair = |a: usize, b: usize| (found[a].0, found[b].0);
    match found.len() {
        2 if same(0, 1) => smallvec::smallvec![pair(0, 1)],
        4 => {
            let len = |a: usize, b: usize| found[a].1.distance(found[b].1);
            [((0, 1), (2, 3)), ((0, 2), (1, 3)), ((0, 3), (1, 2))]
                .into_iter()
                .filter(|&(p, q)| same(p.0, p.1) && same(q.0, q.1))
                .min_by(|&(p, q), &(x, y)| {
                    (len(p.0, p.1) + len(q.0, q.1)).total_cmp(&(len(x.0, x.1) + len(y.0, y.1)))
                })
                .map(|(p, q)| smallvec::smallvec![pair(p.0, p.1), pair(q.0, q.1)])
                .unwrap_or_default()
        }
        _ => smallvec::SmallVec::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn half_angle_is_the_trigonometric_one() {
        for k in -1000..=1000 {
            let theta = k as f32 / 1000.0 * std::f32::consts::PI;
            for r in [1e-6f32, 0.3, 40.0] {
                let got = half_angle(Vec2::from_angle(theta) * r);
                let want = Vec2::from_angle(0.5 * (theta.sin() * r).atan2(theta.cos() * r));
                assert!((got - want).length() < 1e-5, "θ {theta}, r {r}: {got} against {want}");
            }
        }
        assert_eq!(half_angle(Vec2::ZERO), Vec2::X);
    }
}
