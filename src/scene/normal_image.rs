//! Image inputs: a picture of normals (a normal map, an RGBN capture, a render pass) instead
//! of a mesh. The descriptor needs only normals and depth (Section 4.4), so such an image
//! becomes a G-buffer directly.
//!
//! The image is taken as seen by the camera: its normals are in view space (x right, y up
//! with `--green up`, z towards the viewer), the view is orthographic and the image height is
//! one unit. Without a depth image the surface is a constant depth and silhouettes come from
//! the mask's outline. Which pixels are surface, first found first:
//! 1. a `--mask` image (white = surface);
//! 2. the normal image's alpha, when it is not all opaque;
//! 3. the pixels whose decoded vector is no normal (zero length, or black in an encoded map);
//! 4. a flat background: the region of the corners' normal, grown from the corners, when all
//!    four corners hold the same colour and the region's outline is an object's outline
//!    (grazing normals just inside it), as in matcap-style captures;
//! 5. otherwise every pixel.

use crate::error::{Error, Result};
use crate::gbuffer::{GBuffer, DEFAULT_ALBEDO};
use crate::scene::{Camera, CameraSpec};
use crate::tiles::Rect;
use glam::{Vec2, Vec3};
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// How colour values encode normals.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum NormalEncoding {
    /// `signed` for float files with many negative values, `srgb` when the linear reading faces
    /// many pixels away from the camera and the sRGB one does not, `linear` otherwise.
    #[default]
    Auto,
    /// The values are n·0.5 + 0.5 (the usual 8- and 16-bit normal map).
    Linear,
    /// The values are n·0.5 + 0.5 after the sRGB-to-linear curve: a normal map read as a
    /// colour picture and saved to a linear float file.
    Srgb,
    /// The values are n itself, in [−1, 1] (float render passes).
    Signed,
}

/// Which way the green channel points.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum GreenAxis {
    /// `down` when the normals only make a surface that way: a true normal field has no curl
    /// (∂gx/∂y = ∂gy/∂x for the depth gradient g), and a flipped green gives it one. `up`
    /// where the field cannot tell (shapes aligned with the axes).
    #[default]
    Auto,
    /// Green is +y, up the picture (OpenGL, Blender).
    Up,
    /// Green is −y (DirectX, Unreal).
    Down,
}

/// What the user gives: the files and how to read them.
#[derive(Clone, Debug, PartialEq)]
pub struct NormalImageSpec {
    /// The normals: PNG (8 or 16 bit), WebP or EXR.
    pub normals: PathBuf,
    /// Surface mask (white = surface).
    pub mask: Option<PathBuf>,
    /// Base colour (sRGB PNG/WebP, or linear EXR).
    pub albedo: Option<PathBuf>,
    /// Linear depth in image heights, EXR (first of the channels Z, depth, Y, R, or the only one).
    pub depth: Option<PathBuf>,
    /// How values encode normals.
    pub encoding: NormalEncoding,
    /// Green channel convention.
    pub green: GreenAxis,
}

impl NormalImageSpec {
    /// Every file the spec reads (no output may replace one).
    pub fn files(&self) -> Vec<&Path> {
        let mut v = vec![self.normals.as_path()];
        v.extend([&self.mask, &self.albedo, &self.depth].into_iter().flatten().map(PathBuf::as_path));
        v
    }

    /// The picture size, read from the header only.
    pub fn size(&self) -> Result<(u32, u32)> {
        crate::files::check_regular(&self.normals)?;
        let (w, h) = image::image_dimensions(&self.normals)
            .map_err(|e| Error::input(&self.normals, format!("not a readable normal image: {e}")))?;
        // Named here, with the file: the frame's own check would only name --size.
        crate::files::check_declared_size(&self.normals, (w as u64, h as u64), 16)?;
        Ok((w, h))
    }
}

/// A decoded normal image: unit view-space normals where there is surface.
#[derive(Clone, Debug)]
pub struct NormalImage {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Unit normals packed in 32 bits, rows downwards: see [`NormalImage::normal`].
    normals: Vec<Packed>,
    /// Linear base colour per pixel.
    pub albedo: Option<Vec<Vec3>>,
    /// Depth per pixel (image heights), when given.
    pub depth: Option<Vec<f32>>,
    /// The encoding used (`Auto` resolved).
    pub encoding: NormalEncoding,
    /// The green convention used (`Auto` resolved).
    pub green: GreenAxis,
    /// Where the mask came from, for the log.
    pub mask_source: &'static str,
}

