//! The CPU twin of the quantization passes.
//!
//! The CPU twin works on planes (L, a, b as separate rows of f32) and computes every filter
//! row by row with the tap loop outside the pixel loop, so the pixel loop is straight-line
//! arithmetic the compiler vectorizes; exp and tanh are polynomial for the same reason (a
//! table lookup or a libm call in that loop stops vectorization). Rows run in parallel.

use super::{bilateral_radius, dog_weights, Bilateral, Dog, QuantizeParams};
use crate::color::{from_srgb8, lab_to_rgb, rgb_to_lab, to_srgb8_fast};
use crate::math::{exp_fast, floor_fast, tanh_fast};
use rayon::prelude::*;

/// Soft quantization of one L value (Winnemöller's Eq. for Q).
#[inline(always)]
pub fn soft_quantize(l: f32, levels: u32, phi: f32) -> f32 {
    let dq = 100.0 / levels as f32;
    let qn = floor_fast(l / dq + 0.5) * dq;
    qn + 0.5 * dq * tanh_fast(phi * (l - qn))
}

/// A picture as CIELab planes, row-major.
#[derive(Clone)]
struct Planes {
    w: usize,
    h: usize,
    l: Vec<f32>,
    a: Vec<f32>,
    b: Vec<f32>,
}

impl Planes {
    /// Lab planes of a picture whose pixel `i` is linear RGB `rgb(i)`, rows in parallel.
    fn from_fn(w: usize, h: usize, rgb: impl Fn(usize) -> [f32; 3] + Sync) -> Planes {
        let mut p = Planes { w, h, l: vec![0.0; w * h], a: vec![0.0; w * h], b: vec![0.0; w * h] };
        p.l.par_chunks_mut(w)
            .zip(p.a.par_chunks_mut(w))
            .zip(p.b.par_chunks_mut(w))
            .enumerate()
            .for_each(|(y, ((l, a), b))| lab_row_into(&rgb, w, y, [l, a, b]));
        p
    }

    fn row(&self, y: usize) -> [&[f32]; 3] {
        let r = y * self.w..(y + 1) * self.w;
        [&self.l[r.clone()], &self.a[r.clone()], &self.b[r]]
    }

    /// Row `y + k` clamped into the picture.
    fn row_clamped(&self, y: usize, k: i32) -> [&[f32]; 3] {
        self.row((y as i32 + k).clamp(0, self.h as i32 - 1) as usize)
    }
}

/// Row `y` of a picture (pixel `i` is linear RGB `rgb(i)`) into Lab rows: gathered first
/// (a call per pixel), then converted in one loop without calls, which vectorizes.
fn lab_row_into(rgb: &impl Fn(usize) -> [f32; 3], w: usize, y: usize, [l, a, b]: [&mut [f32]; 3]) {
    let (mut r, mut g, mut bl) = (vec![0.0f32; w], vec![0.0f32; w], vec![0.0f32; w]);
    for x in 0..w {
        [r[x], g[x], bl[x]] = rgb(y * w + x);
    }
    let (l, a, b) = (&mut l[..w], &mut a[..w], &mut b[..w]);
    for x in 0..w {
        let c = rgb_to_lab([r[x], g[x], bl[x]]);
        (l[x], a[x], b[x]) = (c[0], c[1], c[2]);
    }
}

/// `row` with `r` clamped copies of its end values on each side.
fn padded(row: &[f32], r: usize) -> Vec<f32> {
    let (first, last) = (row[0], row[row.len() - 1]);
    std::iter::repeat_n(first, r).chain(row.iter().copied()).chain(std::iter::repeat_n(last, r)).collect()
}

