//! Equirectangular HDR environments: loading (.hdr, .exr including DWAB), built-in
//! procedural ones, and light pre-sampling by median cut (Debevec 2005).
//!
//! Direction convention (environment frame, y up): longitude φ = atan2(x, −z), so the
//! centre column of the map (u = 0.5) is the −z direction, the one a camera at azimuth 0
//! looks along; latitude θ = acos(y), row 0 is the zenith.

pub use crate::color::luminance;
use crate::error::{Error, Result};
use glam::{DVec3, Vec3};
use std::f32::consts::PI;
use std::path::Path;

/// Linear RGB radiance on an equirectangular grid, row 0 at the zenith.
#[derive(Clone, Debug)]
pub struct Environment {
    /// Width in texels (longitude).
    pub width: u32,
    /// Height in texels (latitude).
    pub height: u32,
    /// Radiance per texel, row-major.
    pub texels: Vec<Vec3>,
}

/// A directional light from pre-sampling: the power of its region of the map.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Light {
    /// Unit direction towards the light (environment frame).
    pub dir: Vec3,
    /// ∫ L dω over the light's region, RGB.
    pub power: Vec3,
}

/// Largest radiance kept: the GPU copy of the map is half float.
pub const MAX_RADIANCE: f32 = 65000.0;

/// Direction of the centre of texel (x, y).
pub fn texel_dir(x: f32, y: f32, width: u32, height: u32) -> Vec3 {
    let phi = ((x + 0.5) / width as f32 - 0.5) * 2.0 * PI;
    let theta = (y + 0.5) / height as f32 * PI;
    Vec3::new(theta.sin() * phi.sin(), theta.cos(), -theta.sin() * phi.cos())
}

/// Map coordinates in [0, 1]² of a unit direction.
pub fn dir_uv(d: Vec3) -> (f32, f32) {
    (0.5 + d.x.atan2(-d.z) / (2.0 * PI), d.y.clamp(-1.0, 1.0).acos() / PI)
}

impl Environment {
    /// Loads `.hdr` (Radiance RGBE) or `.exr` (any compression the `exr` crate reads, DWAB
    /// included). Returns the map and how many texels were negative, NaN or infinite and
    /// had to be clamped.
    pub fn load(path: &Path) -> Result<(Environment, usize)> {
        let ext = path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
        let env = match ext.as_str() {
            "hdr" => Self::load_hdr(path)?,
            "exr" => Self::load_exr(path)?,
            other => {
                return Err(Error::input(
                    path,
                    format!("unsupported environment format '.{other}' (expected .hdr or .exr)"),
                ))
            }
        };
        if env.width < 2 || env.height < 2 {
            return Err(Error::input(
                path,
                format!("the environment is too small ({}x{})", env.width, env.height),
            ));
        }
        Ok(env.sanitized())
    }

    fn load_hdr(path: &Path) -> Result<Environment> {
        let file = crate::files::open(path)?;
        let decoder = image::codecs::hdr::HdrDecoder::new(std::io::BufReader::new(file))
            .map_err(|e| Error::input(path, format!("not a Radiance HDR file: {e}")))?;
        let (w, h) = image::ImageDecoder::dimensions(&decoder);
        // RGB f32 as decoded, and the texels made from it.
        crate::files::check_declared_size(path, (w as u64, h as u64), 24)?;
        let img = image::DynamicImage::from_decoder(decoder)
            .map_err(|e| Error::input(path, format!("corrupt Radiance HDR file: {e}")))?
            .to_rgb32f();
        let (width, height) = img.dimensions();
        let texels = img.pixels().map(|p| Vec3::from(p.0)).collect();
        Ok(Environment { width, height, texels })
    }

    fn load_exr(path: &Path) -> Result<Environment> {
        crate::files::check_exr(path)?;
        let image = exr::prelude::read_first_rgba_layer_from_file(
            path,
            |size, _| (size.0, vec![Vec3::ZERO; size.0 * size.1]),
            |(w, px): &mut (usize, Vec<Vec3>), pos, (r, g, b, _a): (f32, f32, f32, f32)| {
                px[pos.1 * *w + pos.0] = Vec3::new(r, g, b);
            },
        )
        .map_err(|e| Error::input(path, format!("not a readable OpenEXR RGB image: {e}")))?;
        let size = image.layer_data.size;
        Ok(Environment {
            width: size.0 as u32,
            height: size.1 as u32,
            texels: image.layer_data.channel_data.pixels.1,
        })
    }

    /// Clamps negative, NaN and infinite texels into [0, MAX_RADIANCE]; returns the count.
    fn sanitized(mut self) -> (Environment, usize) {
        let mut bad = 0;
        for t in &mut self.texels {
            if !t.is_finite() || t.min_element() < 0.0 || t.max_element() > MAX_RADIANCE {
                bad += (!t.is_finite() || t.min_element() < 0.0) as usize;
                *t = Vec3::from(
                    t.to_array().map(|v| if v.is_nan() { 0.0 } else { v.clamp(0.0, MAX_RADIANCE) }),
                );
            }
        }
        (self, bad)
    }