impl NormalImage {
    /// A normal image from memory: `width` x `height` view-space normals (x right, y up,
    /// z towards the viewer), rows downwards, `None` off the surface. Normals are
    /// renormalised; zero, non-finite or back-facing ones are refused.
    pub fn from_normals(width: u32, height: u32, normals: Vec<Option<Vec3>>) -> Result<NormalImage> {
        let source = Path::new("<normal image in memory>");
        if width == 0 || height == 0 || normals.len() != width as usize * height as usize {
            return Err(Error::input(
                source,
                format!("{} normals for a {width}x{height} image", normals.len()),
            ));
        }
        let normals = normals
            .into_iter()
            .enumerate()
            .map(|(i, n)| match n.map(|n| n.try_normalize().filter(|u| u.z > 0.0)) {
                Some(None) => Err(Error::input(
                    source,
                    format!("pixel {i}: a normal must be finite, non-zero and face the camera (z > 0)"),
                )),
                Some(u) => Ok(Packed::new(u)),
                None => Ok(Packed::NONE),
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(NormalImage {
            width,
            height,
            normals,
            albedo: None,
            depth: None,
            encoding: NormalEncoding::Signed,
            green: GreenAxis::Up,
            mask_source: "the normals given (None off the surface)",
        })
    }

    /// Reads and decodes the files of `spec`.
    pub fn load(spec: &NormalImageSpec) -> Result<NormalImage> {
        let path = &spec.normals;
        spec.size()?; // the declared size, checked before the pixels are decoded
        let img = crate::picture::read(path, "normal image")?;
        let (width, height) = (img.width(), img.height());
        let kind = (
            matches!(img.color(), image::ColorType::Rgb32F | image::ColorType::Rgba32F),
            img.color().has_alpha(),
        );
        let mask = spec.mask.as_deref().map(|m| read_mask(m, width, height)).transpose()?;
        let depth = spec.depth.as_deref().map(|d| read_depth(d, width, height)).transpose()?;
        let albedo = spec.albedo.as_deref().map(|a| read_albedo(a, width, height)).transpose()?;
        let named = Named { normals: path, depth: spec.depth.as_deref() };
        let how = (spec.encoding, spec.green);
        let decode = |values: &dyn Values| {
            decode_values(values, (width, height, kind), &named, how, (mask, depth, albedo))
        };
        // 8- and 16-bit files are read in their own buffer (as floats, an 8192² image takes
        // 1 GiB); floats as RGBA quadruples, without a copy where their allocation allows.
        if let Some(f) = img.as_flat_samples_u8() {
            return decode(&Samples { data: f.samples, channels: f.layout.channels.into(), max: 255.0 });
        }
        if let Some(f) = img.as_flat_samples_u16() {
            return decode(&Samples { data: f.samples, channels: f.layout.channels.into(), max: 65535.0 });
        }
        let floats = img.into_rgba32f().into_raw();
        let raw: Vec<[f32; 4]> = bytemuck::allocation::try_cast_vec(floats)
            .unwrap_or_else(|(_, v)| bytemuck::pod_collect_to_vec(&v));
        decode(&raw)
    }

    /// A normal image from colour values in memory, read as a file's pixels are (`raw`: RGBA
    /// per pixel in [0, 1] for integer pictures, as written for float ones; `is_float` and
    /// `has_alpha` as the file would say), with optional companions already decoded.
    pub fn from_pixels(
        pixels: Pixels,
        encoding: NormalEncoding,
        green: GreenAxis,
        mask: Option<Vec<bool>>,
        depth: Option<Vec<f32>>,
        albedo: Option<Vec<Vec3>>,
    ) -> Result<NormalImage> {
        let (w, h) = (pixels.width, pixels.height);
        let source = Path::new("<normal image in memory>");
        let depth_source = Path::new("<depth in memory>");
        let n = pixels.raw.len();
        let counts = [("mask", mask.as_ref().map(Vec::len)), ("depth", depth.as_ref().map(Vec::len))];
        let counts = counts.into_iter().chain([("albedo", albedo.as_ref().map(Vec::len))]);
        if w == 0 || h == 0 || n != w as usize * h as usize {
            return Err(Error::input(source, format!("{n} pixels for a {w}x{h} image")));
        }
        for (what, len) in counts {
            if let Some(len) = len.filter(|&len| len != n) {
                return Err(Error::input(source, format!("the {what} has {len} pixels, the normals {n}")));
            }
        }
        if let Some(i) = depth.as_ref().and_then(|d| d.iter().position(|v| !v.is_finite())) {
            let d = depth.as_ref().map_or(0.0, |d| d[i]);
            let at = (i as u32 % w, i as u32 / w);
            return Err(Error::input(
                depth_source,
                format!("the depth holds {d} at pixel ({}, {})", at.0, at.1),
            ));
        }
        let named = Named { normals: source, depth: depth.as_ref().map(|_| depth_source) };
        let kind = (pixels.is_float, pixels.has_alpha);
        decode_values(&pixels.raw, (w, h, kind), &named, (encoding, green), (mask, depth, albedo))
    }

    /// The unit normal at pixel `i` (rows downwards), `None` off the surface; within 1e-4
    /// rad of the decoded one (normals are kept in 32 bits a pixel, octahedral).
    pub fn normal(&self, i: usize) -> Option<Vec3> {
        self.normals[i].get()
    }

    /// The normals, pixel by pixel as [`NormalImage::normal`] gives them.
    pub fn normals(&self) -> impl ExactSizeIterator<Item = Option<Vec3>> + '_ {
        self.normals.iter().map(|n| n.get())
    }

    /// The orthographic front camera of the image at `scale` times its size.
    pub fn camera(&self, scale: u32) -> Result<Camera> {
        let spec = CameraSpec {
            ortho: Some(Some(1.0)),
            look_at: Some((Vec3::new(0.0, 0.0, 2.0), Vec3::ZERO, Vec3::Y)),
            ..Default::default()
        };
        let corners = [Vec3::new(-1.0, -1.0, -1.0), Vec3::ONE];
        spec.frame(&corners, self.width * scale, self.height * scale)
    }

    /// The G-buffer at `scale` times the image size: normals (renormalised), depth, albedo
    /// and coverage interpolated bilinearly over the surface pixels only, so supersampling
    /// smooths the outline instead of blurring the background into it.
    pub fn gbuffer(&self, scale: u32) -> GBuffer {
        self.gbuffer_window(scale, Rect::whole(self.width * scale, self.height * scale))
    }

    /// The `window` of [`NormalImage::gbuffer`]'s frame, pixel for pixel the same.
    pub fn gbuffer_window(&self, scale: u32, window: Rect) -> GBuffer {
        let h = self.height * scale;
        let mut gb = GBuffer::new(window.w, window.h, (0.0, 1.0 / h as f32));
        gb.texels.par_iter_mut().zip(&mut gb.albedo).enumerate().for_each(|(i, (t, a))| {
            let (col, row) = (window.x + i as u32 % window.w, window.y + i as u32 / window.w);
            let (x, y) = (col as f32, row as f32);
            // Source pixel coordinates of this pixel's centre.
            let s = Vec2::new((x + 0.5) / scale as f32 - 0.5, (y + 0.5) / scale as f32 - 0.5);
            if let Some((n, d, c)) = self.sample(s) {
                *t = [n.x, n.y, n.z, d];
                *a = [c.x, c.y, c.z, 1.0];
            }
        });
        gb
    }

    /// Bilinear sample at source coordinates `s` (pixel centres at integers): normal, depth
    /// and albedo, or `None` where less than half the footprint is surface.
    fn sample(&self, s: Vec2) -> Option<(Vec3, f32, Vec3)> {
        let (x0, y0) = (s.x.floor(), s.y.floor());
        let (fx, fy) = (s.x - x0, s.y - y0);
        let (mut cover, mut n, mut d, mut c) = (0.0, Vec3::ZERO, 0.0, Vec3::ZERO);
        for (dx, dy, wgt) in [
            (0, 0, (1.0 - fx) * (1.0 - fy)),
            (1, 0, fx * (1.0 - fy)),
            (0, 1, (1.0 - fx) * fy),
            (1, 1, fx * fy),
        ] {
            let px = (x0 as i64 + dx).clamp(0, self.width as i64 - 1) as usize;
            let py = (y0 as i64 + dy).clamp(0, self.height as i64 - 1) as usize;
            let i = py * self.width as usize + px;
            if let Some(ni) = self.normals[i].get() {
                cover += wgt;
                n += ni * wgt;
                d += self.depth.as_ref().map_or(1.0, |v| v[i]) * wgt;
                c += self.albedo.as_ref().map_or(Vec3::from(DEFAULT_ALBEDO), |v| v[i]) * wgt;
            }
        }
        (cover >= 0.5).then(|| Some((n.try_normalize()?, d / cover, c / cover))).flatten()
    }
}

/// A normal image's colour values before decoding, as a file or an array holds them.
#[derive(Clone, Debug)]
pub struct Pixels {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// RGBA per pixel, rows downwards: in [0, 1] for integer pictures (value / maximum).
    pub raw: Vec<[f32; 4]>,
    /// Whether the values are floats (signed normals are only guessed for floats).
    pub is_float: bool,
    /// Whether the fourth value is an alpha channel (one of the mask's sources).
    pub has_alpha: bool,
}

/// What errors name: the normals' source and the depth's.
struct Named<'a> {
    normals: &'a Path,
    depth: Option<&'a Path>,
}

