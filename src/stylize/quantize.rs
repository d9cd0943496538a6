//! Winnemöller, Olsen and Gooch 2006 ("Real-time video abstraction"): work in CIELab; an
//! iterated separable bilateral filter abstracts the image; DoG edges come from the
//! abstraction after `edge_iterations`; soft quantization of L into `levels` bins with a
//! sharpness adapted to the luminance gradient; back to RGB. GPU passes in
//! `shaders/quantize.wgsl`; [`cpu`] is their twin.

use crate::error::{Error, Result};
use crate::gpu::compute::{self, bind, storage, uniform};
use crate::gpu::{readback, Gpu};
use bytemuck::{Pod, Zeroable};
use rayon::prelude::*;
use wgpu::util::DeviceExt;

/// The bilateral abstraction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bilateral {
    /// Total x-then-y iterations (n_a, 3 to 4 in the paper).
    pub iterations: u32,
    /// Iterations before the DoG edges are taken (n_e).
    pub edge_iterations: u32,
    /// Spatial sigma, pixels.
    pub sigma_d: f32,
    /// Range sigma, Lab units.
    pub sigma_r: f32,
}

/// Difference-of-Gaussians edges.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dog {
    /// Inner sigma σe, pixels (the outer one is √1.6 σe).
    pub sigma_e: f32,
    /// τ, the weight of the outer blur.
    pub tau: f32,
    /// Edge sharpness φe.
    pub phi_e: f32,
}

/// Quantization settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QuantizeParams {
    /// Luminance bins over L ∈ [0, 100].
    pub levels: u32,
    /// Sharpness φq in flat regions and at luminance edges (equal: no adaptation).
    pub sharpness: (f32, f32),
    /// |∇L| per pixel at which φq reaches its edge value.
    pub grad_scale: f32,
    /// Optional abstraction.
    pub bilateral: Option<Bilateral>,
    /// Optional DoG edges.
    pub dog: Option<Dog>,
}

impl Default for QuantizeParams {
    fn default() -> Self {
        QuantizeParams {
            levels: 8,
            sharpness: (3.0, 14.0),
            grad_scale: 2.0,
            bilateral: Some(Bilateral { iterations: 3, edge_iterations: 1, sigma_d: 3.0, sigma_r: 4.25 }),
            dog: Some(Dog { sigma_e: 1.0, tau: 0.98, phi_e: 1.0 }),
        }
    }
}

impl QuantizeParams {
    /// Checks ranges.
    pub fn check(&self) -> Result<()> {
        let bad = |what: &str| Err(Error::Invalid(format!("quantize: {what}")));
        if !(2..=64).contains(&self.levels) {
            return bad(&format!("{} levels is out of range (2 to 64)", self.levels));
        }
        if !(self.sharpness.0 > 0.0 && self.sharpness.1 >= self.sharpness.0 && self.sharpness.1 <= 1000.0) {
            return bad("sharpness must satisfy 0 < flat <= edge <= 1000");
        }
        if let Some(b) = self.bilateral {
            if b.iterations > 16
                || b.edge_iterations > b.iterations
                || !(b.sigma_d > 0.0 && b.sigma_d <= 20.0 && b.sigma_r > 0.0)
            {
                return bad("bilateral needs 0 <= edge iterations <= iterations <= 16, 0 < sigma_d <= 20, sigma_r > 0");
            }
        }
        if let Some(d) = self.dog {
            if !(d.sigma_e > 0.0 && d.sigma_e <= 10.0 && d.tau > 0.0 && d.phi_e > 0.0) {
                return bad("DoG needs 0 < sigma_e <= 10, tau > 0, phi_e > 0");
            }
        }
        Ok(())
    }

    /// The shader's uniforms for a `w` x `h` picture; each pass sets `axis` and `radius`.
    fn uniforms(&self, w: u32, h: u32) -> Uniforms {
        let d = self.dog.unwrap_or(Dog { sigma_e: 1.0, tau: 1.0, phi_e: 1.0 });
        Uniforms {
            size: [w, h],
            axis: 0,
            radius: 0,
            sigma_r: self.bilateral.map_or(1.0, |b| b.sigma_r),
            levels: self.levels as f32,
            phi_lo: self.sharpness.0,
            phi_hi: self.sharpness.1,
            grad_scale: self.grad_scale,
            tau: d.tau,
            phi_e: d.phi_e,
            dog: self.dog.is_some() as u32,
            dog_radius: self.dog.as_ref().map_or(0, dog_radius),
            pad: [0; 3],
            taps: self.taps(),
        }
    }

