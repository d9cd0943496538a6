//! Materials and the Ashikhmin–Shirley BRDF (2000): a diffuse lobe that conserves energy
//! against the specular one, and an anisotropic glossy lobe with exponents nu (along the
//! tangent t) and nv (along the bitangent b). `shaders/shading.wgsl` mirrors `ashikhmin`.

use crate::error::{Error, Result};
use glam::Vec3;
use std::f32::consts::PI;

/// How a material reflects.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// Ashikhmin–Shirley, integrated against the pre-sampled lights (Eq. 2).
    Brdf = 0,
    /// A perfect mirror: the environment at the warped reflected direction (Eq. 1).
    Mirror = 1,
    /// A dielectric (IOR 1.5): Fresnel mix of the warped reflected and refracted lookups.
    Glass = 2,
}

/// A material. Rd = base colour × `diffuse`; Rs = the base colour when `metallic`, else
/// `specular` (grey).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// Reflection model.
    pub kind: Kind,
    /// Diffuse factor on the base colour.
    pub diffuse: f32,
    /// Specular reflectance at normal incidence, for non-metals.
    pub specular: f32,
    /// Take the specular colour from the base colour (metals, mirrors).
    pub metallic: bool,
    /// Phong-like exponent along the tangent.
    pub nu: f32,
    /// Phong-like exponent along the bitangent.
    pub nv: f32,
}

/// Names accepted by [`Material::named`].
pub const MATERIALS: [&str; 7] = ["diffuse", "plastic", "glossy", "metal", "brushed", "mirror", "glass"];

impl Material {
    /// A named material: diffuse, plastic, glossy, metal, brushed (anisotropic metal whose
    /// grain follows the principal direction u), mirror, glass.
    pub fn named(name: &str) -> Result<Material> {
        let m = |kind, diffuse, specular, metallic, nu, nv| Material {
            kind,
            diffuse,
            specular,
            metallic,
            nu,
            nv,
        };
        Ok(match name {
            "diffuse" => m(Kind::Brdf, 1.0, 0.0, false, 1.0, 1.0),
            "plastic" => m(Kind::Brdf, 0.85, 0.05, false, 400.0, 400.0),
            "glossy" => m(Kind::Brdf, 0.6, 0.12, false, 60.0, 60.0),
            "metal" => m(Kind::Brdf, 0.0, 0.0, true, 150.0, 150.0),
            "brushed" => m(Kind::Brdf, 0.0, 0.0, true, 30.0, 600.0),
            "mirror" => m(Kind::Mirror, 0.0, 0.0, true, 0.0, 0.0),
            "glass" => m(Kind::Glass, 0.0, 0.04, false, 0.0, 0.0),
            other => {
                return Err(Error::Invalid(format!(
                    "--material '{other}': expected one of {}",
                    MATERIALS.join(", ")
                )))
            }
        })
    }

    /// (Rd, Rs) for a base colour.
    pub fn reflectances(&self, base: Vec3) -> (Vec3, Vec3) {
        let rs = if self.metallic { base } else { Vec3::splat(self.specular) };
        (base * self.diffuse, rs)
    }
}

/// The diffuse lobe's radiance under a uniform sky of radiance one, for eye cosine `ne`:
/// its integral over the hemisphere, rd (1 − rs)(1 − (1 − ne/2)⁵), exactly (the lobe's
/// normalization 28/23π makes the light side's integral one). `shading.wgsl` mirrors it.
pub fn diffuse_under_uniform_sky(rd: Vec3, rs: Vec3, ne: f32) -> Vec3 {
    rd * (Vec3::ONE - rs) * (1.0 - (1.0 - ne.max(0.0) * 0.5).powi(5))
}

/// The diffuse lobe ρ_d of Ashikhmin–Shirley for light and eye cosines `nl`, `ne` (without
/// the cosine factor).
pub fn diffuse_lobe(rd: Vec3, rs: Vec3, nl: f32, ne: f32) -> Vec3 {
    rd * (Vec3::ONE - rs)
        * (28.0 / (23.0 * PI))
        * (1.0 - (1.0 - nl * 0.5).powi(5))
        * (1.0 - (1.0 - ne * 0.5).powi(5))
}

/// ρ(l, e) · (n·l) of Ashikhmin–Shirley for unit light `l`, eye `e`, normal `n`, tangent `t`
/// (b = n × t). Zero below the horizon of either direction.
pub fn ashikhmin(m: &Material, rd: Vec3, rs: Vec3, n: Vec3, t: Vec3, l: Vec3, e: Vec3) -> Vec3 {
    let (nl, ne) = (n.dot(l), n.dot(e));
    if nl <= 0.0 || ne <= 0.0 {
        return Vec3::ZERO;
    }
    let diffuse = diffuse_lobe(rd, rs, nl, ne);
    let mut spec = Vec3::ZERO;
    if rs.max_element() > 0.0 {
        let h = (l + e).normalize();
        let (nh, hl) = (n.dot(h).min(1.0), h.dot(l).max(1e-4));
        let exponent = lobe_exponent(m, (n, t), h, nh);
        let fresnel = rs + (Vec3::ONE - rs) * (1.0 - hl).powi(5);
        spec = fresnel
            * (((m.nu + 1.0) * (m.nv + 1.0)).sqrt() / (8.0 * PI) * nh.max(0.0).powf(exponent)
                / (hl * nl.max(ne)));
    }
    (diffuse + spec) * nl
}