/// A normal image's colour values, pixel by pixel: RGBA, in [0, 1] for integer pictures
/// (grey is its own red, green and blue; opaque without alpha), as a file's pixels are read.
trait Values: Sync {
    /// How many pixels.
    fn count(&self) -> usize;
    /// The values of pixel `i`.
    fn at(&self, i: usize) -> [f32; 4];
}

impl Values for Vec<[f32; 4]> {
    fn count(&self) -> usize {
        self.len()
    }

    fn at(&self, i: usize) -> [f32; 4] {
        self[i]
    }
}

/// An integer picture's samples in its own buffer, `channels` a pixel (grey, grey and alpha,
/// RGB or RGBA), read as the `image` crate converts them to floats (value / maximum).
struct Samples<'a, T> {
    data: &'a [T],
    channels: usize,
    max: f32,
}

impl<T: Copy + Sync + Into<f32>> Values for Samples<'_, T> {
    fn count(&self) -> usize {
        self.data.len() / self.channels
    }

    fn at(&self, i: usize) -> [f32; 4] {
        let p = &self.data[i * self.channels..(i + 1) * self.channels];
        let v = |k: usize| (p[k].into() / self.max).clamp(0.0, 1.0);
        match self.channels {
            1 => [v(0), v(0), v(0), 1.0],
            2 => [v(0), v(0), v(0), v(1)],
            3 => [v(0), v(1), v(2), 1.0],
            _ => [v(0), v(1), v(2), v(3)],
        }
    }
}

