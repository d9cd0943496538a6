//! The CPU twin of the shading pass (BRDF materials).

use super::brdf;
use super::env::Light;
use super::ShadeParams;
use crate::analysis::Descriptor;
use crate::gbuffer::GBuffer;
use crate::warping::{self, Frame};
use glam::{Vec2, Vec3};

/// A tangent along the principal direction u, in the tangent plane of n.
pub fn tangent(n: Vec3, u: Vec2) -> Vec3 {
    let u3 = u.extend(0.0);
    let t = u3 - n * n.dot(u3);
    if t.length_squared() < 1e-8 {
        return n.cross(if n.x.abs() > 0.9 { Vec3::Y } else { Vec3::X }).normalize();
    }
    t.normalize()
}

/// One pixel of Eq. 2 with the BRDF materials (the CPU twin of shading.wgsl's loop); the
/// ambient occlusion `ao` multiplies the diffuse reflectance.
pub fn shade_brdf(
    p: &ShadeParams,
    n: Vec3,
    e: Vec3,
    (base, ao): (Vec3, f32),
    curv: [f32; 4],
    lights: &[Light],
) -> Vec3 {
    let (rd, rs) = p.material.reflectances(base);
    let rd = rd * ao;
    // A uniform sky: the diffuse lobe in closed form, only the specular one through the lights.
    let (mut out, rd) = match p.sky {
        Some(sky) => (sky * brdf::diffuse_under_uniform_sky(rd, rs, n.dot(e)), Vec3::ZERO),
        None => (Vec3::ZERO, rd),
    };
    if p.sky.is_some() && rs.max_element() <= 0.0 {
        return out;
    }
    let frame = Frame { u: Vec2::new(curv[2], curv[3]) };
    let lam = warping::lambdas(p.alpha, curv[0], curv[1]);
    let t = tangent(n, frame.u);
    for light in lights {
        if n.dot(light.dir) <= 0.0 {
            continue;
        }
        let local = frame.to_local(light.dir);
        // No warp, no round trip through the frame: α = 0 is exactly the unwarped sum.
        let l = if lam == Vec2::ONE { light.dir } else { frame.to_view(warping::warp_inv(local, lam)) };
        if n.dot(l) <= 0.0 {
            continue;
        }
        out += brdf::ashikhmin(&p.material, rd, rs, n, t, l, e) * light.power * warping::jacobian(local, lam);
    }
    out
}

/// The CPU twin of the shading pass for BRDF materials: (radiance, λu λv) per pixel; `ao`
/// is each pixel's ambient occlusion.
pub fn cpu(
    gb: &GBuffer,
    (desc, ao): (&Descriptor, Option<&[f32]>),
    params: &ShadeParams,
    lights: &[Light],
) -> Vec<[f32; 4]> {
    let view_lights = params.view_lights(lights);
    (0..gb.texels.len())
        .map(|i| {
            let t = gb.texels[i];
            if t[3] <= 0.0 {
                return [0.0, 0.0, 0.0, 1.0];
            }
            let (x, y) = (i as u32 % gb.width, i as u32 / gb.width);
            let e = params.eye(x, y);
            let base = Vec3::from_slice(&gb.albedo[i][..3]);
            let c = desc.curv[i];
            let ao = ao.map_or(1.0, |a| a[i]);
            let l = shade_brdf(params, Vec3::new(t[0], t[1], t[2]), e, (base, ao), c, &view_lights);
            let lam = warping::lambdas(params.alpha, c[0], c[1]);
            [l.x, l.y, l.z, lam.x * lam.y]
        })
        .collect()
}