/// One output row of a bilateral direction: `tap(j)` gives the three planes' samples at
/// offset j − r for every pixel of the row. The bilateral is most of the full path's time,
/// so on x86-64 CPUs with AVX2 and FMA the same code is compiled a second time for them
/// (8 lanes and fused multiply-adds instead of SSE2's 4) and chosen at run time.
fn bilateral_row<'a>(
    centre: [&[f32]; 3],
    tap: impl Fn(usize) -> [&'a [f32]; 3],
    spatial: &[f32],
    inv_range: f32,
    out: [&mut [f32]; 3],
) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
        // SAFETY: the CPU has both features, checked just above.
        return unsafe { bilateral_row_avx2(centre, tap, spatial, inv_range, out) };
    }
    bilateral_row_body(centre, tap, spatial, inv_range, out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn bilateral_row_avx2<'a>(
    centre: [&[f32]; 3],
    tap: impl Fn(usize) -> [&'a [f32]; 3],
    spatial: &[f32],
    inv_range: f32,
    out: [&mut [f32]; 3],
) {
    bilateral_row_body(centre, tap, spatial, inv_range, out)
}

#[inline(always)]
fn bilateral_row_body<'a>(
    centre: [&[f32]; 3],
    tap: impl Fn(usize) -> [&'a [f32]; 3],
    spatial: &[f32],
    inv_range: f32,
    out: [&mut [f32]; 3],
) {
    let w = centre[0].len();
    let [ol, oa, ob] = out;
    // Blocks of pixels keep the four running sums in the first-level cache across taps.
    const BLOCK: usize = 64;
    for x0 in (0..w).step_by(BLOCK) {
        let n = BLOCK.min(w - x0);
        let [cl, ca, cb] = centre.map(|c| &c[x0..x0 + n]);
        let (mut sl, mut sa, mut sb, mut sw) =
            ([0.0f32; BLOCK], [0.0f32; BLOCK], [0.0f32; BLOCK], [0.0f32; BLOCK]);
        for (j, &ws) in spatial.iter().enumerate() {
            let [tl, ta, tb] = tap(j).map(|t| &t[x0..x0 + n]);
            for x in 0..n {
                let (dl, da, db) = (tl[x] - cl[x], ta[x] - ca[x], tb[x] - cb[x]);
                let wt = ws * exp_fast(-(dl * dl + da * da + db * db) * inv_range);
                sl[x] += wt * tl[x];
                sa[x] += wt * ta[x];
                sb[x] += wt * tb[x];
                sw[x] += wt;
            }
        }
        for x in 0..n {
            let inv = 1.0 / sw[x];
            (ol[x0 + x], oa[x0 + x], ob[x0 + x]) = (sl[x] * inv, sa[x] * inv, sb[x] * inv);
        }
    }
}

/// One direction (0: x, 1: y) of the bilateral filter (CPU twin of `bilateral`).
fn bilateral_planes(src: &Planes, b: &Bilateral, axis: u32) -> Planes {
    let r = bilateral_radius(b);
    let spatial: Vec<f32> =
        (-r..=r).map(|k| (-((k * k) as f32) / (2.0 * b.sigma_d * b.sigma_d)).exp()).collect();
    let inv_range = 1.0 / (2.0 * b.sigma_r * b.sigma_r);
    let mut out =
        Planes { l: vec![0.0; src.l.len()], a: vec![0.0; src.a.len()], b: vec![0.0; src.b.len()], ..*src };
    let w = src.w;
    out.l.par_chunks_mut(w).zip(out.a.par_chunks_mut(w)).zip(out.b.par_chunks_mut(w)).enumerate().for_each(
        |(y, ((ol, oa), ob))| {
            let centre = src.row(y);
            if axis == 0 {
                let pad = centre.map(|c| padded(c, r as usize));
                bilateral_row(
                    centre,
                    |j| [&pad[0][j..], &pad[1][j..], &pad[2][j..]],
                    &spatial,
                    inv_range,
                    [ol, oa, ob],
                );
            } else {
                bilateral_row(
                    centre,
                    |j| src.row_clamped(y, j as i32 - r),
                    &spatial,
                    inv_range,
                    [ol, oa, ob],
                );
            }
        },
    );
    out
}

/// The DoG's two blurs of one row of L along x, (S(σe), S(√1.6 σe)), into zeroed rows.
fn dog_blur_row(l: &[f32], weights: &[[f32; 2]], oe: &mut [f32], or: &mut [f32]) {
    let w = l.len();
    let pad = padded(l, weights.len() / 2);
    let (oe, or) = (&mut oe[..w], &mut or[..w]);
    for (j, &[we, wr]) in weights.iter().enumerate() {
        let t = &pad[j..j + w];
        for x in 0..w {
            oe[x] += we * t[x];
            or[x] += wr * t[x];
        }
    }
}

/// A band of rows for the last stage: the source row of each local row (clamped at the
/// picture's edges, so neighbours are plain offsets), their Lab, and the L the DoG sees.
struct Strip {
    rows: Vec<usize>,
    lab: [Vec<f32>; 3],
    /// `None`: the DoG sees `lab[0]` (no bilateral).
    edges: Option<Vec<f32>>,
}

/// Rows per strip of the last stage: small enough that a strip's planes stay in cache,
/// large enough that its halo rows (computed twice) cost little.
const STRIP_ROWS: usize = 64;

/// The last stage in strips of rows, in parallel: soft quantization with its gradient, DoG
/// edges (both blur directions) and Lab → linear RGB. `fill(strip)` fills a strip's Lab (and
/// edge L) rows; `store(row_out, [r, g, b])` stores a row of linear RGB. A strip's intermediate rows never
/// leave the cache, so the picture crosses memory once here.
fn finish_in_strips<T: Send>(
    (w, h): (usize, usize),
    fill: impl Fn(&mut Strip) + Sync,
    p: &QuantizeParams,
    out: &mut [T],
    per_pixel: usize,
    store: impl Fn(&mut [T], [Vec<f32>; 3]) + Sync,
) {
    let weights = p.dog.as_ref().map(dog_weights).unwrap_or_default();
    let halo = (weights.len() / 2).max(1);
    out.par_chunks_mut(STRIP_ROWS * w * per_pixel).enumerate().for_each(|(k, chunk)| {
        let (y0, n) = (k * STRIP_ROWS, chunk.len() / (w * per_pixel));
        let rows: Vec<usize> = (y0 as i64 - halo as i64..(y0 + n + halo) as i64)
            .map(|y| y.clamp(0, h as i64 - 1) as usize)
            .collect();
        let len = rows.len() * w;
        let mut strip = Strip { rows, lab: std::array::from_fn(|_| vec![0.0; len]), edges: None };
        fill(&mut strip);
        let (mut se, mut sr) = (vec![0.0f32; len], vec![0.0f32; len]);
        if p.dog.is_some() {
            let edges = strip.edges.as_ref().unwrap_or(&strip.lab[0]);
            for ((l, oe), or) in edges.chunks(w).zip(se.chunks_mut(w)).zip(sr.chunks_mut(w)) {
                dog_blur_row(l, &weights, oe, or);
            }
        }
        for (i, row_out) in chunk.chunks_mut(w * per_pixel).enumerate() {
            let c = i + halo;
            let dog = p.dog.as_ref().map(|d| {
                let band = |plane| {
                    (c - weights.len() / 2..=c + weights.len() / 2).map(|j| row_of(plane, w, j)).collect()
                };
                (band(&se), band(&sr), d)
            });
            let [l, a, b] = strip.lab.each_ref().map(|plane| row_of(plane, w, c));
            let (up, down) = (row_of(&strip.lab[0], w, c - 1), row_of(&strip.lab[0], w, c + 1));
            let rgb = combine_row(l, up, down, [a, b], dog, &weights, p);
            store(row_out, rgb);
        }
    });
}

/// Row `j` of a plane `w` wide.
fn row_of(plane: &[f32], w: usize, j: usize) -> &[f32] {
    &plane[j * w..(j + 1) * w]
}

/// The DoG's x-blurred rows (S(σe), S(√1.6 σe)) of the band around one row, and its
/// parameters.
type DogBand<'a> = (Vec<&'a [f32]>, Vec<&'a [f32]>, &'a Dog);

