//! Line extraction from the G-buffer. Between every two 4-neighbour pixels the shared
//! pixel side is a *crack*: a silhouette crack where coverage differs or depth jumps more
//! than the normals explain, a crease crack where the normals turn by more than the crease
//! angle. Cracks of one kind are chained into polylines at pixel corners (junctions split
//! them, closed loops stay closed), smoothed to remove the pixel staircase, simplified
//! (Douglas–Peucker) and short fragments dropped.

use crate::gbuffer::GBuffer;
use crate::tiles::Rect;
use glam::Vec2;
use std::collections::HashMap;

/// What a line depicts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum LineKind {
    /// A depth discontinuity or the outline against the background.
    Silhouette,
    /// A normal discontinuity on a continuous surface.
    Crease,
    /// A convex extremum of the larger principal curvature ([`super::features`]).
    Ridge,
    /// A concave extremum of the larger principal curvature.
    Valley,
    /// A suggestive contour: a valley of n·v away from silhouettes.
    Suggestive,
}

impl LineKind {
    /// Every kind, in drawing order.
    pub const ALL: [LineKind; 5] =
        [LineKind::Suggestive, LineKind::Ridge, LineKind::Valley, LineKind::Crease, LineKind::Silhouette];

    /// The kind's name in settings and SVG group ids (plural).
    pub fn name(self) -> &'static str {
        match self {
            LineKind::Silhouette => "silhouettes",
            LineKind::Crease => "creases",
            LineKind::Ridge => "ridges",
            LineKind::Valley => "valleys",
            LineKind::Suggestive => "suggestive",
        }
    }
}

/// A set of line kinds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct LineKinds(u8);

impl LineKinds {
    /// No lines.
    pub const NONE: LineKinds = LineKinds(0);
    /// Silhouettes and creases: the outline drawing.
    pub const OUTLINE: LineKinds = LineKinds(1 << LineKind::Silhouette as u8 | 1 << LineKind::Crease as u8);

    /// The set of `kinds`.
    pub fn of(kinds: &[LineKind]) -> LineKinds {
        LineKinds(kinds.iter().fold(0, |m, k| m | 1 << *k as u8))
    }

    /// Whether `kind` is in the set.
    pub fn has(self, kind: LineKind) -> bool {
        self.0 & (1 << kind as u8) != 0
    }

    /// Whether the set is empty.
    pub fn is_empty(self) -> bool {
        self.0 == 0
    }

    /// The kinds in the set, in drawing order.
    pub fn kinds(self) -> Vec<LineKind> {
        LineKind::ALL.into_iter().filter(|k| self.has(*k)).collect()
    }
}

/// A polyline in picture pixels (x right, y down).
#[derive(Clone, Debug, PartialEq)]
pub struct Polyline {
    /// Vertices; a closed loop does not repeat its first vertex.
    pub points: Vec<Vec2>,
    /// View depth at each vertex (the nearer surface at a silhouette); for tapering.
    pub depth: Vec<f32>,
    /// Whether the last vertex connects back to the first.
    pub closed: bool,
    /// Silhouette or crease.
    pub kind: LineKind,
    /// How strong the feature is at each vertex, as a multiple of its kind's threshold (at
    /// least 1): |κ| for ridges and valleys, n·v's curvature for suggestive contours. Empty
    /// for silhouettes and creases, which have no strength.
    pub strength: Vec<f32>,
}

impl Polyline {
    /// Length in pixels (closing segment included).
    pub fn length(&self) -> f32 {
        let open: f32 = self.points.windows(2).map(|w| w[0].distance(w[1])).sum();
        let close = match (self.closed, self.points.first(), self.points.last()) {
            (true, Some(a), Some(b)) => a.distance(*b),
            _ => 0.0,
        };
        open + close
    }
}

/// Line extraction settings.
#[derive(Clone, Copy, Debug)]
pub struct LineParams {
    /// Normals turning by more than this (degrees) between neighbours make a crease.
    pub crease_angle: f32,
    /// A depth step counts as a silhouette when it exceeds `depth_jump` pixel footprints
    /// beyond what the surface slopes of the two pixels predict.
    pub depth_jump: f32,
    /// Staircase smoothing iterations.
    pub smoothing: u32,
    /// Douglas–Peucker tolerance, pixels.
    pub tolerance: f32,
    /// Polylines shorter than this (pixels) are dropped.
    pub min_length: f32,
    /// Extract creases too.
    pub creases: bool,
}