/// A direction `l` drawn from the specular lobe of Ashikhmin–Shirley for eye `e` (normal
/// `n`, tangent `t`) from u ∈ [0, 1)²: a half vector h by the lobe's own distribution (their
/// Eq. 9–10, each quadrant of φ from a quarter of u.x), reflected about. `None` below the
/// horizon.
pub fn sample_specular(m: &Material, n: Vec3, t: Vec3, e: Vec3, u: glam::Vec2) -> Option<Vec3> {
    let quarter = (u.x * 4.0).min(3.999_999);
    let (q, f) = (quarter.floor(), quarter.fract());
    // Quadrants 1 and 3 run backwards, so φ covers the circle continuously.
    let f = if q == 1.0 || q == 3.0 { 1.0 - f } else { f };
    let mut phi = if m.nu == m.nv {
        f * std::f32::consts::FRAC_PI_2
    } else {
        (((m.nu + 1.0) / (m.nv + 1.0)).sqrt() * (f * std::f32::consts::FRAC_PI_2).tan()).atan()
    };
    phi = match q as u32 {
        0 => phi,
        1 => PI - phi,
        2 => PI + phi,
        _ => 2.0 * PI - phi,
    };
    let (sin_p, cos_p) = phi.sin_cos();
    let exponent = m.nu * cos_p * cos_p + m.nv * sin_p * sin_p;
    let cos_t = (1.0 - u.y).powf(1.0 / (exponent + 1.0));
    let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
    let b = n.cross(t);
    let h = (t * (sin_t * cos_p) + b * (sin_t * sin_p) + n * cos_t).normalize();
    let l = 2.0 * e.dot(h) * h - e;
    (n.dot(l) > 0.0).then_some(l)
}

/// The density (per solid angle) with which [`sample_specular`] draws `l`.
pub fn specular_pdf(m: &Material, n: Vec3, t: Vec3, e: Vec3, l: Vec3) -> f32 {
    let h = (l + e).normalize();
    let (nh, hl) = (n.dot(h), h.dot(l));
    if nh <= 0.0 || hl <= 0.0 {
        return 0.0;
    }
    let exponent = lobe_exponent(m, (n, t), h, nh);
    ((m.nu + 1.0) * (m.nv + 1.0)).sqrt() / (2.0 * PI) * nh.powf(exponent) / (4.0 * hl)
}

/// The exponent of the glossy lobe at half vector `h` (n·h = `nh`) in the frame (n, t):
/// (nu (h·t)² + nv (h·b)²) / (1 − (n·h)²), their mean where h is n.
fn lobe_exponent(m: &Material, (n, t): (Vec3, Vec3), h: Vec3, nh: f32) -> f32 {
    let s = 1.0 - nh * nh;
    if s < 1e-7 {
        return 0.5 * (m.nu + m.nv);
    }
    (m.nu * h.dot(t).powi(2) + m.nv * h.dot(n.cross(t)).powi(2)) / s
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec2;

    /// Halton points of [0, 1)² (bases 2 and 3).
    fn halton(i: u32) -> Vec2 {
        let radical = |mut i: u32, b: u32| {
            let (mut f, mut r) = (1.0f64, 0.0f64);
            while i > 0 {
                f /= b as f64;
                r += f * (i % b) as f64;
                i /= b;
            }
            r as f32
        };
        Vec2::new(radical(i, 2), radical(i, 3))
    }

    #[test]
    fn the_specular_samples_follow_their_density() {
        // For an anisotropic lobe seen obliquely: the share of samples in a region against
        // the density integrated over it (uniform directions over the sphere).
        let m = Material::named("brushed").unwrap();
        let (n, t) = (Vec3::Z, Vec3::X);
        let e = Vec3::new(0.3, -0.2, 0.93).normalize();
        let regions: [&dyn Fn(Vec3) -> bool; 3] =
            [&|l: Vec3| l.x > 0.0, &|l: Vec3| l.y > l.x * 0.5, &|l: Vec3| l.z > 0.95];
        let count = 200_000u32;
        let samples: Vec<Vec3> =
            (1..=count).filter_map(|i| sample_specular(&m, n, t, e, halton(i))).collect();
        let mut total = 0.0f64;
        let mut inside = [0.0f64; 3];
        for i in 1..=count {
            let u = halton(i);
            let z = 1.0 - 2.0 * u.x;
            let r = (1.0 - z * z).max(0.0).sqrt();
            let phi = 2.0 * PI * u.y;
            let l = Vec3::new(r * phi.cos(), r * phi.sin(), z);
            let p = if l.z > 0.0 {
                specular_pdf(&m, n, t, e, l) as f64 * 4.0 * std::f64::consts::PI
            } else {
                0.0
            };
            total += p;
            for (k, region) in regions.iter().enumerate() {
                if region(l) {
                    inside[k] += p;
                }
            }
        }
        let kept = samples.len() as f64 / count as f64;
        assert!(
            (total / count as f64 - kept).abs() < 0.02,
            "density {} against {kept} kept",
            total / count as f64
        );
        for (k, region) in regions.iter().enumerate() {
            let share = samples.iter().filter(|l| region(**l)).count() as f64 / count as f64;
            let expected = inside[k] / count as f64;
            assert!(
                (share - expected).abs() < 0.02,
                "region {k}: {share} of the samples, density {expected}"
            );
        }
    }
}
