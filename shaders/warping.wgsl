// warping (Section 5): the light-direction warp, mirrored from src/warping.rs (same names).
// Directions are in the frame {u, v, z}: u, v the principal directions, z the view axis.

// λ = tan(atan(ακ)/6 + π/4) as (1 + t)/(1 - t), t = tan(atan(ακ)/6): exactly 1 at α = 0.
fn lambda(alpha: f32, kappa: f32) -> f32 {
    let t = tan(atan(alpha * kappa) / 6.0);
    return (1.0 + t) / (1.0 - t);
}

// W = S⁻¹ ∘ W_S ∘ S with scale factors lam = (λu, λv); −z is a fixed point.
fn warp(l: vec3<f32>, lam: vec2<f32>) -> vec3<f32> {
    let zp = 1.0 + l.z;
    if (all(lam == vec2<f32>(1.0)) || zp <= 1e-6) {
        return l;
    }
    let a = lam.x * l.x;
    let b = lam.y * l.y;
    let t = zp * zp / (zp * zp + a * a + b * b);
    return vec3<f32>(2.0 * t * a / zp, 2.0 * t * b / zp, 2.0 * t - 1.0);
}

fn warp_inv(l: vec3<f32>, lam: vec2<f32>) -> vec3<f32> {
    return warp(l, 1.0 / lam);
}

// J, the Jacobian of W⁻¹ at ℓ' (Section 6.1).
fn jacobian(l: vec3<f32>, lam: vec2<f32>) -> f32 {
    if (all(lam == vec2<f32>(1.0))) {
        return 1.0;
    }
    let zp = 1.0 + l.z;
    let u2 = lam.x * lam.x;
    let v2 = lam.y * lam.y;
    let d = u2 * v2 * zp * zp + v2 * l.x * l.x + u2 * l.y * l.y;
    if (d <= 0.0) {
        return 1.0;
    }
    return 4.0 * u2 * lam.x * v2 * lam.y * zp * zp / (d * d);
}

// View space -> frame {u, v, z}, with v = u turned by +90°.
fn to_local(u: vec2<f32>, l: vec3<f32>) -> vec3<f32> {
    let v = vec2<f32>(-u.y, u.x);
    return vec3<f32>(u.x * l.x + u.y * l.y, v.x * l.x + v.y * l.y, l.z);
}

fn to_view(u: vec2<f32>, l: vec3<f32>) -> vec3<f32> {
    let v = vec2<f32>(-u.y, u.x);
    return vec3<f32>(u.x * l.x + v.x * l.y, u.y * l.x + v.y * l.y, l.z);
}