impl Default for LineParams {
    fn default() -> Self {
        LineParams {
            crease_angle: crate::settings::LinesSettings::default().crease_angle,
            depth_jump: 2.0,
            smoothing: 4,
            tolerance: 0.25,
            min_length: 10.0,
            creases: true,
        }
    }
}

/// Pixel corner (i, j) as one index in a (w + 1) x (h + 1) lattice.
pub(crate) type Corner = u32;

/// Extracts silhouette and crease polylines.
pub fn extract(gb: &GBuffer, params: &LineParams) -> Vec<Polyline> {
    let whole = Rect::whole(gb.width, gb.height);
    let cracks = cracks(gb, (whole, whole, gb.width), params);
    outlines(&cracks, gb.width, &|p| depth_at(gb, p), params)
}

/// The silhouette and crease polylines of `cracks` (in the order a scan of the whole frame
/// finds them) of a frame `frame_w` pixels wide; `depth` is [`depth_at`] of the frame.
pub(crate) fn outlines(
    cracks: &[Crack],
    frame_w: u32,
    depth: &dyn Fn(Vec2) -> f32,
    params: &LineParams,
) -> Vec<Polyline> {
    let mut out = Vec::new();
    for kind in [LineKind::Silhouette, LineKind::Crease] {
        let edges: Vec<(Corner, Corner)> =
            cracks.iter().filter(|c| c.kind == kind).map(|c| (c.a, c.b)).collect();
        out.extend(chain_polylines(edges, (&|c| corner_pos(c, frame_w), None), depth, params, kind));
    }
    out
}

/// What is known of a line's nodes: a node's position and, if its kind has one, its
/// strength ([`Polyline::strength`]).
pub(crate) type Nodes<'a> = (&'a dyn Fn(u32) -> Vec2, Option<&'a dyn Fn(u32) -> f32>);

/// Edges between nodes chained into pruned, smoothed, simplified polylines; `depth` gives
/// each point's depth.
pub(crate) fn chain_polylines(
    edges: Vec<(u32, u32)>,
    (pos, strength): Nodes,
    depth: &dyn Fn(Vec2) -> f32,
    params: &LineParams,
    kind: LineKind,
) -> Vec<Polyline> {
    let mut out = Vec::new();
    for chain in pruned_chains(edges, params.min_length, pos, params.smoothing) {
        let closed = chain.closed;
        let mut points: Vec<Vec2> = chain.corners.iter().map(|&c| pos(c)).collect();
        smooth(&mut points, closed, params.smoothing);
        let mut strength: Vec<f32> =
            strength.map(|s| chain.corners.iter().map(|&c| s(c)).collect()).unwrap_or_default();
        smooth(&mut strength, closed, params.smoothing);
        // A vertex is kept where the line bends or where its pen (1 / strength) changes.
        let pen: Vec<f32> = strength.iter().map(|s| 1.0 / s.max(1.0)).collect();
        let n = points.len();
        let off = |a: usize, b: usize, i: usize| {
            if pen.is_empty() {
                return 0.0;
            }
            let t = (i - a) as f32 / (b - a) as f32;
            (pen[i % n] - (pen[a % n] + t * (pen[b % n] - pen[a % n]))).abs() / PEN_TOLERANCE
        };
        let kept = kept_points(&points, closed, params.tolerance, off);
        let points: Vec<Vec2> = kept.iter().map(|&k| points[k]).collect();
        // Silhouettes and creases have no strength: an empty list stays empty.
        let strength: Vec<f32> = kept.iter().filter_map(|&k| strength.get(k).copied()).collect();
        let depth = points.iter().map(|p| depth(*p)).collect();
        out.push(Polyline { points, depth, closed, kind, strength });
    }
    out
}

/// How far simplification may move a line's pen (1 / strength, see [`Polyline::strength`])
/// from the straight blend between the vertices it keeps.
const PEN_TOLERANCE: f32 = 0.04;

impl LineParams {
    /// How far from a line's nodes the depth lookup reads pixels: smoothing makes a point an
    /// average of the nodes within [`LineParams::smoothing`] steps along its chain (one
    /// pixel each), and the four pixels around it lie within 1.5 pixels of it.
    pub fn depth_reach(&self) -> u32 {
        self.smoothing + 2
    }

