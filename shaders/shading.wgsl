// shading (Section 6.1): Eq. 2, the warped reflected radiance per pixel, summed over the
// pre-sampled environment lights with the Ashikhmin-Shirley BRDF; mirror and glass by
// Eq. 1 (the environment at the warped reflected / refracted direction).
// Ambient occlusion (the occlusion pass), where on, multiplies the diffuse reflectance.
// Output: linear RGB radiance and λu·λv (for Eq. 3, the contrast pass) in w.
// warping.wgsl is prepended.

struct Shade {
    size: vec2<u32>,
    light_count: u32,
    kind: u32,              // 0 BRDF, 1 mirror, 2 glass
    alpha: f32,
    diffuse: f32,
    specular: f32,
    metallic: u32,
    nu: f32,
    nv: f32,
    ortho: u32,
    tan_half: f32,          // tan(fov_y / 2), perspective
    aspect: f32,
    occluded: u32,          // 1: the ao buffer holds each pixel's occlusion
    uniform_sky: u32,       // 1: a uniform sky of radiance sky.rgb, integrated in closed form
    _pad2: f32,
    frame: vec2<u32>,       // the whole frame's size (eye directions depend on it)
    origin: vec2<u32>,      // where this G-buffer starts in the frame (a tile's window)
    env_from_view: array<vec4<f32>, 3>, // columns of a 3x3 rotation
    sky: vec4<f32>,
}

@group(0) @binding(0) var<uniform> S: Shade;
@group(0) @binding(1) var gbuf: texture_2d<u32>;
@group(0) @binding(2) var albedo: texture_2d<f32>;
@group(0) @binding(3) var<storage, read> curv: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read> lights: array<vec4<f32>>; // (dir, 0), (power, 0)
@group(0) @binding(5) var env: texture_2d<f32>;
@group(0) @binding(6) var env_sampler: sampler;
@group(0) @binding(7) var<storage, read_write> radiance: array<vec4<f32>>;
@group(0) @binding(8) var<storage, read> ao: array<f32>;

const PI: f32 = 3.14159265;

fn pow5(x: f32) -> f32 {
    let x2 = x * x;
    return x2 * x2 * x;
}

// ρ(l, e)·(n·l), Ashikhmin-Shirley 2000; mirrored from src/shading/brdf.rs.
fn ashikhmin(rd: vec3<f32>, rs: vec3<f32>, n: vec3<f32>, t: vec3<f32>, l: vec3<f32>, e: vec3<f32>) -> vec3<f32> {
    let nl = dot(n, l);
    let ne = dot(n, e);
    if (nl <= 0.0 || ne <= 0.0) {
        return vec3<f32>(0.0);
    }
    let diffuse = rd * (vec3<f32>(1.0) - rs) * (28.0 / (23.0 * PI)) * (1.0 - pow5(1.0 - nl * 0.5)) * (1.0 - pow5(1.0 - ne * 0.5));
    var spec = vec3<f32>(0.0);
    if (max(rs.x, max(rs.y, rs.z)) > 0.0) {
        let h = normalize(l + e);
        let nh = min(dot(n, h), 1.0);
        let hl = max(dot(h, l), 1e-4);
        let s = 1.0 - nh * nh;
        let b = cross(n, t);
        var exponent = 0.5 * (S.nu + S.nv);
        if (s >= 1e-7) {
            let ht = dot(h, t);
            let hb = dot(h, b);
            exponent = (S.nu * ht * ht + S.nv * hb * hb) / s;
        }
        let fresnel = rs + (vec3<f32>(1.0) - rs) * pow5(1.0 - hl);
        spec = fresnel * (sqrt((S.nu + 1.0) * (S.nv + 1.0)) / (8.0 * PI) * pow(max(nh, 0.0), exponent) / (hl * max(nl, ne)));
    }
    return (diffuse + spec) * nl;
}

// The diffuse lobe under a uniform sky of radiance one; mirrored from brdf.rs.
fn diffuse_under_uniform_sky(rd: vec3<f32>, rs: vec3<f32>, ne: f32) -> vec3<f32> {
    return rd * (vec3<f32>(1.0) - rs) * (1.0 - pow5(1.0 - max(ne, 0.0) * 0.5));
}

