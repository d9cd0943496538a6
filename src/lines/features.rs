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

/// Which feature lines to find, and their thresholds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FeatureParams {
    /// Ridges (convex extrema).
    pub ridges: bool,
    /// Valleys (concave extrema).
    pub valleys: bool,
    /// Suggestive contours.
    pub suggestive: bool,
    /// |κ| (per image height) a ridge must exceed.
    pub ridge_threshold: f32,
    /// |κ| (per image height) a valley must exceed.
    pub valley_threshold: f32,
    /// How strongly n·v must curve across a suggestive contour (per image height²).
    pub suggestive_threshold: f32,
    /// How far (pixels) lines keep from silhouettes, creases and the background: the
    /// descriptor's curvature is blended to zero towards them over about the diffusion's
    /// reach, which makes a false extremum just inside the outline. At least 4.
    pub margin: f32,
}

impl Default for FeatureParams {
    fn default() -> Self {
        // The declared defaults (crate::settings), so each is stated once.
        let l = crate::settings::LinesSettings::default();
        FeatureParams {
            ridges: false,
            valleys: false,
            suggestive: false,
            ridge_threshold: l.ridge_threshold,
            valley_threshold: l.valley_threshold,
            suggestive_threshold: l.suggestive_threshold,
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

/// One pixel of a field: the derivative `g` whose zero crossings are the lines, the
/// direction it is taken along (axial, image axes, y down), the kind a crossing there
/// would be (`None` below the threshold, near outlines, or where no direction is followed)
/// and its strength (a multiple of the kind's threshold, [`Polyline::strength`]).
#[derive(Clone, Copy, Debug)]
struct Texel {
    g: f32,
    dir: Vec2,
    kind: Option<LineKind>,
    strength: f32,
}

/// A pixel where no line can cross.
const NO_LINE: Texel = Texel { g: 0.0, dir: Vec2::ZERO, kind: None, strength: 0.0 };

/// A field: its texel at a pixel of the window (one where the interior mask holds, so its
/// stencils stay inside), and whether its lines are maxima (ridges, valleys) or minima
/// (suggestive contours) of the value it differentiates.
struct Field<F> {
    texel: F,
    maxima: bool,
}

/// Feature polylines in the pixels of `gb` (the descriptor's size).
pub fn extract(gb: &GBuffer, desc: &Descriptor, params: &FeatureParams, lines: &LineParams) -> Vec<Polyline> {
    let whole = Rect::whole(gb.width, gb.height);
    let found = segments(gb, desc, params, (whole, whole, (gb.width, gb.height)));
    found.lines(lines, &|p| depth_at(gb, p))
}

/// A zero crossing of a field: its side id (see [`Segments`]), position, kind and strength.
pub(crate) type Crossing = (u32, Vec2, LineKind, f32);

/// The segments of feature lines joined in cells, with their ends' positions, in frame
/// terms: side ids `2i` (between frame pixel `i` and its right neighbour) and `2i + 1` (its
/// lower one), and for each segment where a scan of the whole frame finds it.
#[derive(Debug, Default)]
pub(crate) struct Segments {
    pub(crate) at: Vec<Crossing>,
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
        // A side may hold a crossing of each field, and sides shared by two tiles' cells
        // come twice, alike: crossings are known by side and kind.
        let key = |c: &Crossing| (c.0, c.2 as u8);
        self.at.sort_unstable_by_key(key);
        self.at.dedup_by_key(|c| key(c));
        // Chained by their rank (which keeps the sides' order).
        let rank = |side: u32, kind: LineKind| {
            self.at.binary_search_by_key(&(side, kind as u8), key).expect("a segment's ends are kept") as u32
        };
        let pos = |r: u32| self.at[r as usize].1;
        let strength = |r: u32| self.at[r as usize].3;
        // Kinds chain independently: in parallel, gathered in `LineKind::ALL` order.
        use rayon::prelude::*;
        let per_kind: Vec<Vec<Polyline>> = LineKind::ALL
            .par_iter()
            .map(|&kind| {
                let edges: Vec<(u32, u32)> = self
                    .list
                    .iter()
                    .filter(|s| s.1 == kind)
                    .map(|s| (rank(s.2, kind), rank(s.3, kind)))
                    .collect();
                match edges.is_empty() {
                    true => vec![],
                    false => chain_polylines(edges, (&pos, Some(&strength)), depth, params, kind),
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
    let (w, h) = (gb.width as usize, frame.1 as f32);
    let part = ((w, gb.height as usize), (window, core, frame.0));
    let mut out = Segments::default();
    if params.ridges || params.valleys {
        let texel = |i: usize| curvature_texel(desc, params, (&interior, w), i);
        out.extend(cell_segments(&Field { texel, maxima: true }, part));
    }
    if params.suggestive {
        let texel = |i: usize| suggestive_texel(gb, params, (&interior, w), h, i);
        out.extend(cell_segments(&Field { texel, maxima: false }, part));
    }
    out
}

/// Per pixel: surface farther than `margin` from an outline, crease or the frame's border.
fn interior_mask(gb: &GBuffer, desc: &Descriptor, margin: f32) -> Vec<bool> {
    use rayon::prelude::*;
    let (w, h) = (gb.width as usize, gb.height as usize);
    let r = margin.max(4.0).round() as usize;
    // Box dilation (the frame's border counts as an edge too), rows in parallel: along each
    // row by a running count, then down the columns as the union of the 2r + 1 rows around.
    let mut across = vec![0u8; w * h];
    across.par_chunks_mut(w).enumerate().for_each(|(y, out)| {
        let edge: Vec<u32> = (y * w..(y + 1) * w)
            .map(|j| (!gb.covered(j) || desc.ws(j) > 0.01 || desc.wc(j) > 0.5) as u32)
            .collect();
        let mut count: u32 = edge[..r.min(w)].iter().sum();
        for k in 0..w {
            if k + r < w {
                count += edge[k + r];
            }
            if k > r {
                count -= edge[k - r - 1];
            }
            out[k] = (count > 0 || k < r || k + r >= w) as u8;
        }
    });
    let mut interior = vec![false; w * h];
    interior.par_chunks_mut(w).enumerate().filter(|(y, _)| *y >= r && y + r < h).for_each(|(y, out)| {
        let mut near = across[y * w..][..w].to_vec();
        for row in across[(y - r) * w..(y + r + 1) * w].chunks(w) {
            near.iter_mut().zip(row).for_each(|(n, e)| *n |= e);
        }
        out.iter_mut().zip(&near).for_each(|(o, n)| *o = *n == 0);
    });
    interior
}

/// The ridge and valley field at pixel `i` of a window `w` pixels wide: the derivative of
/// the larger |κ| along its own principal direction.
fn curvature_texel(desc: &Descriptor, p: &FeatureParams, (interior, w): (&[bool], usize), i: usize) -> Texel {
    if !interior[i] {
        return NO_LINE;
    }
    let [ku, kv, ux, uy] = desc.curv[i];
    let (a, b) = (ku.abs(), kv.abs());
    // Near an umbilic (a round cap, a sphere) the principal direction is arbitrary and
    // every direction crosses zero: no line there.
    if (a - b).abs() < ANISOTROPY * (a + b) {
        return NO_LINE;
    }
    // The principal curvature of larger magnitude, and its direction in image axes.
    let (k, dir) = if a >= b { (ku, Vec2::new(ux, -uy)) } else { (kv, Vec2::new(uy, ux)) };
    let (kind, threshold) = match k > 0.0 {
        true if p.valleys => (LineKind::Valley, p.valley_threshold),
        false if p.ridges => (LineKind::Ridge, p.ridge_threshold),
        _ => return NO_LINE,
    };
    if a.max(b) < threshold {
        return NO_LINE;
    }
    let mag = |j: usize| desc.curv[j][0].abs().max(desc.curv[j][1].abs());
    let gradient = Vec2::new(0.5 * (mag(i + 1) - mag(i - 1)), 0.5 * (mag(i + w) - mag(i - w)));
    Texel { g: gradient.dot(dir), dir, kind: Some(kind), strength: a.max(b) / threshold.max(1e-6) }
}

/// The suggestive-contour field at pixel `i` of a window `w` pixels wide, in (or of) a
/// frame `height` pixels tall: the derivative of n_z across the direction in which it
/// curves most.
fn suggestive_texel(
    gb: &GBuffer,
    p: &FeatureParams,
    (interior, w): (&[bool], usize),
    height: f32,
    i: usize,
) -> Texel {
    if !interior[i] {
        return NO_LINE;
    }
    let nz = |j: usize| gb.texels[j][2];
    // The Hessian of n_z (per pixel²) and its eigenvector of largest eigenvalue.
    let (xx, yy) = (nz(i + 1) - 2.0 * nz(i) + nz(i - 1), nz(i + w) - 2.0 * nz(i) + nz(i - w));
    let xy = 0.25 * (nz(i + w + 1) - nz(i + w - 1) - nz(i - w + 1) + nz(i - w - 1));
    let (mean, diff) = (0.5 * (xx + yy), (0.25 * (xx - yy) * (xx - yy) + xy * xy).sqrt());
    let curving = (mean + diff) * height * height;
    if curving < p.suggestive_threshold {
        return NO_LINE;
    }
    let dir = half_angle(Vec2::new(xx - yy, 2.0 * xy));
    let gradient = Vec2::new(0.5 * (nz(i + 1) - nz(i - 1)), 0.5 * (nz(i + w) - nz(i - w)));
    let strength = curving / p.suggestive_threshold.max(1e-6);
    Texel { g: gradient.dot(dir), dir, kind: Some(LineKind::Suggestive), strength }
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
/// of the way, if that crossing is an extremum of the kind the field wants (`maxima`).
fn crossing(maxima: bool, a: Texel, b: Texel, step: Vec2) -> Option<(f32, LineKind)> {
    let kind = a.kind?;
    if b.kind != Some(kind) {
        return None;
    }
    // Directions are axial: g is odd in the direction, so b's is read along a's.
    let gb = if a.dir.dot(b.dir) < 0.0 { -b.g } else { b.g };
    let along = a.dir.dot(step);
    if along.abs() < 0.2 {
        return None;
    }
    // A maximum: g falls through zero moving along +dir (a minimum: it rises).
    let s = along.signum() * if maxima { 1.0 } else { -1.0 };
    (a.g * s > 0.0 && gb * s < 0.0).then(|| (a.g / (a.g - gb), kind))
}

/// Rows of cells a band of the scan takes: its texels (one row more) stay in cache.
const BAND_ROWS: usize = 16;

/// The segments of one field, in a window of `size` pixels: crossings on pixel sides,
/// joined inside each 2x2 cell whose top-left pixel lies in `core`, in frame terms (see
/// [`segments`]). Bands of rows run in parallel; each finds its texels once.
fn cell_segments<F: Fn(usize) -> Texel + Sync>(
    f: &Field<F>,
    ((w, h), (window, core, frame_w)): ((usize, usize), (Rect, Rect, u32)),
) -> Segments {
    use rayon::prelude::*;
    let inside = window.local(&core);
    // Cells need their right and lower pixels in the window.
    let cols = (inside.x as usize, (inside.x + inside.w).min(w as u32 - 1) as usize);
    let rows = (inside.y as usize, (inside.y + inside.h).min(h as u32 - 1) as usize);
    if cols.0 >= cols.1 || rows.0 >= rows.1 {
        return Segments::default();
    }
    let scan = Scan { w, window, frame_w, cols };
    let bands: Vec<Segments> = (rows.0..rows.1)
        .step_by(BAND_ROWS)
        .collect::<Vec<_>>()
        .into_par_iter()
        .map(|top| scan.band(f, top..(top + BAND_ROWS).min(rows.1)))
        .collect();
    let mut out = Segments::default();
    bands.into_iter().for_each(|b| out.extend(b));
    out
}

/// Where a field's cells are scanned: the window (`w` pixels wide) in its frame, and the
/// columns `cols.0..cols.1` of cells.
struct Scan {
    w: usize,
    window: Rect,
    frame_w: u32,
    cols: (usize, usize),
}

impl Scan {
    /// The frame side id of the side right of (or, `down`, below) window pixel (x, y).
    fn side(&self, (x, y): (usize, usize), down: bool) -> u32 {
        let at = (y as u64 + self.window.y as u64) * self.frame_w as u64 + x as u64 + self.window.x as u64;
        (2 * at + down as u64) as u32
    }

    /// The segments of the cells in rows `cells` (window rows).
    fn band<F: Fn(usize) -> Texel + Sync>(&self, f: &Field<F>, cells: std::ops::Range<usize>) -> Segments {
        let (x0, cw) = (self.cols.0, self.cols.1 - self.cols.0 + 1);
        let rows = cells.len() + 1;
        let mut texels = Vec::with_capacity(rows * cw);
        for y in cells.start..cells.start + rows {
            texels.extend((y * self.w + x0..y * self.w + x0 + cw).map(&f.texel));
        }
        // Crossings found, and by side: 1 + their index (0: none), on the right of each
        // pixel (every row of texels) and below it (all but the last).
        let (mut found, mut found_at): (Vec<Crossing>, Vec<(usize, bool)>) = (vec![], vec![]);
        let (mut right, mut below) = (vec![0u32; rows * cw], vec![0u32; rows * cw]);
        for ry in 0..rows {
            let y = cells.start + ry;
            for cx in 0..cw {
                let k = ry * cw + cx;
                if texels[k].kind.is_none() {
                    continue;
                }
                let x = x0 + cx;
                let centre = Vec2::new(
                    (x as u32 + self.window.x) as f32 + 0.5,
                    (y as u32 + self.window.y) as f32 + 0.5,
                );
                let mut add = |into: &mut Vec<u32>, j: usize, step: Vec2, down: bool| {
                    if let Some((t, kind)) = crossing(f.maxima, texels[k], texels[j], step) {
                        let strength = texels[k].strength + t * (texels[j].strength - texels[k].strength);
                        found.push((self.side((x, y), down), centre + step * t, kind, strength));
                        found_at.push((k, down));
                        into[k] = found.len() as u32;
                    }
                };
                if cx + 1 < cw {
                    add(&mut right, k + 1, Vec2::X, false);
                }
                if ry + 1 < rows {
                    add(&mut below, k + cw, Vec2::Y, true);
                }
            }
        }
        let mut out = Segments::default();
        let mut kept = vec![false; found.len()];
        for k in touched(&found_at, (cw, cells.len())) {
            let (ry, cx) = (k / cw, k % cw);
            // The cell's four sides: top, bottom, left, right.
            let sides = [right[k], right[k + cw], below[k], below[k + 1]];
            let order = 4 * (self.side((x0 + cx, cells.start + ry), false) as u64 / 2);
            for (j, (a, b)) in cell_pairs(&sides, &found).into_iter().enumerate() {
                out.list.push((order + j as u64, found[a].2, found[a].0, found[b].0));
                kept[a] = true;
                kept[b] = true;
            }
        }
        out.at = found.into_iter().zip(kept).filter_map(|(c, k)| k.then_some(c)).collect();
        out
    }
}

/// The cells (`k = row · cw + column`, in a band of `rows` rows of cells `cw - 1` wide) that
/// have a crossing `(k, down)` on their sides, in scan order: a side on the right of a pixel
/// bounds the cells below and above it, one below a pixel those right and left of it.
fn touched(crossings: &[(usize, bool)], (cw, rows): (usize, usize)) -> Vec<usize> {
    let mut cells = Vec::with_capacity(2 * crossings.len());
    for &(k, down) in crossings {
        let (ry, cx) = (k / cw, k % cw);
        let (this, other) = match down {
            false => (ry < rows, (ry > 0).then(|| k - cw)),
            true => (cx + 1 < cw, (cx > 0).then(|| k - 1)),
        };
        cells.extend(this.then_some(k).into_iter().chain(other));
    }
    cells.sort_unstable();
    cells.dedup();
    cells
}

/// The crossings (1 + their index in `found`, 0: none) of one cell's sides joined in pairs
/// of one kind: two join; four (a saddle) join as the two shortest pairs.
fn cell_pairs(sides: &[u32; 4], found: &[Crossing]) -> smallvec::SmallVec<[(usize, usize); 2]> {
    let here: smallvec::SmallVec<[usize; 4]> =
        sides.iter().filter(|&&s| s > 0).map(|&s| s as usize - 1).collect();
    let same = |a: usize, b: usize| found[here[a]].2 == found[here[b]].2;
    let pair = |a: usize, b: usize| (here[a], here[b]);
    match here.len() {
        2 if same(0, 1) => smallvec::smallvec![pair(0, 1)],
        4 => {
            let len = |a: usize, b: usize| found[here[a]].1.distance(found[here[b]].1);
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