    /// How far beyond a frame's part the G-buffer must be known to find the part's cracks
    /// and their depths: the cracks' corners lie on the part's border or inside, and
    /// classifying a crack reads two pixels around it.
    pub fn reach(&self) -> u32 {
        (self.depth_reach() + 1).max(2)
    }
}

/// The nearest surface's depth among the four pixels around a point (0 if none); `texel`
/// gives a pixel's depth (0 for background or outside the frame).
pub(crate) fn depth_near(p: Vec2, texel: impl Fn(i64, i64) -> f32) -> f32 {
    let (x0, y0) = ((p.x - 0.5).floor() as i64, (p.y - 0.5).floor() as i64);
    let mut best = f32::INFINITY;
    for (x, y) in [(x0, y0), (x0 + 1, y0), (x0, y0 + 1), (x0 + 1, y0 + 1)] {
        let d = texel(x, y);
        if d > 0.0 {
            best = best.min(d);
        }
    }
    if best.is_finite() {
        best
    } else {
        0.0
    }
}

/// [`depth_near`] in a whole frame's G-buffer.
pub(crate) fn depth_at(gb: &GBuffer, p: Vec2) -> f32 {
    depth_near(p, |x, y| {
        let inside = x >= 0 && y >= 0 && x < gb.width as i64 && y < gb.height as i64;
        if inside {
            gb.texels[(y as u32 * gb.width + x as u32) as usize][3]
        } else {
            0.0
        }
    })
}

pub(crate) fn corner_pos(c: Corner, w: u32) -> Vec2 {
    Vec2::new((c % (w + 1)) as f32, (c / (w + 1)) as f32)
}

/// A crack: its two corners in the frame's lattice, its kind, and where a scan of the
/// whole frame finds it (pixel by pixel, the right side before the lower).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Crack {
    pub(crate) order: u64,
    pub(crate) a: Corner,
    pub(crate) b: Corner,
    pub(crate) kind: LineKind,
}

/// The cracks of `gb`, the `window` of a frame `frame_w` pixels wide, whose first pixel
/// lies in `core` (frame pixels; the window holds the two pixels around it that the
/// classification reads), in scan order.
pub(crate) fn cracks(gb: &GBuffer, (window, core, frame_w): (Rect, Rect, u32), p: &LineParams) -> Vec<Crack> {
    let (w, h) = (gb.width, gb.height);
    let corner = |i: u32, j: u32| (j + window.y) * (frame_w + 1) + i + window.x;
    let order = |x: u32, y: u32, lower: u64| {
        ((y + window.y) as u64 * frame_w as u64 + (x + window.x) as u64) * 2 + lower
    };
    let cos_crease = p.crease_angle.to_radians().cos();
    let local = window.local(&core);
    let mut out = Vec::new();
    for y in local.y..local.y + local.h {
        for x in local.x..local.x + local.w {
            let i = (y * w + x) as usize;
            // Right neighbour: the crack is the vertical side at x + 1.
            if x + 1 < w {
                if let Some(kind) = classify(gb, i, i + 1, 0, cos_crease, p) {
                    out.push(Crack {
                        order: order(x, y, 0),
                        a: corner(x + 1, y),
                        b: corner(x + 1, y + 1),
                        kind,
                    });
                }
            }
            // Lower neighbour: the horizontal side at y + 1.
            if y + 1 < h {
                if let Some(kind) = classify(gb, i, i + w as usize, 1, cos_crease, p) {
                    out.push(Crack {
                        order: order(x, y, 1),
                        a: corner(x, y + 1),
                        b: corner(x + 1, y + 1),
                        kind,
                    });
                }
            }
        }
    }
    out
}

/// What separates pixels `a` and `b` (neighbours along `axis`: 0 = x, 1 = y), if anything.
fn classify(
    gb: &GBuffer,
    a: usize,
    b: usize,
    axis: usize,
    cos_crease: f32,
    p: &LineParams,
) -> Option<LineKind> {
    let (ta, tb) = (gb.texels[a], gb.texels[b]);
    let (ca, cb) = (ta[3] > 0.0, tb[3] > 0.0);
    if ca != cb {
        return Some(LineKind::Silhouette);
    }
    if !ca {
        return None;
    }
    if touches_background(gb, a) || touches_background(gb, b) {
        // At grazing angles next to the outline depth changes fast but smoothly: the outline
        // itself is the line there.
        return crease(ta, tb, cos_crease, p);
    }
    let d = 0.5 * (ta[3] + tb[3]);
    let footprint = d * gb.footprint.0 + gb.footprint.1;
    let jump = (ta[3] - tb[3]).abs() / footprint;
    // The depth change per pixel a surface of normal n has along this axis: |n_axis / nz|.
    let slope = |t: [f32; 4]| (t[axis].abs() / t[2].max(0.02)).min(50.0);
    if jump > p.depth_jump * (1.0 + 0.5 * (slope(ta) + slope(tb)))
        && stands_out(gb, a, b, axis, jump * footprint)
    {
        return Some(LineKind::Silhouette);
    }
    crease(ta, tb, cos_crease, p)
}