    /// A map made by a function of direction, `width` x `height` texels.
    pub fn from_fn(width: u32, height: u32, f: impl Fn(Vec3) -> Vec3) -> Environment {
        let texels = (0..width * height)
            .map(|i| f(texel_dir((i % width) as f32, (i / width) as f32, width, height)))
            .collect();
        Environment { width, height, texels }
    }

    /// The built-in studio: a dim grey cyclorama with a warm key light (upper left, front), a
    /// cool fill (right) and a rim light (behind, above).
    pub fn studio() -> Environment {
        let lights = [
            (Vec3::new(-0.6, 0.6, 0.55), 18f32.to_radians(), Vec3::new(6.0, 5.4, 4.6)),
            (Vec3::new(0.8, 0.15, 0.5), 25f32.to_radians(), Vec3::new(0.8, 0.95, 1.2)),
            (Vec3::new(0.1, 0.7, -0.7), 12f32.to_radians(), Vec3::new(6.0, 6.0, 6.0)),
        ];
        Environment::from_fn(512, 256, |d| {
            let base = Vec3::splat(0.03 + 0.05 * d.y.max(0.0));
            lights.iter().fold(base, |c, &(dir, radius, colour)| {
                let angle = d.dot(dir.normalize()).clamp(-1.0, 1.0).acos();
                // Soft-edged disc: full inside, smooth falloff over a fifth of its radius.
                c + colour * crate::math::smoothstep(radius * 1.2, radius * 0.8, angle)
            })
        })
    }

    /// The built-in sky: blue zenith, bright horizon, brown ground, and a sun.
    pub fn sky() -> Environment {
        let sun = Vec3::new(0.45, 0.6, 0.66).normalize();
        Environment::from_fn(512, 256, |d| {
            let sky =
                Vec3::new(0.12, 0.22, 0.5).lerp(Vec3::new(0.5, 0.53, 0.56), (1.0 - d.y.max(0.0)).powi(4));
            let ground = Vec3::new(0.12, 0.1, 0.08) * (0.5 + 0.5 * (1.0 + d.y).max(0.0));
            let base = if d.y >= 0.0 { sky } else { ground };
            let angle = d.dot(sun).clamp(-1.0, 1.0).acos();
            base + Vec3::new(1.0, 0.92, 0.8) * 250.0 * crate::math::smoothstep(0.05, 0.035, angle)
        })
    }

    /// A uniform white sky of radiance 1 everywhere: shading under it is the diffuse
    /// albedo times what reaches the surface (ambient occlusion alone), and a closed convex
    /// white object in it has the sky's radiance (the white furnace).
    pub fn uniform() -> Environment {
        Environment::from_fn(64, 32, |_| Vec3::ONE)
    }

    /// The radiance of a map whose texels are all equal (a uniform sky), which the shading
    /// integrates exactly instead of through lights.
    pub fn constant(&self) -> Option<Vec3> {
        let first = *self.texels.first()?;
        self.texels.iter().all(|t| *t == first).then_some(first)
    }

    /// Multiplies every texel by 2^ev.
    pub fn expose(&mut self, ev: f32) {
        let k = 2f32.powf(ev);
        self.texels.iter_mut().for_each(|t| *t *= k);
    }

    /// Solid angle of a texel in row `y`.
    fn texel_solid_angle(&self, y: u32) -> f64 {
        let h = self.height as f64;
        let (t0, t1) = (std::f64::consts::PI * y as f64 / h, std::f64::consts::PI * (y + 1) as f64 / h);
        2.0 * std::f64::consts::PI / self.width as f64 * (t0.cos() - t1.cos())
    }

    /// ∫ L dω over the sphere, RGB (double precision).
    pub fn integral(&self) -> DVec3 {
        (0..self.height)
            .map(|y| {
                let row: DVec3 = (0..self.width).map(|x| self.texel(x, y).as_dvec3()).sum();
                row * self.texel_solid_angle(y)
            })
            .sum()
    }

    /// The radiance towards unit direction `d` (environment frame), bilinear between texel
    /// centres, wrapping in longitude: what the GPU's sampler returns, on the host (the
    /// path tracer's escaping rays).
    pub fn lookup(&self, d: Vec3) -> Vec3 {
        let (u, v) = dir_uv(d);
        let x = u * self.width as f32 - 0.5;
        let y = (v * self.height as f32 - 0.5).clamp(0.0, (self.height - 1) as f32);
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let wrap = |x: f32| (x as i64).rem_euclid(self.width as i64) as u32;
        let (xa, xb) = (wrap(x0), wrap(x0 + 1.0));
        let (ya, yb) = (y0 as u32, (y0 as u32 + 1).min(self.height - 1));
        let row = |y| self.texel(xa, y).lerp(self.texel(xb, y), fx);
        row(ya).lerp(row(yb), fy)
    }