    /// The shader's tap table (see `taps` in quantize.wgsl).
    fn taps(&self) -> [[f32; 4]; TAPS] {
        let mut taps = [[0.0; 4]; 2 * MAX_RADIUS + 1];
        let k_of = |i: usize| i as i32 - MAX_RADIUS as i32;
        if let Some(d) = &self.dog {
            let r = dog_radius(d);
            let w = dog_weights(d);
            for (i, t) in taps.iter_mut().enumerate().filter(|(i, _)| k_of(*i).abs() <= r) {
                [t[0], t[1]] = w[(k_of(i) + r) as usize];
            }
        }
        if let Some(b) = &self.bilateral {
            for (i, t) in taps.iter_mut().enumerate() {
                t[2] = (-((k_of(i) * k_of(i)) as f32) / (2.0 * b.sigma_d * b.sigma_d)).exp();
            }
        }
        taps
    }
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
struct Uniforms {
    size: [u32; 2],
    axis: u32,
    radius: i32,
    sigma_r: f32,
    levels: f32,
    phi_lo: f32,
    phi_hi: f32,
    grad_scale: f32,
    tau: f32,
    phi_e: f32,
    dog: u32,
    dog_radius: i32,
    pad: [u32; 3],
    taps: [[f32; 4]; TAPS],
}

impl Uniforms {
    /// These uniforms for a pass along `axis` with filter `radius`.
    fn at(&self, axis: u32, radius: i32) -> Uniforms {
        Uniforms { axis, radius, ..*self }
    }
}

/// The largest filter radius, bilateral or DoG (σd ≤ 20, σe ≤ 10; see `check`).
const MAX_RADIUS: usize = 40;
/// Entries of the tap table: offsets −MAX_RADIUS..=MAX_RADIUS.
const TAPS: usize = 2 * MAX_RADIUS + 1;

fn bilateral_radius(b: &Bilateral) -> i32 {
    (2.0 * b.sigma_d).ceil() as i32
}

fn dog_radius(d: &Dog) -> i32 {
    (2.0 * 1.6f32.sqrt() * d.sigma_e).ceil() as i32
}

// ---------------------------------------------------------------- CPU twin

const D: f32 = 6.0 / 29.0;

fn lab_finv(t: f32) -> f32 {
    if t > D {
        t * t * t
    } else {
        3.0 * D * D * (t - 4.0 / 29.0)
    }
}

/// Linear RGB → CIELab (D65), with [`cbrt_fast`] so that pixel loops calling it vectorize.
#[inline(always)]
pub fn rgb_to_lab(c: [f32; 3]) -> [f32; 3] {
    let x = (0.4124564 * c[0] + 0.3575761 * c[1] + 0.1804375 * c[2]) / 0.95047;
    let y = 0.2126729 * c[0] + 0.7151522 * c[1] + 0.0721750 * c[2];
    let z = (0.0193339 * c[0] + 0.119_192 * c[1] + 0.9503041 * c[2]) / 1.08883;
    let fy = lab_f(y);
    [116.0 * fy - 16.0, 500.0 * (lab_f(x) - fy), 200.0 * (fy - lab_f(z))]
}

/// CIELab → linear RGB (D65).
pub fn lab_to_rgb(l: [f32; 3]) -> [f32; 3] {
    let fy = (l[0] + 16.0) / 116.0;
    let x = lab_finv(fy + l[1] / 500.0) * 0.95047;
    let y = lab_finv(fy);
    let z = lab_finv(fy - l[2] / 200.0) * 1.08883;
    [
        3.2404542 * x - 1.5371385 * y - 0.4985314 * z,
        -0.969_266 * x + 1.8760108 * y + 0.0415560 * z,
        0.0556434 * x - 0.2040259 * y + 1.0572252 * z,
    ]
}

/// Soft quantization of one L value (Winnemöller's Eq. for Q).
#[inline(always)]
pub fn soft_quantize(l: f32, levels: u32, phi: f32) -> f32 {
    let dq = 100.0 / levels as f32;
    let qn = floor_fast(l / dq + 0.5) * dq;
    qn + 0.5 * dq * tanh_fast(phi * (l - qn))
}

// The CPU twin works on planes (L, a, b as separate rows of f32) and computes every filter
// row by row with the tap loop outside the pixel loop, so the pixel loop is straight-line
// arithmetic the compiler vectorizes; exp and tanh are polynomial for the same reason (a
// table lookup or a libm call in that loop stops vectorization). Rows run in parallel.

/// ⌊x⌋ for |x| < 2²²: rounding by the 1.5·2²³ trick, then a step down where it rounded up.
/// No float-to-int conversion, which (saturating in Rust) would keep the loop scalar.
#[inline(always)]
fn floor_fast(x: f32) -> f32 {
    let r = (x + 12_582_912.0) - 12_582_912.0;
    if r > x {
        r - 1.0
    } else {
        r
    }
}

/// eˣ (0 below −87): 2^(x log₂e) as 2^⌊·⌋, built in the exponent bits, times a degree-7
/// polynomial for the fraction (relative error ~1e-6).
#[inline(always)]
fn exp_fast(x: f32) -> f32 {
    let t = (x * std::f32::consts::LOG2_E).clamp(-126.0, 127.0);
    let i = floor_fast(t);
    let f = t - i;
    let p = 1.0
        + f * (std::f32::consts::LN_2
            + f * (0.240_226_5
                + f * (0.055_504_11
                    + f * (0.009_618_129
                        + f * (0.001_333_356 + f * (0.000_154_035_3 + f * 0.000_015_252_7))))));
    // i + 127 + 2²³ holds the biased exponent in its low mantissa bits.
    p * f32::from_bits(((i + 127.0 + 8_388_608.0).to_bits() - 0x4B00_0000) << 23)
}

#[inline(always)]
fn tanh_fast(x: f32) -> f32 {
    let e = exp_fast(-2.0 * x.abs());
    ((1.0 - e) / (1.0 + e)).copysign(x)
}

/// ∛x for x ≥ 0: an exponent-bits first guess (within ~5%) and two Newton steps (relative
/// error ~1e-5, a thousandth of an L unit), vectorizable unlike libm's cbrtf.
#[inline(always)]
fn cbrt_fast(x: f32) -> f32 {
    let x = x.max(1e-30);
    let mut y = f32::from_bits(x.to_bits() / 3 + 709_921_077);
    for _ in 0..2 {
        y -= (y * y * y - x) / (3.0 * y * y);
    }
    y
}

/// Lab's f: the cube root above (6/29)³, linear below.
#[inline(always)]
fn lab_f(t: f32) -> f32 {
    if t > D * D * D {
        cbrt_fast(t)
    } else {
        t / (3.0 * D * D) + 4.0 / 29.0
    }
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
    let decode: Vec<f32> = (0..=255u8).map(crate::view::curvature::from_srgb8).collect();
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

/// Linear [0, 1] → sRGB8 without a table or libm, so it vectorizes: v^(1/2.4) = c·√√c with
/// c = ∛v, and the rounding by the 2²³ trick.
#[inline(always)]
fn to_srgb8_fast(v: f32) -> u8 {
    let v = v.clamp(0.0, 1.0);
    let c = cbrt_fast(v);
    let s = if v <= 0.003_130_8 { 12.92 * v } else { 1.055 * c * c.sqrt().sqrt() - 0.055 };
    ((s * 255.0 + 8_388_608.0).to_bits() & 0xFF) as u8
}

/// The DoG's two Gaussian weights per offset −r..=r, each set normalised to sum 1.
fn dog_weights(d: &Dog) -> Vec<[f32; 2]> {
    let r = dog_radius(d);
    let (se, sr) = (d.sigma_e, 1.6f32.sqrt() * d.sigma_e);
    let raw: Vec<[f32; 2]> = (-r..=r)
        .map(|k| {
            let k2 = (k * k) as f32;
            [(-k2 / (2.0 * se * se)).exp(), (-k2 / (2.0 * sr * sr)).exp()]
        })
        .collect();
    let sum = raw.iter().fold([0.0f32; 2], |a, w| [a[0] + w[0], a[1] + w[1]]);
    raw.iter().map(|w| [w[0] / sum[0], w[1] / sum[1]]).collect()
}

// ---------------------------------------------------------------- GPU

/// The compiled quantization pipelines, and the buffers of the last picture size (a batch
/// or a turntable quantizes many frames of one size; allocating and zeroing ~20 MB a frame
/// cost more than the passes on software adapters).
pub struct QuantizePass {
    /// One pipeline per [`Stage`], in its order.
    pipelines: Vec<wgpu::ComputePipeline>,
    layout: wgpu::BindGroupLayout,
    lut: wgpu::Buffer,
    buffers: std::sync::Mutex<Option<Buffers>>,
}

/// Working buffers for one picture size: the sRGB8 input and output, two Lab planes each
/// (L; a b) to ping-pong the bilateral passes, and the DoG's x-blurred pair.
struct Buffers {
    size: (u32, u32),
    input: wgpu::Buffer,
    l: [wgpu::Buffer; 2],
    ab: [wgpu::Buffer; 2],
    pair: wgpu::Buffer,
    output: wgpu::Buffer,
}

impl Buffers {
    fn new(gpu: &Gpu, w: u32, h: u32) -> Buffers {
        let n = w as u64 * h as u64;
        let buf = |label: &str, bytes: u64| {
            gpu.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: n * bytes,
                usage: wgpu::BufferUsages::STORAGE
                    | wgpu::BufferUsages::COPY_SRC
                    | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        };
        Buffers {
            size: (w, h),
            input: buf("lightwarp.stylize.quantize.input", 4),
            l: [buf("lightwarp.stylize.quantize.l0", 4), buf("lightwarp.stylize.quantize.l1", 4)],
            ab: [buf("lightwarp.stylize.quantize.ab0", 8), buf("lightwarp.stylize.quantize.ab1", 8)],
            pair: buf("lightwarp.stylize.quantize.pair", 8),
            output: buf("lightwarp.stylize.quantize.output", 4),
        }
    }
}

impl QuantizePass {
    /// Compiles the pipelines.
    pub fn new(gpu: &Gpu) -> QuantizePass {
        let layout = compute::layout(
            gpu,
            "lightwarp.stylize.quantize",
            &[
                uniform(0, false),
                storage(1, true),
                storage(2, true),
                storage(3, true),
                storage(4, false),
                storage(5, false),
                storage(6, false),
                storage(7, false),
                storage(8, true),
            ],
        );
        let source = include_str!("../../shaders/quantize.wgsl");
        let module = gpu.device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("lightwarp.stylize.quantize"),
            source: wgpu::ShaderSource::Wgsl(source.into()),
        });
        let make = |entry: &str| {
            compute::pipeline_with(
                gpu,
                &format!("lightwarp.stylize.quantize.{entry}"),
                &module,
                entry,
                &[&layout],
            )
        };
        let table: Vec<f32> = (0..=255u8).map(crate::view::curvature::from_srgb8).collect();
        let lut = gpu.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("lightwarp.stylize.quantize.srgb_lut"),
            contents: bytemuck::cast_slice(&table),
            usage: wgpu::BufferUsages::STORAGE,
        });
        QuantizePass {
            pipelines: Stage::ALL.iter().map(|s| make(s.entry())).collect(),
            layout,
            lut,
            buffers: std::sync::Mutex::new(None),
        }
    }

    /// Stylizes an sRGB8 picture on the GPU (alpha passes through).
    pub fn run(&self, gpu: &Gpu, picture: &image::RgbaImage, p: &QuantizeParams) -> Result<image::RgbaImage> {
        self.run_timed(gpu, picture, p, None).map(|(img, _)| img)
    }

    /// [`Self::run`], writing timestamps of each pass into `timer` (which needs room for
    /// 2 + 2 × 16 + 1 passes); returns the passes' names in order.
    pub fn run_timed(
        &self,
        gpu: &Gpu,
        picture: &image::RgbaImage,
        p: &QuantizeParams,
        timer: Option<&crate::gpu::timer::Timer>,
    ) -> Result<(image::RgbaImage, Vec<&'static str>)> {
        p.check()?;
        let (w, h) = picture.dimensions();
        let mut cache = self.buffers.lock().unwrap_or_else(|e| e.into_inner());
        if cache.as_ref().is_none_or(|b| b.size != (w, h)) {
            *cache = Some(Buffers::new(gpu, w, h));
        }
        let bufs = cache.as_ref().expect("made above");
        gpu.queue.write_buffer(&bufs.input, 0, picture.as_raw());
        let mut enc = gpu.device.create_command_encoder(&Default::default());
        let groups = (compute::groups(w, 8), compute::groups(h, 8));
        let base = p.uniforms(w, h);
        let stages = std::cell::RefCell::new(Vec::new());
        // Lab is in plane 0 between passes (each bilateral iteration goes 0 → 1 → 0); a pass
        // reads plane `read` and writes the other.
        let pass = |enc: &mut wgpu::CommandEncoder, stage: Stage, read: usize, axis: u32, radius: i32| {
            let k = stages.borrow().len() as u32;
            stages.borrow_mut().push(stage.entry());
            let ubuf =
                compute::uniform_buffer(gpu, "lightwarp.stylize.quantize.params", &base.at(axis, radius));
            let write = 1 - read;
            let group = bind(
                gpu,
                &self.layout,
                &[
                    ubuf.as_entire_binding(),
                    bufs.input.as_entire_binding(),
                    bufs.l[read].as_entire_binding(),
                    bufs.ab[read].as_entire_binding(),
                    bufs.l[write].as_entire_binding(),
                    bufs.ab[write].as_entire_binding(),
                    bufs.pair.as_entire_binding(),
                    bufs.output.as_entire_binding(),
                    self.lut.as_entire_binding(),
                ],
            );
            let pipeline = &self.pipelines[stage as usize];
            let stamps = timer.map(|t| t.compute(k));
            compute::dispatch(enc, "lightwarp.stylize.quantize", (pipeline, &group), groups, stamps);
        };
        pass(&mut enc, Stage::ToLab, 1, 0, 0);
        let blur = |enc: &mut wgpu::CommandEncoder| {
            if let Some(d) = &p.dog {
                pass(enc, Stage::Blur, 0, 0, dog_radius(d));
            }
        };
        // The DoG sees the picture after `edge_iterations` bilateral iterations.
        let (iterations, edge_at) = p.bilateral.map_or((0, 0), |b| (b.iterations, b.edge_iterations));
        let radius = p.bilateral.as_ref().map_or(0, bilateral_radius);
        for it in 0..iterations {
            if it == edge_at {
                blur(&mut enc);
            }
            pass(&mut enc, Stage::Bilateral, 0, 0, radius);
            pass(&mut enc, Stage::Bilateral, 1, 1, radius);
        }
        if edge_at >= iterations {
            blur(&mut enc);
        }
        pass(&mut enc, Stage::Combine, 0, 1, 0);
        gpu.queue.submit([enc.finish()]);
        let bytes = readback::read_buffer(gpu, &bufs.output)?;
        let img = image::RgbaImage::from_raw(w, h, bytes)
            .ok_or_else(|| Error::Gpu("quantize: short readback".into()))?;
        Ok((img, stages.into_inner()))
    }
}

/// The entry points of quantize.wgsl.
#[derive(Clone, Copy)]
enum Stage {
    ToLab,
    Bilateral,
    Blur,
    Combine,
}

impl Stage {
    const ALL: [Stage; 4] = [Stage::ToLab, Stage::Bilateral, Stage::Blur, Stage::Combine];

    fn entry(self) -> &'static str {
        match self {
            Stage::ToLab => "to_lab",
            Stage::Bilateral => "bilateral",
            Stage::Blur => "blur",
            Stage::Combine => "combine",
        }
    }
}