/// One row of the last stage: `up` and `down` are the L rows around `l`, `dog` the DoG's
/// x-blurred rows of the band around it. Linear RGB out.
fn combine_row(
    l: &[f32],
    up: &[f32],
    down: &[f32],
    [a, b]: [&[f32]; 2],
    dog: Option<DogBand>,
    weights: &[[f32; 2]],
    p: &QuantizeParams,
) -> [Vec<f32>; 3] {
    let w = l.len();
    let (up, down, a, b) = (&up[..w], &down[..w], &a[..w], &b[..w]);
    // Fresh rows: the compiler knows they alias nothing, so the loops need no checks.
    let mut dog_l = vec![1.0f32; w];
    if let Some((se, sr, d)) = dog {
        let (mut ye, mut yr) = (vec![0.0f32; w], vec![0.0f32; w]);
        for ((te, tr), &[we, wr]) in se.iter().zip(&sr).zip(weights) {
            let (te, tr) = (&te[..w], &tr[..w]);
            for x in 0..w {
                ye[x] += we * te[x];
                yr[x] += wr * tr[x];
            }
        }
        let (tau, phi_e) = (d.tau, d.phi_e);
        for x in 0..w {
            let diff = ye[x] - tau * yr[x];
            dog_l[x] = if diff > 0.0 { 1.0 } else { 1.0 + tanh_fast(phi_e * diff) };
        }
    }
    let (phi_lo, phi_hi, grad_scale) = (p.sharpness.0, p.sharpness.1, p.grad_scale);
    let lp = padded(l, 1);
    let (lp, l) = (&lp[..w + 2], &l[..w]);
    let (mut r, mut g, mut bl) = (vec![0.0f32; w], vec![0.0f32; w], vec![0.0f32; w]);
    for x in 0..w {
        let gx = lp[x + 2] - lp[x];
        let gy = down[x] - up[x];
        let grad = 0.5 * (gx * gx + gy * gy).sqrt();
        let t = (grad / grad_scale).clamp(0.0, 1.0);
        let phi = phi_lo + (phi_hi - phi_lo) * t;
        let lq = soft_quantize(l[x], p.levels, phi) * dog_l[x];
        let rgb = lab_to_rgb([lq, a[x], b[x]]);
        (r[x], g[x], bl[x]) = (rgb[0].max(0.0), rgb[1].max(0.0), rgb[2].max(0.0));
    }
    [r, g, bl]
}