    fn texel(&self, x: u32, y: u32) -> Vec3 {
        self.texels[(y * self.width + x) as usize]
    }

    /// `count` directional lights by median cut: the map is split, largest region first, into
    /// rectangles of equal luminous power, along the side that is longer on the sphere; each
    /// light sits at its region's luminance-weighted centroid and carries the region's whole
    /// power, so the lights' total is the map's integral. Deterministic.
    pub fn median_cut(&self, count: usize) -> Vec<Light> {
        let sat = Sat::new(self);
        let mut regions = vec![Region { x0: 0, y0: 0, x1: self.width, y1: self.height }];
        while regions.len() < count.max(1) {
            // Split the region of largest power that can still be split.
            let pick = regions
                .iter()
                .enumerate()
                .filter(|(_, r)| r.x1 - r.x0 > 1 || r.y1 - r.y0 > 1)
                .max_by(|a, b| sat.energy(a.1).total_cmp(&sat.energy(b.1)).then(b.0.cmp(&a.0)));
            let Some((k, _)) = pick else { break };
            let r = regions.swap_remove(k);
            let (a, b) = sat.split(&r, self);
            regions.push(a);
            regions.push(b);
        }
        regions.sort_by_key(|r| (r.y0, r.x0));
        regions.iter().map(|r| self.region_light(r)).collect()
    }

    fn region_light(&self, r: &Region) -> Light {
        let (mut power, mut centroid) = (DVec3::ZERO, DVec3::ZERO);
        for y in r.y0..r.y1 {
            let dw = self.texel_solid_angle(y);
            for x in r.x0..r.x1 {
                let l = self.texel(x, y);
                power += l.as_dvec3() * dw;
                centroid += texel_dir(x as f32, y as f32, self.width, self.height).as_dvec3()
                    * (luminance(l) as f64 * dw);
            }
        }
        let centre = || {
            texel_dir(
                (r.x0 + r.x1) as f32 * 0.5 - 0.5,
                (r.y0 + r.y1) as f32 * 0.5 - 0.5,
                self.width,
                self.height,
            )
        };
        let dir = centroid.try_normalize().map(|d| d.as_vec3()).unwrap_or_else(centre);
        Light { dir, power: power.as_vec3() }
    }
}

#[derive(Clone, Copy, Debug)]
struct Region {
    x0: u32,
    y0: u32,
    x1: u32,
    y1: u32,
}

/// Summed-area table of luminous power (luminance × solid angle), double precision.
struct Sat {
    w: usize,
    table: Vec<f64>,
}

impl Sat {
    fn new(env: &Environment) -> Sat {
        let (w, h) = (env.width as usize, env.height as usize);
        let mut table = vec![0.0f64; (w + 1) * (h + 1)];
        for y in 0..h {
            let dw = env.texel_solid_angle(y as u32);
            let mut row = 0.0;
            for x in 0..w {
                row += luminance(env.texels[y * w + x]) as f64 * dw;
                table[(y + 1) * (w + 1) + x + 1] = table[y * (w + 1) + x + 1] + row;
            }
        }
        Sat { w: w + 1, table }
    }

    fn at(&self, x: u32, y: u32) -> f64 {
        self.table[y as usize * self.w + x as usize]
    }

    fn sum(&self, x0: u32, y0: u32, x1: u32, y1: u32) -> f64 {
        self.at(x1, y1) - self.at(x0, y1) - self.at(x1, y0) + self.at(x0, y0)
    }

    fn energy(&self, r: &Region) -> f64 {
        self.sum(r.x0, r.y0, r.x1, r.y1)
    }

    /// Halves the region's power along its longer side on the sphere.
    fn split(&self, r: &Region, env: &Environment) -> (Region, Region) {
        let mid_theta = PI * (r.y0 + r.y1) as f32 * 0.5 / env.height as f32;
        let width = (r.x1 - r.x0) as f32 / env.width as f32 * 2.0 * PI * mid_theta.sin();
        let height = (r.y1 - r.y0) as f32 / env.height as f32 * PI;
        let along_x = (width >= height && r.x1 - r.x0 > 1) || r.y1 - r.y0 <= 1;
        let half = self.energy(r) * 0.5;
        if along_x {
            let cut = (r.x0 + 1..r.x1).find(|&x| self.sum(r.x0, r.y0, x, r.y1) >= half).unwrap_or(r.x1 - 1);
            (Region { x1: cut, ..*r }, Region { x0: cut, ..*r })
        } else {
            let cut = (r.y0 + 1..r.y1).find(|&y| self.sum(r.x0, r.y0, r.x1, y) >= half).unwrap_or(r.y1 - 1);
            (Region { y1: cut, ..*r }, Region { y0: cut, ..*r })
        }
    }
}