/// A real depth discontinuity is a step: the depth changes between `a` and `b` much more
/// than between either of them and its next pixel along the axis. On steep smooth surface
/// (grazing views) the changes grow gradually instead.
fn stands_out(gb: &GBuffer, a: usize, b: usize, axis: usize, step: f32) -> bool {
    let (w, h) = (gb.width as usize, gb.height as usize);
    let depth = |i: usize| gb.texels[i][3];
    let (before, after) = match axis {
        0 => ((!a.is_multiple_of(w)).then(|| a - 1), (b % w + 1 < w).then_some(b + 1)),
        _ => ((a >= w).then(|| a - w), (b / w + 1 < h).then_some(b + w)),
    };
    let change = |i: Option<usize>, j: usize| match i {
        Some(i) if depth(i) > 0.0 => (depth(i) - depth(j)).abs(),
        _ => 0.0,
    };
    step > 2.0 * change(before, a).max(change(after, b))
}

fn crease(ta: [f32; 4], tb: [f32; 4], cos_crease: f32, p: &LineParams) -> Option<LineKind> {
    let cos = ta[0] * tb[0] + ta[1] * tb[1] + ta[2] * tb[2];
    (p.creases && cos < cos_crease).then_some(LineKind::Crease)
}

/// Whether pixel `i` has an uncovered 4-neighbour.
fn touches_background(gb: &GBuffer, i: usize) -> bool {
    let (w, h) = (gb.width as usize, gb.height as usize);
    let (x, y) = (i % w, i / w);
    let empty = |j: usize| gb.texels[j][3] <= 0.0;
    (x > 0 && empty(i - 1))
        || (x + 1 < w && empty(i + 1))
        || (y > 0 && empty(i - w))
        || (y + 1 < h && empty(i + w))
}

struct Chain {
    corners: Vec<Corner>,
    edges: Vec<usize>,
    closed: bool,
    /// How many of its two ends are free (touch no other crack of its kind).
    free_ends: u32,
}

/// Chains, with short isolated fragments and short spurs (pieces with one free end) removed;
/// the rest is chained again, so lines that met a removed spur join up.
fn pruned_chains(
    mut edges: Vec<(Corner, Corner)>,
    min_length: f32,
    pos: &dyn Fn(u32) -> Vec2,
    smoothing: u32,
) -> Vec<Chain> {
    // The length the chain will have once smoothed (a staircase is longer than its line).
    let short = |c: &Chain| {
        let mut p: Vec<Vec2> = c.corners.iter().map(|&k| pos(k)).collect();
        smooth(&mut p, c.closed, smoothing);
        Polyline { points: p, depth: vec![], closed: c.closed, kind: LineKind::Silhouette, strength: vec![] }
            .length()
            < min_length
    };
    for _ in 0..4 {
        let chains = chain(&edges);
        let drop: Vec<usize> =
            chains.iter().filter(|c| c.free_ends > 0 && short(c)).flat_map(|c| c.edges.clone()).collect();
        if drop.is_empty() {
            let chains = chains.into_iter().filter(|c| !(c.closed && short(c))).collect();
            return merge_connectors(chains, &short);
        }
        let mut keep = vec![true; edges.len()];
        drop.into_iter().for_each(|k| keep[k] = false);
        edges = edges.into_iter().zip(keep).filter_map(|(e, k)| k.then_some(e)).collect();
    }
    chain(&edges)
}

/// The corners of a set of edges and, for each, the edges that meet there (in edge order):
/// corners by rank among the sorted distinct ones, adjacency in one flat list.
struct Graph {
    /// The distinct corners, sorted.
    corners: Vec<Corner>,
    /// Each edge's two ends, by rank.
    ends: Vec<(usize, usize)>,
    /// Where each corner's edges start in `edges` (one more entry than corners).
    first: Vec<usize>,
    edges: Vec<usize>,
}