/// A normal image's mask, depth and albedo, each when given.
type Companions = (Option<Vec<bool>>, Option<Vec<f32>>, Option<Vec<Vec3>>);

/// Decodes the values of a `w`x`h` picture (`kind`: whether they are floats, whether the
/// fourth is alpha; encoding and green guessed when `Auto`), finds the mask when none is
/// given and keeps the surface: inside the mask, with positive depth when depth is given.
fn decode_values(
    raw: &dyn Values,
    (width, height, (is_float, has_alpha)): (u32, u32, (bool, bool)),
    named: &Named,
    (encoding, green): (NormalEncoding, GreenAxis),
    (mask, depth, albedo): Companions,
) -> Result<NormalImage> {
    let n = raw.count();
    if (0..n).into_par_iter().any(|i| !raw.at(i).iter().all(|v| v.is_finite())) {
        return Err(Error::input(named.normals, "the normal image holds NaN or infinite values"));
    }
    let encoding = match encoding {
        NormalEncoding::Auto => guess_encoding(raw, is_float),
        e => e,
    };
    // Each pixel decoded where it is read, not into an image of its own (805 MB at 8192²).
    let decoded = |i: usize| {
        let p = raw.at(i);
        decode(Vec3::new(p[0], p[1], p[2]), encoding)
    };
    let (mask, mask_source) = match mask {
        Some(m) => (m, "the mask image"),
        None => auto_mask(raw, &decoded, has_alpha, width, height),
    };
    let green = match green {
        GreenAxis::Auto => guess_green(&decoded, &mask, width as usize),
        g => g,
    };
    let flip = if green == GreenAxis::Down { Vec3::new(1.0, -1.0, 1.0) } else { Vec3::ONE };
    let normals = (0..n)
        .into_par_iter()
        .map(|i| {
            let on = mask[i] && depth.as_ref().is_none_or(|d| d[i] > 0.0);
            // Renormalise: 8-bit and lossy encodings leave vectors a little off unit length.
            Packed::new(on.then(|| (decoded(i) * flip).try_normalize()).flatten())
        })
        .collect::<Vec<_>>();
    if normals.iter().all(|n| *n == Packed::NONE) {
        if let (Some(d), true) = (named.depth, mask.iter().any(|&m| m)) {
            let why = format!(
                "no depth is positive inside the mask (from {mask_source}); depth 0 or less is background"
            );
            return Err(Error::input(d, why));
        }
        return Err(Error::input(named.normals, format!("no pixel is surface (mask from {mask_source})")));
    }
    Ok(NormalImage { width, height, normals, albedo, depth, encoding, green, mask_source })
}

