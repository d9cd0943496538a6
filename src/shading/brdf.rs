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
        let s = 1.0 - nh * nh;
        let b = n.cross(t);
        let exponent = if s < 1e-7 {
            0.5 * (m.nu + m.nv)
        } else {
            (m.nu * h.dot(t).powi(2) + m.nv * h.dot(b).powi(2)) / s
        };
        let fresnel = rs + (Vec3::ONE - rs) * (1.0 - hl).powi(5);
        spec = fresnel
            * (((m.nu + 1.0) * (m.nv + 1.0)).sqrt() / (8.0 * PI) * nh.max(0.0).powf(exponent)
                / (hl * nl.max(ne)));
    }
    (diffuse + spec) * nl
}
