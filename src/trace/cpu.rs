//! Paths on the CPU: every pixel of a G-buffer window, rows in parallel (rayon). Directions
//! are in view space, as the G-buffer's normals and the shading's lights are; rays go to
//! world space for the BVH.

use super::{Rng, TraceParams};
use crate::analysis::Descriptor;
use crate::color::luminance;
use crate::engine::SurfaceShading;
use crate::gbuffer::GBuffer;
use crate::occlusion::bvh::{Bvh, Hit};
use crate::occlusion::{basis, cosine_dir, lit_after_warp, sample, RayFrame};
use crate::shading::brdf::{self, Kind};
use crate::shading::cpu::tangent;
use crate::shading::{Environment, Light, ShadeParams};
use crate::tiles::Rect;
use crate::warping::{self, Frame};
use glam::{Vec2, Vec3};
use rayon::prelude::*;
use smallvec::SmallVec;
use std::f32::consts::PI;
use std::sync::atomic::{AtomicU64, Ordering};

/// The most reflections and refractions a mirror or glass path makes before it takes the
/// environment along its last direction.
pub const MAX_BOUNCES: u32 = 12;

/// The share of a point's direct light (luminance) above which a light takes a shadow ray
/// of its own: at most eight such, the sun of a sky always among them.
pub const OWN_RAY: f32 = 0.125;

/// Index of refraction of glass (the real-time shading's).
const IOR: f32 = 1.5;

/// What every path of a frame shares.
pub struct Scene<'a> {
    /// The mesh's rays.
    pub bvh: &'a Bvh,
    /// The mesh (its faces, in world space).
    pub mesh: &'a crate::scene::Mesh,
    /// Its shading normals and colours.
    pub shading: &'a SurfaceShading,
    /// The environment map, for paths that leave the mesh.
    pub map: &'a Environment,
    /// The pre-sampled lights (environment frame).
    pub lights: &'a [Light],
    /// The shading's parameters (material, frame, a uniform sky).
    pub params: ShadeParams,
    /// The camera's rays (the surface point of each pixel).
    pub rays: RayFrame,
    /// The tracer's settings.
    pub trace: TraceParams,
}

/// Lights' unshadowed terms and directions at a point.
type Shares = SmallVec<[(Vec3, Vec3); 64]>;

/// A point's direct light from the lights: the visible lights with their own shadow ray
/// (or, without shadows, all of them), and the rest, one of which a path picks.
struct Lit {
    own: Vec3,
    /// The rest's luminance.
    rest: f32,
    /// The rest: unshadowed term and direction.
    shares: Shares,
    /// Where their shadow rays start (world space).
    o: Vec3,
}

/// A point where light is gathered: world position (already off the surface), view-space
/// normal, eye and tangent, reflectances.
struct At {
    o: Vec3,
    /// The same distance below the surface (where a refracted path starts).
    below: Vec3,
    n: Vec3,
    e: Vec3,
    t: Vec3,
    rd: Vec3,
    rs: Vec3,
}

/// The numbers a point's direct light draws: where its light pick falls in [0, 1), and its
/// sky ray's point of [0, 1)².
type Draws = (f32, Vec2);

/// The warp at the first bounce: the frame and the scale factors.
#[derive(Clone, Copy)]
struct Warp {
    frame: Frame,
    lam: Vec2,
}

impl Warp {
    fn none() -> Warp {
        Warp { frame: Frame { u: Vec2::X }, lam: Vec2::ONE }
    }

    fn is_identity(&self) -> bool {
        self.lam == Vec2::ONE
    }

    /// W(l), view space.
    fn forward(&self, l: Vec3) -> Vec3 {
        match self.is_identity() {
            true => l,
            false => self.frame.to_view(warping::warp(self.frame.to_local(l), self.lam)),
        }
    }
}

/// Passes a picture takes at most, of at least [`MIN_PASS`] paths a pixel: progress is
/// heard after each row of each pass, and each pass makes a point's lights again (kept per
/// pixel, they would take ~1.5 kB each).
pub const PASSES: u32 = 4;

/// The fewest paths a pixel adds in one pass.
pub const MIN_PASS: u32 = 8;