/// A unit normal (or none) in 32 bits: its octahedral coordinates (the unit sphere unfolded
/// onto the square [−1, 1]²), 16 bits each. An 8192² image's normals take 268 MB, not the
/// 1.07 GB of `Option<Vec3>`. Rounding to the coordinates' step, 2/65534, moves a normal by
/// under 1e-4 rad (0.006°: tested), about a 16-bit file's own step; 65535, never a
/// coordinate, marks no normal.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Packed(u32);

impl Packed {
    const NONE: Packed = Packed(u32::MAX);
    const STEPS: f32 = 65534.0;

    fn new(n: Option<Vec3>) -> Packed {
        let Some(n) = n else { return Packed::NONE };
        let p = n.truncate() / (n.x.abs() + n.y.abs() + n.z.abs());
        // The lower half folds over the square's corners.
        let p = if n.z < 0.0 { (Vec2::ONE - Vec2::new(p.y.abs(), p.x.abs())) * p.signum() } else { p };
        let q = ((p * 0.5 + 0.5).clamp(Vec2::ZERO, Vec2::ONE) * Packed::STEPS).round();
        Packed(q.x as u32 | (q.y as u32) << 16)
    }

    fn get(self) -> Option<Vec3> {
        if self == Packed::NONE {
            return None;
        }
        let q = Vec2::new((self.0 & 0xFFFF) as f32, (self.0 >> 16) as f32);
        let p = q / Packed::STEPS * 2.0 - 1.0;
        let z = 1.0 - p.x.abs() - p.y.abs();
        let t = (-z).max(0.0);
        let xy = p - t * p.signum();
        Some(Vec3::new(xy.x, xy.y, z).normalize())
    }
}

fn decode(v: Vec3, encoding: NormalEncoding) -> Vec3 {
    match encoding {
        NormalEncoding::Signed => v,
        NormalEncoding::Srgb => v.map(crate::color::linear_to_srgb) * 2.0 - 1.0,
        NormalEncoding::Linear | NormalEncoding::Auto => v * 2.0 - 1.0,
    }
}

/// `Auto` made concrete (see [`NormalEncoding::Auto`]): a view-space normal faces the camera,
/// so a reading that turns many pixels away is the wrong one.
fn guess_encoding(raw: &dyn Values, is_float: bool) -> NormalEncoding {
    let pixels = || (0..raw.count()).into_par_iter().map(|i| raw.at(i));
    // Lossy float codecs (DWAB) leave tiny negatives in encoded maps; signed data has many.
    let negative = pixels().filter(|p| p[..3].iter().any(|&v| v < -0.01)).count();
    if is_float && negative * 100 > raw.count() {
        return NormalEncoding::Signed;
    }
    let away = |e: NormalEncoding| {
        let n = pixels().filter(|p| {
            let n = decode(Vec3::new(p[0], p[1], p[2]), e);
            n.length() > 0.5 && n.z < -0.1 * n.length()
        });
        n.count() as f32 / raw.count() as f32
    };
    let linear_away = away(NormalEncoding::Linear);
    if linear_away > 0.02 && away(NormalEncoding::Srgb) < 0.002 {
        log::warn!(
            "the normals read as sRGB-encoded (a linear reading faces {:.0}% of pixels away); \
             pass --normal-encoding to choose",
            linear_away * 100.0
        );
        NormalEncoding::Srgb
    } else {
        NormalEncoding::Linear
    }
}