fn env_lookup(d_view: vec3<f32>) -> vec3<f32> {
    let m = mat3x3<f32>(S.env_from_view[0].xyz, S.env_from_view[1].xyz, S.env_from_view[2].xyz);
    let d = m * d_view;
    let uv = vec2<f32>(0.5 + atan2(d.x, -d.z) / (2.0 * PI), acos(clamp(d.y, -1.0, 1.0)) / PI);
    return textureSampleLevel(env, env_sampler, uv, 0.0).rgb;
}

// The eye direction (towards the camera) through pixel (x, y).
fn eye_dir(x: u32, y: u32) -> vec3<f32> {
    if (S.ortho != 0u) {
        return vec3<f32>(0.0, 0.0, 1.0);
    }
    let p = vec2<u32>(x, y) + S.origin;
    let ndc = vec2<f32>((f32(p.x) + 0.5) / f32(S.frame.x) * 2.0 - 1.0, 1.0 - (f32(p.y) + 0.5) / f32(S.frame.y) * 2.0);
    return -normalize(vec3<f32>(ndc.x * S.tan_half * S.aspect, ndc.y * S.tan_half, -1.0));
}

// A tangent along the principal direction u (for anisotropic lobes), in the tangent plane.
fn tangent(n: vec3<f32>, u: vec2<f32>) -> vec3<f32> {
    let t = vec3<f32>(u, 0.0) - n * dot(n, vec3<f32>(u, 0.0));
    if (dot(t, t) < 1e-8) {
        return normalize(cross(n, select(vec3<f32>(1.0, 0.0, 0.0), vec3<f32>(0.0, 1.0, 0.0), abs(n.x) > 0.9)));
    }
    return normalize(t);
}

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if (id.x >= S.size.x || id.y >= S.size.y) {
        return;
    }
    let i = id.y * S.size.x + id.x;
    let g = bitcast<vec4<f32>>(textureLoad(gbuf, vec2<i32>(id.xy), 0));
    if (g.w <= 0.0) {
        radiance[i] = vec4<f32>(0.0, 0.0, 0.0, 1.0);
        return;
    }
    let n = g.xyz;
    let e = eye_dir(id.x, id.y);
    let base = textureLoad(albedo, vec2<i32>(id.xy), 0).rgb;
    let k = curv[i];
    let u = k.zw;
    let lam = vec2<f32>(lambda(S.alpha, k.x), lambda(S.alpha, k.y));
    var out = vec3<f32>(0.0);
    if (S.kind == 0u) {
        var rd = base * S.diffuse * select(1.0, ao[i], S.occluded != 0u);
        let rs = select(vec3<f32>(S.specular), base, S.metallic != 0u);
        let t = tangent(n, u);
        var light_count = S.light_count;
        // A uniform sky: the diffuse lobe in closed form, only the specular one through the lights.
        if (S.uniform_sky != 0u) {
            out = S.sky.rgb * diffuse_under_uniform_sky(rd, rs, dot(n, e));
            rd = vec3<f32>(0.0);
            light_count = select(0u, S.light_count, max(rs.x, max(rs.y, rs.z)) > 0.0);
        }
        for (var j = 0u; j < light_count; j++) {
            let lp = lights[2u * j].xyz;
            if (dot(n, lp) <= 0.0) {
                continue;
            }
            let local = to_local(u, lp);
            var l = lp;
            if (any(lam != vec2<f32>(1.0))) {
                l = to_view(u, warp_inv(local, lam));
            }
            if (dot(n, l) <= 0.0) {
                continue;
            }
            out += ashikhmin(rd, rs, n, t, l, e) * lights[2u * j + 1u].rgb * jacobian(local, lam);
        }
    } else {
        let ne = max(dot(n, e), 0.0);
        let r = 2.0 * ne * n - e;
        let reflected = env_lookup(to_view(u, warp(to_local(u, r), lam)));
        if (S.kind == 1u) {
            out = (base + (vec3<f32>(1.0) - base) * pow5(1.0 - ne)) * reflected;
        } else {
            let f = S.specular + (1.0 - S.specular) * pow5(1.0 - ne);
            let tr = refract(-e, n, 1.0 / 1.5);
            let refracted = env_lookup(to_view(u, warp(to_local(u, tr), lam)));
            out = f * reflected + (1.0 - f) * base * refracted;
        }
    }
    radiance[i] = vec4<f32>(out, lam.x * lam.y);
}
