//! **warping** (Section 5): the view-centred warp of light directions, on the CPU with glam.
//! `shaders/warping.wgsl` mirrors every function here, with the same names.
//!
//! Directions are expressed in the frame {u, v, z}: u and v the principal directions of the
//! descriptor in the image plane, z the view axis (towards the camera). In that frame:
//! - S (stereographic projection from −z onto the plane z = 1): ℓ ↦ 2(ℓu, ℓv) / (ℓz + 1);
//! - W_S scales the plane by (λu, λv), with λ = tan(atan(ακ)/6 + π/4) ∈ (tan 30°, tan 60°);
//! - S⁻¹ maps back to the sphere; W = S⁻¹ ∘ W_S ∘ S, and W⁻¹ is W with 1/λ (α → −α);
//! - J is the Jacobian of W⁻¹ (Section 6.1), the factor Eq. 2 needs so that pre-sampled
//!   lights keep their power.

use glam::{Vec2, Vec3};

/// λ = tan(atan(α κ)/6 + π/4), written as (1 + t)/(1 − t) with t = tan(atan(α κ)/6) so that
/// α = 0 gives exactly 1 (and the warp is exactly the identity).
pub fn lambda(alpha: f32, kappa: f32) -> f32 {
    let t = ((alpha * kappa).atan() / 6.0).tan();
    (1.0 + t) / (1.0 - t)
}

/// Both scale factors (λu, λv) for principal curvatures (κu, κv).
pub fn lambdas(alpha: f32, ku: f32, kv: f32) -> Vec2 {
    Vec2::new(lambda(alpha, ku), lambda(alpha, kv))
}

/// Stereographic projection S of a unit direction (frame {u, v, z}) onto the plane z = 1.
pub fn stereo(l: Vec3) -> Vec2 {
    2.0 * Vec2::new(l.x, l.y) / (l.z + 1.0)
}

/// Inverse stereographic projection S⁻¹: t = 4 / (4 + a² + b²), ℓ = (a t, b t, 2t − 1).
pub fn stereo_inv(p: Vec2) -> Vec3 {
    let t = 4.0 / (4.0 + p.length_squared());
    Vec3::new(p.x * t, p.y * t, 2.0 * t - 1.0)
}

/// The warp W = S⁻¹ ∘ W_S ∘ S with scale factors `lam` = (λu, λv), in closed form
/// (Section 5). −z, the pole of S, is a fixed point.
pub fn warp(l: Vec3, lam: Vec2) -> Vec3 {
    if lam == Vec2::ONE {
        return l;
    }
    let zp = 1.0 + l.z;
    if zp <= 1e-6 {
        return l;
    }
    let (a, b) = (lam.x * l.x, lam.y * l.y);
    let t = zp * zp / (zp * zp + a * a + b * b);
    Vec3::new(2.0 * t * a / zp, 2.0 * t * b / zp, 2.0 * t - 1.0)
}

/// The inverse warp W⁻¹: W with 1/λ.
pub fn warp_inv(l: Vec3, lam: Vec2) -> Vec3 {
    warp(l, lam.recip())
}

/// J, the Jacobian of W⁻¹ at ℓ' (Section 6.1, as printed):
/// 4 λu³ λv³ (1 + ℓ'z)² / (λu² λv² (1 + ℓ'z)² + λv² ℓ'u² + λu² ℓ'v²)².
pub fn jacobian(l: Vec3, lam: Vec2) -> f32 {
    if lam == Vec2::ONE {
        return 1.0;
    }
    let zp = 1.0 + l.z;
    let (u2, v2) = (lam.x * lam.x, lam.y * lam.y);
    let d = u2 * v2 * zp * zp + v2 * l.x * l.x + u2 * l.y * l.y;
    if d <= 0.0 {
        return 1.0; // ℓ' = −z exactly: a single direction, of measure zero
    }
    4.0 * u2 * lam.x * v2 * lam.y * zp * zp / (d * d)
}

/// The warp frame at a pixel: u and v in view space from the descriptor's direction of κu,
/// and the view axis z = (0, 0, 1).
#[derive(Clone, Copy, Debug)]
pub struct Frame {
    /// Unit direction of κu in the image plane (view space, y up).
    pub u: Vec2,
}

impl Frame {
    /// View-space direction → frame coordinates (ℓu, ℓv, ℓz).
    pub fn to_local(&self, l: Vec3) -> Vec3 {
        let v = self.u.perp();
        Vec3::new(self.u.x * l.x + self.u.y * l.y, v.x * l.x + v.y * l.y, l.z)
    }

    /// Frame coordinates → view space.
    pub fn to_view(&self, l: Vec3) -> Vec3 {
        let v = self.u.perp();
        Vec3::new(self.u.x * l.x + v.x * l.y, self.u.y * l.x + v.y * l.y, l.z)
    }
}