/// `GreenAxis::Auto` made concrete: compares the curl of the depth gradient read with green
/// up against green down. The gradient is box-filtered first (radius [`CURL_BLUR`]) so that
/// pixel noise of lossy maps, which adds to both readings alike, does not drown the shape.
/// Bands of [`CURL_BAND`] rows at a time: an 8192² image's gradients would take 1.6 GB whole.
fn guess_green(normals: &(impl Fn(usize) -> Vec3 + Sync), mask: &[bool], w: usize) -> GreenAxis {
    let h = mask.len() / w;
    let (up, down) = (0..h)
        .step_by(CURL_BAND)
        .map(|y| curl_sums(normals, mask, (w, h), y..(y + CURL_BAND).min(h)))
        .fold((0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1));
    if down < CURL_RATIO * up {
        log::warn!(
            "the green channel points down (DirectX convention): pass --green up to read it the other way"
        );
        GreenAxis::Down
    } else {
        GreenAxis::Up
    }
}

/// The squared curl of the blurred gradient read green up and green down, summed over the
/// pixels of `rows` that are surface with their four neighbours, away from the edges.
fn curl_sums(
    normals: &(impl Fn(usize) -> Vec3 + Sync),
    mask: &[bool],
    (w, h): (usize, usize),
    rows: std::ops::Range<usize>,
) -> (f64, f64) {
    let r = CURL_BLUR;
    // The curl reads blurred rows one beyond the band, whose column blur reads r beyond.
    let (lo, hi) = (rows.start.saturating_sub(r + 1), (rows.end + r + 1).min(h));
    let g: Vec<Vec2> = (lo * w..hi * w)
        .into_par_iter()
        .map(|i| match mask[i] {
            true => {
                let n = normals(i);
                -n.truncate() / n.z.max(0.2)
            }
            false => Vec2::ZERO,
        })
        .collect();
    let g = box_blur_rows(&g, w);
    // Down the columns, clamped at the image's edges (not the band's).
    let first = rows.start.saturating_sub(1);
    let blurred: Vec<Vec2> = (first * w..(rows.end + 1).min(h) * w)
        .into_par_iter()
        .map(|i| {
            let (x, y) = ((i % w) as isize, (i / w) as isize);
            let taps = (-(r as isize)..=r as isize).map(|d| (y + d).clamp(0, h as isize - 1) as usize - lo);
            taps.map(|row| g[row * w + x as usize]).sum::<Vec2>() / (2 * r + 1) as f32
        })
        .collect();
    let g = |i: usize| blurred[i - first * w];
    let inside = |i: usize| {
        let (x, y) = (i % w, i / w);
        x > r && y > r && x + r + 1 < w && y + r + 1 < h && mask[i]
    };
    (rows.start * w..rows.end * w)
        .into_par_iter()
        .filter(|&i| inside(i) && [i - 1, i + 1, i - w, i + w].iter().all(|&j| mask[j]))
        .map(|i| {
            // View y points up the picture, against the rows.
            let dgx_dy = (g(i - w).x - g(i + w).x) * 0.5;
            let dgy_dx = (g(i + 1).y - g(i - 1).y) * 0.5;
            (((dgx_dy - dgy_dx) as f64).powi(2), ((dgx_dy + dgy_dx) as f64).powi(2))
        })
        .reduce(|| (0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1))
}

/// Radius in pixels of the box filter before the curl test.
const CURL_BLUR: usize = 2;
/// Rows of the curl test at a time.
const CURL_BAND: usize = 256;
/// How much smaller the green-down curl must be to choose it.
const CURL_RATIO: f64 = 0.5;

/// A box filter of radius [`CURL_BLUR`] along the rows of `v`, `w` wide.
fn box_blur_rows(v: &[Vec2], w: usize) -> Vec<Vec2> {
    let r = CURL_BLUR as isize;
    (0..v.len())
        .into_par_iter()
        .map(|i| {
            let x = (i % w) as isize;
            let sum: Vec2 = (-r..=r)
                .map(|d| (x + d).clamp(0, w as isize - 1) - x)
                .map(|d| v[(i as isize + d) as usize])
                .sum();
            sum / (2 * r + 1) as f32
        })
        .collect()
}