/// Radiance per pixel of `gb`, the G-buffer of `window` of the frame, with its descriptor
/// (κu, κv, ux, uy per texel) — each pixel the mean of its paths — and λu λv. The paths go
/// in at most [`PASSES`] passes; `progress(done, all)` hears of each row of each pass. A
/// pixel adds its paths in the same order whatever the passes, so the bits do not depend
/// on them.
pub fn trace(
    scene: &Scene,
    (gb, desc): (&GBuffer, &Descriptor),
    window: Rect,
    progress: &(dyn Fn(u64, u64) + Sync),
) -> Vec<[f32; 4]> {
    let w = gb.width as usize;
    let lights = scene.params.view_lights(scene.lights);
    let paths = scene.trace.per_texel(scene.rays.k);
    let size = paths.div_ceil(PASSES).max(MIN_PASS);
    let passes = paths.div_ceil(size);
    let all = gb.height as u64 * passes as u64;
    let done = AtomicU64::new(0);
    let mut sums = vec![Vec3::ZERO; gb.texels.len()];
    for pass in 0..passes {
        let range = pass * size..((pass + 1) * size).min(paths);
        sums.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
            for (x, sum) in row.iter_mut().enumerate() {
                let i = y * w + x;
                if gb.covered(i) {
                    let pixel = ((window.x + x as u32, window.y + y as u32), (x as u32, y as u32));
                    scene.paths(pixel, (gb, desc, i), &lights, (range.clone(), sum));
                }
            }
            progress(done.fetch_add(1, Ordering::Relaxed) + 1, all);
        });
    }
    (0..sums.len())
        .map(|i| {
            if !gb.covered(i) {
                return [0.0, 0.0, 0.0, 1.0];
            }
            let c = desc.curv[i];
            let lam = warping::lambdas(scene.params.alpha, c[0], c[1]);
            let l = sums[i] / paths as f32;
            [l.x, l.y, l.z, lam.x * lam.y]
        })
        .collect()
}