impl Graph {
    fn new(edges: &[(Corner, Corner)]) -> Graph {
        let mut corners: Vec<Corner> = edges.iter().flat_map(|&(a, b)| [a, b]).collect();
        corners.sort_unstable();
        corners.dedup();
        let rank = |c: Corner| corners.binary_search(&c).expect("every end is a corner");
        let ends: Vec<(usize, usize)> = edges.iter().map(|&(a, b)| (rank(a), rank(b))).collect();
        let mut first = vec![0; corners.len() + 1];
        ends.iter().for_each(|&(a, b)| [a, b].into_iter().for_each(|c| first[c + 1] += 1));
        (1..first.len()).for_each(|c| first[c] += first[c - 1]);
        let (mut fill, mut list) = (first.clone(), vec![0; 2 * edges.len()]);
        for (k, &(a, b)) in ends.iter().enumerate() {
            for c in [a, b] {
                list[fill[c]] = k;
                fill[c] += 1;
            }
        }
        Graph { corners, ends, first, edges: list }
    }

    /// The edges at corner `c` (a rank).
    fn at(&self, c: usize) -> &[usize] {
        &self.edges[self.first[c]..self.first[c + 1]]
    }
}

/// Chains edges into maximal paths through corners of degree 2; the rest are closed loops.
/// Paths start at free ends, then at junctions.
fn chain(edges: &[(Corner, Corner)]) -> Vec<Chain> {
    let g = Graph::new(edges);
    let mut used = vec![false; edges.len()];
    let other = |k: usize, c: usize| if g.ends[k].0 == c { g.ends[k].1 } else { g.ends[k].0 };
    let walk = |start: usize, first: usize, used: &mut Vec<bool>| -> (Vec<Corner>, Vec<usize>) {
        let (mut corners, mut ids, mut at, mut k) = (vec![g.corners[start]], vec![], start, first);
        loop {
            used[k] = true;
            ids.push(k);
            at = other(k, at);
            corners.push(g.corners[at]);
            match g.at(at).iter().copied().find(|&e| !used[e]) {
                Some(e) if g.at(at).len() == 2 => k = e,
                _ => return (corners, ids),
            }
        }
    };
    let free = |c: &Corner| (g.at(g.corners.binary_search(c).expect("a chain's corner")).len() == 1) as u32;
    let mut out = Vec::new();
    // Free ends first, then junctions, each by corner (a deterministic result).
    let (ends, junctions): (Vec<usize>, Vec<usize>) =
        (0..g.corners.len()).filter(|&c| g.at(c).len() != 2).partition(|&c| g.at(c).len() == 1);
    for c in ends.into_iter().chain(junctions) {
        for &k in g.at(c) {
            if !used[k] {
                let (corners, ids) = walk(c, k, &mut used);
                let free_ends = free(&corners[0]) + corners.last().map_or(0, free);
                out.push(Chain { corners, edges: ids, closed: false, free_ends });
            }
        }
    }
    for k in 0..edges.len() {
        if !used[k] {
            let (mut corners, ids) = walk(g.ends[k].0, k, &mut used);
            let closed = corners.first() == corners.last();
            if closed {
                corners.pop();
            }
            let free_ends = if closed { 0 } else { free(&corners[0]) + corners.last().map_or(0, free) };
            out.push(Chain { corners, edges: ids, closed, free_ends });
        }
    }
    out
}