/// The mask when no mask image is given (the module's list, steps 2 to 5).
fn auto_mask(
    raw: &dyn Values,
    decoded: &(impl Fn(usize) -> Vec3 + Sync),
    has_alpha: bool,
    w: u32,
    h: u32,
) -> (Vec<bool>, &'static str) {
    let n = raw.count();
    if has_alpha && (0..n).into_par_iter().any(|i| raw.at(i)[3] < 0.5) {
        return ((0..n).into_par_iter().map(|i| raw.at(i)[3] >= 0.5).collect(), "the alpha channel");
    }
    // A unit normal's encoding is never black, nor the zero vector.
    let is_normal = |i: usize| (0.5..=1.5).contains(&decoded(i).length());
    if (0..n).into_par_iter().any(|i| !is_normal(i)) {
        return ((0..n).into_par_iter().map(is_normal).collect(), "the pixels without a normal");
    }
    if let Some(bg) = flat_background(raw, decoded, w, h) {
        return (bg.iter().map(|b| !b).collect(), "the flat background around the corners");
    }
    (vec![true; n], "nothing: every pixel is surface")
}

/// The region of the corners' normal, grown from the corners (4-connected) while normals
/// stay within [`BACKGROUND_ANGLE`] of it, when all four corners hold the same colour and
/// the region's outline is an object's outline: the normals just inside it graze the view
/// (a quarter of them with nz below 0.5). A flat plate with bumps, whose flat part also holds one colour,
/// meets its bumps at gentle slopes and keeps its flat part as surface.
fn flat_background(
    raw: &dyn Values,
    decoded: &(impl Fn(usize) -> Vec3 + Sync),
    w: u32,
    h: u32,
) -> Option<Vec<bool>> {
    let (w, h) = (w as usize, h as usize);
    let corners = [0, w - 1, (h - 1) * w, h * w - 1];
    // The same colour within about one 8-bit step, not merely a similar normal.
    let key = raw.at(0);
    if !corners.iter().all(|&i| (0..3).all(|c| (raw.at(i)[c] - key[c]).abs() < 1e-3)) {
        return None;
    }
    let flat = decoded(0).try_normalize()?;
    let cos_max = BACKGROUND_ANGLE.to_radians().cos();
    // Lossy codecs ring next to the outline, so growth allows a little deviation.
    let same = |j: usize| decoded(j).normalize_or_zero().dot(flat) >= cos_max;
    let neighbours = |i: usize| {
        let (x, y) = (i % w, i / w);
        [
            (x > 0).then(|| i - 1),
            (x + 1 < w).then(|| i + 1),
            (y > 0).then(|| i - w),
            (y + 1 < h).then(|| i + w),
        ]
        .into_iter()
        .flatten()
    };
    let mut bg = vec![false; raw.count()];
    let mut stack: Vec<usize> = corners.to_vec();
    corners.iter().for_each(|&i| bg[i] = true);
    while let Some(i) = stack.pop() {
        for j in neighbours(i) {
            if !bg[j] && same(j) {
                bg[j] = true;
                stack.push(j);
            }
        }
    }
    // Ringing lossy codecs leave next to a sharp outline: a few pixels more, more loosely.
    let loose = LOOSE_BACKGROUND_ANGLE.to_radians().cos();
    for _ in 0..3 {
        let grow: Vec<usize> = (0..raw.count())
            .filter(|&i| !bg[i] && neighbours(i).any(|j| bg[j]))
            .filter(|&i| decoded(i).normalize_or_zero().dot(flat) >= loose)
            .collect();
        grow.iter().for_each(|&i| bg[i] = true);
    }
    let mut rim: Vec<f32> = (0..raw.count())
        .filter(|&i| !bg[i] && neighbours(i).any(|j| bg[j]))
        .map(|i| decoded(i).normalize_or_zero().dot(flat))
        .collect();
    if rim.is_empty() {
        return None;
    }
    // Anti-aliased outline pixels blend both sides, so a quarter of grazing ones suffices.
    rim.sort_by(f32::total_cmp);
    (rim[rim.len() / 4] < 0.5).then_some(bg)
}