impl Scene<'_> {
    /// Adds paths `range` of one pixel to `sum`: frame pixel `pixel.0`, G-buffer pixel
    /// `pixel.1` (texel `i` of `gb`).
    fn paths(
        &self,
        ((fx, fy), (gx, gy)): ((u32, u32), (u32, u32)),
        (gb, desc, i): (&GBuffer, &Descriptor, usize),
        lights: &[Light],
        (range, sum): (std::ops::Range<u32>, &mut Vec3),
    ) {
        let (t, curv) = (gb.texels[i], desc.curv[i]);
        let (n, depth) = (Vec3::new(t[0], t[1], t[2]), t[3]);
        let base = Vec3::from_slice(&gb.albedo[i][..3]);
        let frame = Frame { u: Vec2::new(curv[2], curv[3]) };
        let warp = Warp { frame, lam: warping::lambdas(self.params.alpha, curv[0], curv[1]) };
        let (rd, rs) = self.params.material.reflectances(base);
        let at = At {
            o: self.rays.origin(fx, fy, depth, n),
            below: self.rays.origin(fx, fy, depth, -n),
            n,
            e: self.params.eye(gx, gy),
            t: tangent(n, frame.u),
            rd,
            rs,
        };
        // The lights' terms and their own shadow rays are every path's at this point.
        let lit = match self.params.material.kind {
            Kind::Brdf => self.lit(&at, warp, lights),
            _ => Lit { own: Vec3::ZERO, rest: 0.0, shares: Shares::new(), o: at.o },
        };
        let (start, first, step) = self.rays.sequence(fx, fy);
        let k = self.rays.k;
        let count = self.trace.per_texel(k) as f32;
        for p in range {
            let index = first + p * step;
            let mut rng = Rng::new((fx / k, fy / k), index, self.trace.seed);
            // The first bounce's light pick is stratified over this sample's paths (each
            // supersample is tone-mapped on its own, so each must be unbiased), and its sky
            // ray follows the pixel's R2 sequence (the occlusion stage's): the paths visit
            // the lights in proportion, not by chance. The bounce's direction too, on the
            // sequence from another start.
            let draws = ((p as f32 + rng.uniform()) / count, sample(start, index));
            let bounce = sample(start.map(crate::occlusion::hash), index);
            *sum += match self.params.material.kind {
                Kind::Brdf => self.first_bounce((&at, warp, &lit), lights, (draws, bounce, &mut rng)),
                Kind::Mirror => self.mirror(&at, base, warp, &mut rng),
                Kind::Glass => self.glass(&at, base, warp, &mut rng),
            };
        }
    }

    /// Direct light (warped, Eq. 2) and one indirect bounce (Eq. 1) at the first hit.
    fn first_bounce(
        &self,
        (at, warp, lit): (&At, Warp, &Lit),
        lights: &[Light],
        (draws, bounce, rng): (Draws, Vec2, &mut Rng),
    ) -> Vec3 {
        let direct = self.direct(at, warp, lit, draws);
        if !self.trace.indirect {
            return direct;
        }
        let Some((omega, weight)) = self.bounce(at, bounce, rng.uniform()) else { return direct };
        let d = warp.forward(omega);
        if at.n.dot(d) <= 0.0 {
            return direct;
        }
        let Some(q) = self.hit(at.o, d) else { return direct };
        let (rd, rs) = self.params.material.reflectances(q.base);
        let there = At { o: q.o, below: q.point, n: q.n, e: -d, t: basis(q.n).0, rd, rs };
        let lit = self.lit(&there, Warp::none(), lights);
        direct + weight * self.direct(&there, Warp::none(), &lit, (rng.uniform(), rng.uniform2()))
    }

    /// The bounce's direction ω at `at` from u ∈ [0, 1)² and its weight ρ ⟨n·ω⟩ / pdf(ω):
    /// from the cosine or, picked by `lobe` in proportion to the lobes' reflectances, from
    /// the specular lobe, the pdf their mixture (one-sample balance heuristic). Sharp lobes
    /// cosine-sampled alone made fireflies where a bounce met sunlit faces.
    fn bounce(&self, at: &At, u: Vec2, lobe: f32) -> Option<(Vec3, Vec3)> {
        let m = &self.params.material;
        let (diffuse, specular) = (luminance(at.rd * (Vec3::ONE - at.rs)), luminance(at.rs));
        let p_spec = if specular > 0.0 { specular / (specular + diffuse) } else { 0.0 };
        let omega = match lobe < p_spec {
            true => brdf::sample_specular(m, at.n, at.t, at.e, u)?,
            false => cosine_dir(at.n, u),
        };
        let nl = at.n.dot(omega);
        if nl <= 0.0 {
            return None;
        }
        let mut pdf = (1.0 - p_spec) * nl / PI;
        if p_spec > 0.0 {
            pdf += p_spec * brdf::specular_pdf(m, at.n, at.t, at.e, omega);
        }
        let f = brdf::ashikhmin(m, at.rd, at.rs, at.n, at.t, omega, at.e);
        (pdf > 0.0).then(|| (omega, f / pdf))
    }

    /// Eq. 2 at `at` with visibility, for the lights `lit` there: the lights' share, and a
    /// uniform sky's diffuse lobe by one cosine-weighted ray.
    fn direct(&self, at: &At, warp: Warp, lit: &Lit, (pick, sky_ray): Draws) -> Vec3 {
        let sky = match self.params.sky {
            Some(sky) if at.rd.max_element() > 0.0 => {
                sky * self.sky_diffuse(at, warp, at.n.dot(at.e), sky_ray)
            }
            _ => Vec3::ZERO,
        };
        sky + self.lights_light(lit, pick)
    }

    /// The lights at `at` (warped by `warp`): each one's unshadowed term of Eq. 2, and the
    /// shadow rays of those with at least [`OWN_RAY`] of the luminance, whose visibility is
    /// the same for every path from `at`. Under a uniform sky the lights carry only the
    /// specular lobe.
    fn lit(&self, at: &At, warp: Warp, lights: &[Light]) -> Lit {
        let rd = if self.params.sky.is_some() { Vec3::ZERO } else { at.rd };
        let mut shares = Shares::new();
        for light in lights {
            if at.n.dot(light.dir) <= 0.0 {
                continue;
            }
            let local = warp.frame.to_local(light.dir);
            let l = if warp.is_identity() {
                light.dir
            } else {
                warp.frame.to_view(warping::warp_inv(local, warp.lam))
            };
            if at.n.dot(l) <= 0.0 {
                continue;
            }
            let f = brdf::ashikhmin(&self.params.material, rd, at.rs, at.n, at.t, l, at.e)
                * light.power
                * warping::jacobian(local, warp.lam);
            // Terms without light take no ray (all of them, for a diffuse material under a
            // uniform sky: the sky's own ray carries its light).
            if luminance(f) > 0.0 {
                shares.push((f, l));
            }
        }
        if !self.trace.shadows {
            let all = shares.iter().map(|s| s.0).sum();
            return Lit { own: all, rest: 0.0, shares: Shares::new(), o: at.o };
        }
        let total: f32 = shares.iter().map(|s| luminance(s.0)).sum();
        let (mut own, mut rest) = (Vec3::ZERO, 0.0);
        shares.retain(|&mut (f, l)| {
            if luminance(f) < OWN_RAY * total {
                rest += luminance(f);
                return true;
            }
            if self.open(at.o, l) {
                own += f;
            }
            false
        });
        Lit { own, rest, shares, o: at.o }
    }

    /// Whether the ray from world point `o` along view-space `l` leaves the mesh.
    fn open(&self, o: Vec3, l: Vec3) -> bool {
        !self.bvh.occluded(o, self.rays.world_from_view * l, f32::INFINITY)
    }

    /// The lights' light at a point for a path whose pick falls at `pick` ∈ [0, 1): the
    /// visible own-ray lights, and one of the rest, picked by its luminance, standing for
    /// them all (f_k R / lum(f_k)) if its shadow ray leaves the mesh. Unbiased, and a sun
    /// costs no noise: its shadow is exact.
    fn lights_light(&self, lit: &Lit, pick: f32) -> Vec3 {
        let Some(last) = lit.shares.len().checked_sub(1) else { return lit.own };
        let mut pick = pick * lit.rest;
        // The last share takes what rounding leaves past the end.
        let k = lit.shares.iter().position(|s| {
            pick -= luminance(s.0);
            pick < 0.0
        });
        let (f, l) = lit.shares[k.unwrap_or(last)];
        lit.own + if self.open(lit.o, l) { f * (lit.rest / luminance(f)) } else { Vec3::ZERO }
    }

    /// The diffuse lobe under a uniform sky of radiance one, with visibility: closed form
    /// without shadows, else one cosine-weighted ray, dark where it meets the mesh or where
    /// the warp sends its light below the horizon.
    fn sky_diffuse(&self, at: &At, warp: Warp, ne: f32, u: Vec2) -> Vec3 {
        if !self.trace.shadows {
            return brdf::diffuse_under_uniform_sky(at.rd, at.rs, ne);
        }
        let omega = cosine_dir(at.n, u);
        let open = lit_after_warp(at.n, omega, warp.frame, warp.lam)
            && !self.bvh.occluded(at.o, self.rays.world_from_view * omega, f32::INFINITY);
        match open {
            // ρ_d ⟨n·ω⟩ / pdf = π ρ_d.
            true => PI * brdf::diffuse_lobe(at.rd, at.rs, at.n.dot(omega), ne.max(0.0)),
            false => Vec3::ZERO,
        }
    }

    /// A mirror: the environment (or the mesh) along the warped reflected direction.
    fn mirror(&self, at: &At, base: Vec3, warp: Warp, rng: &mut Rng) -> Vec3 {
        let ne = at.n.dot(at.e).max(0.0);
        let r = warp.forward(2.0 * ne * at.n - at.e);
        schlick(base, ne) * self.first_ray(at.o, r, (at.n.dot(r) > 0.0, false), rng)
    }

    /// The first mirror or glass ray from `o` along the warped direction `d`: traced where
    /// it leaves on the side it should (`outward`), else the map along it, as the real-time
    /// shading looks it up (the warp may turn it through the surface).
    /// `inside`: whether the ray runs inside the glass.
    fn first_ray(&self, o: Vec3, d: Vec3, (outward, inside): (bool, bool), rng: &mut Rng) -> Vec3 {
        match outward {
            true => self.specular(o, d, (1, inside), rng),
            false => self.sky(d),
        }
    }

    /// Glass: the warped reflected or refracted direction, picked by Fresnel.
    fn glass(&self, at: &At, base: Vec3, warp: Warp, rng: &mut Rng) -> Vec3 {
        let ne = at.n.dot(at.e).max(0.0);
        let f = schlick(Vec3::splat(self.params.material.specular), ne).x;
        let r = warp.forward(2.0 * ne * at.n - at.e);
        let reflected = |rng: &mut Rng| self.first_ray(at.o, r, (at.n.dot(r) > 0.0, false), rng);
        if rng.uniform() < f {
            return reflected(rng);
        }
        let Some(t) = refract(-at.e, at.n, 1.0 / IOR) else { return reflected(rng) };
        let t = warp.forward(t);
        base * self.first_ray(at.below, t, (at.n.dot(t) < 0.0, true), rng)
    }

    /// Radiance arriving at `o` from direction `d` (view space) along a mirror or glass
    /// path `depth` bounces deep, `inside` the glass or not: the environment where the ray
    /// leaves, else a reflection or refraction at the hit, at most [`MAX_BOUNCES`] deep.
    /// Inside and outside are the path's own state, not the triangles' winding (which the
    /// G-buffer ignores too: files get it wrong).
    fn specular(&self, o: Vec3, d: Vec3, (depth, inside): (u32, bool), rng: &mut Rng) -> Vec3 {
        let Some(q) = self.hit(o, d) else { return self.sky(d) };
        if depth >= MAX_BOUNCES {
            return self.sky(d);
        }
        let m = &self.params.material;
        let cos = q.n.dot(-d).max(0.0);
        let reflected = d + 2.0 * cos * q.n;
        if m.kind == Kind::Mirror {
            return schlick(q.base, cos) * self.specular(q.o, reflected, (depth + 1, false), rng);
        }
        // Glass: from outside into it (tinted by its colour), or from inside out.
        let eta = if inside { IOR } else { 1.0 / IOR };
        let Some(t) = refract(d, q.n, eta) else {
            return self.specular(q.o, reflected, (depth + 1, inside), rng); // total internal reflection
        };
        let outer_cos = if inside { -t.dot(q.n) } else { cos };
        if rng.uniform() < schlick(Vec3::splat(m.specular), outer_cos.max(0.0)).x {
            return self.specular(q.o, reflected, (depth + 1, inside), rng);
        }
        let tint = if inside { Vec3::ONE } else { q.base };
        tint * self.specular(q.o - 2.0 * (q.o - q.point), t, (depth + 1, !inside), rng)
    }

    /// The environment towards view-space direction `d`.
    fn sky(&self, d: Vec3) -> Vec3 {
        self.map.lookup(self.params.env_from_view * d)
    }

    /// The first surface along view-space `d` from world point `o`.
    fn hit(&self, o: Vec3, d: Vec3) -> Option<Surface> {
        let dw = self.rays.world_from_view * d;
        let hit = self.bvh.closest(o, dw, f32::INFINITY)?;
        Some(self.surface(o + dw * hit.t, hit, d))
    }

    /// The shading at a hit seen along view-space `d`: normal facing the ray, base colour,
    /// and a point just off the surface on the ray's side.
    fn surface(&self, point: Vec3, hit: Hit, d: Vec3) -> Surface {
        let f = hit.face as usize;
        let [a, b, c] = self.mesh.faces[f].map(|i| self.mesh.positions[i as usize]);
        let [wa, wb, wc] = [1.0 - hit.bary[0] - hit.bary[1], hit.bary[0], hit.bary[1]];
        let mix = |v: &[Vec3]| v[3 * f] * wa + v[3 * f + 1] * wb + v[3 * f + 2] * wc;
        let view_from_world = self.rays.world_from_view.transpose();
        // The face's normal on the ray's side, whichever way the triangle winds.
        let mut facing = view_from_world * (b - a).cross(c - a).normalize_or_zero();
        if facing.dot(d) > 0.0 {
            facing = -facing;
        }
        let mut n = (view_from_world * mix(&self.shading.normals)).normalize_or_zero();
        if n.dot(facing) < 0.0 {
            n = -n;
        }
        // A shading normal that still turns away from the ray is replaced by the face's.
        if n.dot(d) >= 0.0 {
            n = facing;
        }
        let offset = 1e-5 * self.bvh.radius + 4.0 * f32::EPSILON * point.abs().max_element();
        let o = point + self.rays.world_from_view * facing * offset;
        Surface { o, point, n, base: mix(&self.shading.colors) }
    }
}

/// Where a path met the mesh.
struct Surface {
    /// World position just off the surface, on the side the ray came from.
    o: Vec3,
    /// The hit itself.
    point: Vec3,
    /// View-space shading normal, towards the ray's origin.
    n: Vec3,
    /// Base colour.
    base: Vec3,
}

/// Schlick's Fresnel reflectance for reflectance `f0` at normal incidence and cosine `c`.
fn schlick(f0: Vec3, c: f32) -> Vec3 {
    f0 + (Vec3::ONE - f0) * (1.0 - c).powi(5)
}

/// The direction refracted from unit `d` through a surface of unit normal `n` (facing
/// against `d`) with IOR ratio `eta` (incident over transmitted); `None` past the critical
/// angle.
fn refract(d: Vec3, n: Vec3, eta: f32) -> Option<Vec3> {
    let c = -n.dot(d);
    let k = 1.0 - eta * eta * (1.0 - c * c);
    (k >= 0.0).then(|| (eta * d + (eta * c - k.sqrt()) * n).normalize())
}