/// The whole CPU stylization of a `w` x `h` picture whose pixel `i` is linear RGB `rgb(i)`.
/// Without bilateral only the strips run, straight from the input.
fn stylize<T: Send>(
    (w, h): (usize, usize),
    rgb: impl Fn(usize) -> [f32; 3] + Sync,
    p: &QuantizeParams,
    out: &mut [T],
    per_pixel: usize,
    store: impl Fn(&mut [T], [Vec<f32>; 3]) + Sync,
) {
    let Some(b) = &p.bilateral else {
        let fill = |s: &mut Strip| {
            let [l, a, bb] = &mut s.lab;
            for (((y, l), a), bb) in
                s.rows.iter().zip(l.chunks_mut(w)).zip(a.chunks_mut(w)).zip(bb.chunks_mut(w))
            {
                lab_row_into(&rgb, w, *y, [l, a, bb]);
            }
        };
        return finish_in_strips((w, h), fill, p, out, per_pixel, store);
    };
    let mut planes = Planes::from_fn(w, h, &rgb);
    let mut edges_l = None;
    for it in 0..b.iterations {
        if it == b.edge_iterations && p.dog.is_some() {
            edges_l = Some(planes.l.clone());
        }
        planes = bilateral_planes(&bilateral_planes(&planes, b, 0), b, 1);
    }
    let fill = |s: &mut Strip| {
        let take =
            |plane: &[f32]| s.rows.iter().flat_map(|&y| plane[y * w..(y + 1) * w].iter().copied()).collect();
        s.lab = [take(&planes.l), take(&planes.a), take(&planes.b)];
        s.edges = edges_l.as_deref().map(take);
    };
    finish_in_strips((w, h), fill, p, out, per_pixel, store);
}

/// The whole stylization on the CPU: linear RGBA in, linear RGBA out (alpha passes through).
pub fn cpu(rgba: &[[f32; 4]], w: u32, h: u32, p: &QuantizeParams) -> Vec<[f32; 4]> {
    let mut out: Vec<[f32; 4]> = rgba.to_vec();
    let rgb = |i: usize| [rgba[i][0], rgba[i][1], rgba[i][2]];
    stylize((w as usize, h as usize), rgb, p, &mut out, 1, |row, [r, g, b]| {
        for (px, ((r, g), b)) in row.iter_mut().zip(r.iter().zip(&g).zip(&b)) {
            [px[0], px[1], px[2]] = [*r, *g, *b];
        }
    });
    out
}

/// The CPU twin on an sRGB8 picture, as the GPU pass takes and gives it.
pub fn cpu_image(picture: &image::RgbaImage, p: &QuantizeParams) -> image::RgbaImage {
    let (w, h) = (picture.width() as usize, picture.height() as usize);
    let decode: Vec<f32> = (0..=255u8).map(from_srgb8).collect();
    let raw = picture.as_raw();
    let rgb = |i: usize| {
        [decode[raw[4 * i] as usize], decode[raw[4 * i + 1] as usize], decode[raw[4 * i + 2] as usize]]
    };
    let mut out = raw.clone();
    stylize((w, h), rgb, p, &mut out, 4, |row, rgb| {
        // Encode each channel in its own loop (vectorizable), then interleave.
        let [r, g, b] = rgb.map(|c| c.iter().map(|&v| to_srgb8_fast(v)).collect::<Vec<u8>>());
        for (px, ((r, g), b)) in row.chunks_exact_mut(4).zip(r.iter().zip(&g).zip(&b)) {
            [px[0], px[1], px[2]] = [*r, *g, *b];
        }
    });
    image::RgbaImage::from_raw(w as u32, h as u32, out).expect("same size as the input")
}