/// How far (degrees) a background normal may stray from the corners' normal.
const BACKGROUND_ANGLE: f32 = 3.0;
/// The same, for the three pixels next to the region found with [`BACKGROUND_ANGLE`].
const LOOSE_BACKGROUND_ANGLE: f32 = 20.0;

fn check_size(path: &Path, what: &str, got: (u32, u32), want: (u32, u32)) -> Result<()> {
    if got != want {
        return Err(Error::input(
            path,
            format!("the {what} is {}x{}, the normal image {}x{}", got.0, got.1, want.0, want.1),
        ));
    }
    Ok(())
}

fn read_mask(path: &Path, w: u32, h: u32) -> Result<Vec<bool>> {
    let img = crate::picture::read(path, "mask image")?;
    check_size(path, "mask", (img.width(), img.height()), (w, h))?;
    // White and opaque is surface.
    Ok(img.to_luma_alpha32f().pixels().map(|p| p.0[0] * p.0[1] >= 0.5).collect())
}

fn read_albedo(path: &Path, w: u32, h: u32) -> Result<Vec<Vec3>> {
    let img = crate::picture::read(path, "albedo image")?;
    check_size(path, "albedo", (img.width(), img.height()), (w, h))?;
    let float = matches!(img.color(), image::ColorType::Rgb32F | image::ColorType::Rgba32F);
    Ok(albedo_from(img.to_rgb32f().pixels().map(|p| p.0), float))
}

/// Base colours from RGB values in [0, 1], clamped: integer pictures are sRGB, so they are
/// made linear unless `linear` (float files are linear already).
pub fn albedo_from(rgb: impl Iterator<Item = [f32; 3]>, linear: bool) -> Vec<Vec3> {
    rgb.map(|p| {
        let c = Vec3::from(p).clamp(Vec3::ZERO, Vec3::ONE);
        if linear {
            c
        } else {
            c.map(crate::color::srgb_to_linear)
        }
    })
    .collect()
}

fn read_depth(path: &Path, w: u32, h: u32) -> Result<Vec<f32>> {
    let bad = |msg: String| Error::input(path, msg);
    let is_exr = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("exr"));
    if !is_exr {
        return Err(bad("the depth image must be an OpenEXR (.exr) file of linear depth".into()));
    }
    crate::files::check_exr(path)?;
    let image = exr::prelude::read_first_flat_layer_from_file(path)
        .map_err(|e| bad(format!("not a readable OpenEXR depth image: {e}")))?;
    let layer = image.layer_data;
    check_size(path, "depth image", (layer.size.0 as u32, layer.size.1 as u32), (w, h))?;
    let list = &layer.channel_data.list;
    let pick = ["Z", "depth", "Y", "R"]
        .iter()
        .find_map(|name| list.iter().find(|c| c.name.to_string().eq_ignore_ascii_case(name)))
        .or(list.first())
        .ok_or_else(|| bad("the depth image has no channels".into()))?;
    let depth: Vec<f32> = pick.sample_data.values_as_f32().collect();
    match depth.iter().position(|d| !d.is_finite()) {
        Some(i) => Err(bad(format!(
            "the depth image holds {} at pixel ({}, {})",
            depth[i],
            i as u32 % w,
            i as u32 / w
        ))),
        None => Ok(depth),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn packed_normals_are_within_1e_4_rad_of_the_normal() {
        let mut worst = 0.0f32;
        let axes = [Vec3::X, Vec3::Y, Vec3::Z, -Vec3::X, -Vec3::Y, -Vec3::Z];
        // A spiral over the whole sphere, and the axes, where the folding meets itself.
        let spiral = (0..200_000).map(|k| {
            let z = 1.0 - 2.0 * (k as f32 + 0.5) / 200_000.0;
            let phi = k as f32 * 2.399_963;
            let r = (1.0 - z * z).sqrt();
            Vec3::new(r * phi.cos(), r * phi.sin(), z)
        });
        for n in spiral.chain(axes) {
            let got = Packed::new(Some(n)).get().expect("a normal");
            assert!((got.length() - 1.0).abs() < 1e-6, "{n} → {got}");
            // The chord, not acos of the dot: at these angles f32's acos is off by 3e-4.
            worst = worst.max((got - n).length());
        }
        assert!(worst < 1e-4, "worst angle {worst} rad");
        assert_eq!(Packed::new(None).get(), None);
    }
}