/// Appends each short piece between two junctions to a longer chain ending at one of its
/// junctions: a drawing wants strokes, not 3-pixel links.
fn merge_connectors(chains: Vec<Chain>, too_short: &dyn Fn(&Chain) -> bool) -> Vec<Chain> {
    let connector: Vec<bool> = chains.iter().map(|c| !c.closed && c.free_ends == 0 && too_short(c)).collect();
    let mut slots: Vec<Option<Chain>> = chains.into_iter().map(Some).collect();
    let ends = |c: &Chain| (c.corners[0], *c.corners.last().expect("a chain has corners"));
    // Where the hosts (open, long enough) end.
    let mut at: HashMap<Corner, Vec<usize>> = HashMap::new();
    for (k, c) in slots.iter().enumerate() {
        let c = c.as_ref().expect("all filled");
        if !c.closed && !connector[k] {
            let (a, b) = ends(c);
            at.entry(a).or_default().push(k);
            at.entry(b).or_default().push(k);
        }
    }
    for k in 0..slots.len() {
        if !connector[k] {
            continue;
        }
        let (a, b) = ends(slots[k].as_ref().expect("not yet merged"));
        let host =
            [a, b].into_iter().find_map(|e| at.get(&e).and_then(|v| v.first().copied()).map(|h| (h, e)));
        let Some((h, shared)) = host else { continue };
        let piece = slots[k].take().expect("not yet merged");
        let host = slots[h].as_mut().expect("hosts stay");
        let mut p = piece.corners;
        if p[0] != shared {
            p.reverse(); // p now starts at the shared junction
        }
        let new_end = *p.last().expect("non-empty");
        if *host.corners.last().expect("non-empty") == shared {
            host.corners.extend(&p[1..]);
        } else {
            p.reverse();
            p.pop();
            p.append(&mut host.corners);
            host.corners = p;
        }
        host.edges.extend(piece.edges);
        // The host no longer ends at the junction but where the piece did.
        if let Some(v) = at.get_mut(&shared) {
            v.retain(|&x| x != h);
        }
        at.entry(new_end).or_default().push(h);
    }
    slots.into_iter().flatten().collect()
}

/// Laplacian smoothing with weight ½; open polylines keep their ends.
fn smooth<T>(points: &mut [T], closed: bool, iterations: u32)
where
    T: Copy + std::ops::Mul<f32, Output = T> + std::ops::Add<Output = T>,
{
    let n = points.len();
    if n < 3 {
        return;
    }
    let mut prev = points.to_vec();
    let blend = |p: T, a: T, b: T| p * 0.5 + (a + b) * 0.25;
    for _ in 0..iterations {
        prev.copy_from_slice(points);
        for (i, w) in prev.windows(3).enumerate() {
            points[i + 1] = blend(w[1], w[0], w[2]);
        }
        if closed {
            points[0] = blend(prev[0], prev[n - 1], prev[1]);
            points[n - 1] = blend(prev[n - 1], prev[n - 2], prev[0]);
        }
    }
}

/// Douglas–Peucker simplification; a closed loop is split at its two farthest-apart points.
pub fn simplify(points: &[Vec2], closed: bool, tolerance: f32) -> Vec<Vec2> {
    kept_points(points, closed, tolerance, |_, _, _| 0.0).into_iter().map(|k| points[k]).collect()
}

/// The indices of the points Douglas–Peucker keeps, in order: every point dropped lies
/// within `tolerance` of the chord between the kept points around it, and its `off(a, b, i)`
/// (another measure of how far point `i` strays from chord `a`–`b`, in its own tolerances)
/// is at most 1. A closed loop is split at point 0 and the point farthest from it; then
/// `off` gets indices along the loop, `n` standing for point 0 again.
pub(crate) fn kept_points(
    points: &[Vec2],
    closed: bool,
    tolerance: f32,
    off: impl Fn(usize, usize, usize) -> f32,
) -> Vec<usize> {
    let n = points.len();
    if n < 3 {
        return (0..n).collect();
    }
    let at = |k: usize| points[k % n];
    let last = if closed { n } else { n - 1 };
    let mut keep = vec![false; last + 1];
    (keep[0], keep[last]) = (true, true);
    let mut stack = vec![];
    if closed {
        let from_first = |k: usize| points[0].distance_squared(points[k]);
        let far = (1..n).max_by(|&a, &b| from_first(a).total_cmp(&from_first(b))).unwrap_or(1);
        keep[far] = true;
        stack.extend([(0, far), (far, n)]);
    } else {
        stack.push((0, last));
    }
    while let Some((a, b)) = stack.pop() {
        let (pa, pb) = (at(a), at(b));
        let dir = (pb - pa).normalize_or_zero();
        let dist = |p: Vec2| if dir == Vec2::ZERO { p.distance(pa) } else { (p - pa).perp_dot(dir).abs() };
        let stray = |i: usize| (dist(at(i)), off(a, b, i));
        let worst = (a + 1..b)
            .map(|i| (i, stray(i)))
            .max_by(|x, y| (x.1 .0 / tolerance).max(x.1 .1).total_cmp(&(y.1 .0 / tolerance).max(y.1 .1)));
        if let Some((i, (d, o))) = worst {
            if d > tolerance || o > 1.0 {
                keep[i] = true;
                stack.push((a, i));
                stack.push((i, b));
            }
        }
    }
    (0..n).filter(|&k| keep[k]).collect()
}
