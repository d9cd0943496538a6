// stylize.quantize (Winnemöller, Olsen and Gooch 2006): CIELab, iterated separable
// bilateral abstraction, DoG edges and soft luminance quantization.
//
// Memory traffic, not arithmetic, bounds these passes on software adapters, so pictures
// travel as packed sRGB8 (4 bytes a pixel), Lab lives in two planes (L, and a b) that each
// pass reads only as needed, the DoG's first blur direction keeps just its pair of sums,
// and the second direction is fused into `combine`:
//   to_lab:    rgba8 → L, ab
//   bilateral: L, ab → L, ab      (one direction per dispatch, iterated)
//   blur:      L → (S(σe), S(√1.6 σe)) along x
//   combine:   blur along y, soft quantization, DoG, Lab → rgba8

struct Q {
    size: vec2<u32>,
    axis: u32,          // 0: along x, 1: along y
    radius: i32,
    sigma_r: f32,       // bilateral: range sigma, Lab units
    levels: f32,        // quantization bins over L in [0, 100]
    phi_lo: f32,        // sharpness in flat regions
    phi_hi: f32,        // sharpness at luminance edges
    grad_scale: f32,    // |grad L| (per pixel) at which phi reaches phi_hi
    tau: f32,
    phi_e: f32,
    dog: u32,
    dog_radius: i32,    // combine: radius of the DoG's y blur
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
    // Per offset k + MAX_RADIUS: the DoG's two normalised Gaussian weights (x, y) and the
    // bilateral's spatial weight (z), tabled on the CPU so no tap evaluates exp for them.
    taps: array<vec4<f32>, 81>,
}

const MAX_RADIUS: i32 = 40;

@group(0) @binding(0) var<uniform> P: Q;
@group(0) @binding(1) var<storage, read> rgba8: array<u32>;            // input picture, sRGB8
@group(0) @binding(2) var<storage, read> l_in: array<f32>;
@group(0) @binding(3) var<storage, read> ab_in: array<vec2<f32>>;
@group(0) @binding(4) var<storage, read_write> l_out: array<f32>;
@group(0) @binding(5) var<storage, read_write> ab_out: array<vec2<f32>>;
@group(0) @binding(6) var<storage, read_write> pair: array<vec2<f32>>;  // blur: out; combine: in
@group(0) @binding(7) var<storage, read_write> out8: array<u32>;        // output picture, sRGB8
@group(0) @binding(8) var<storage, read> srgb_lut: array<f32, 256>;    // sRGB8 → linear

fn lab_f(t: f32) -> f32 {
    let d = 6.0 / 29.0;
    return select(t / (3.0 * d * d) + 4.0 / 29.0, pow(max(t, 0.0), 1.0 / 3.0), t > d * d * d);
}

fn lab_finv(t: f32) -> f32 {
    let d = 6.0 / 29.0;
    return select(3.0 * d * d * (t - 4.0 / 29.0), t * t * t, t > d);
}

fn rgb_to_lab(c: vec3<f32>) -> vec3<f32> {
    let x = (0.4124564 * c.r + 0.3575761 * c.g + 0.1804375 * c.b) / 0.95047;
    let y = 0.2126729 * c.r + 0.7151522 * c.g + 0.0721750 * c.b;
    let z = (0.0193339 * c.r + 0.1191920 * c.g + 0.9503041 * c.b) / 1.08883;
    let fy = lab_f(y);
    return vec3<f32>(116.0 * fy - 16.0, 500.0 * (lab_f(x) - fy), 200.0 * (fy - lab_f(z)));
}

fn lab_to_rgb(l: vec3<f32>) -> vec3<f32> {
    let fy = (l.x + 16.0) / 116.0;
    let x = lab_finv(fy + l.y / 500.0) * 0.95047;
    let y = lab_finv(fy);
    let z = lab_finv(fy - l.z / 200.0) * 1.08883;
    return vec3<f32>(
        3.2404542 * x - 1.5371385 * y - 0.4985314 * z,
        -0.9692660 * x + 1.8760108 * y + 0.0415560 * z,
        0.0556434 * x - 0.2040259 * y + 1.0572252 * z,
    );
}

fn to_srgb(v: f32) -> f32 {
    let c = clamp(v, 0.0, 1.0);
    return select(1.055 * pow(c, 1.0 / 2.4) - 0.055, 12.92 * c, c <= 0.0031308);
}

fn index(x: i32, y: i32) -> u32 {
    let c = clamp(vec2<i32>(x, y), vec2<i32>(0), vec2<i32>(P.size) - 1);
    return u32(c.y) * P.size.x + u32(c.x);
}

fn along(k: i32) -> vec2<i32> {
    return select(vec2<i32>(0, k), vec2<i32>(k, 0), P.axis == 0u);
}

@compute @workgroup_size(8, 8)
fn to_lab(@builtin(global_invocation_id) id: vec3<u32>) {
    if (id.x >= P.size.x || id.y >= P.size.y) {
        return;
    }
    let i = id.y * P.size.x + id.x;
    let px = rgba8[i];
    let c = vec3<f32>(srgb_lut[px & 255u], srgb_lut[(px >> 8u) & 255u], srgb_lut[(px >> 16u) & 255u]);
    let lab = rgb_to_lab(c);
    l_out[i] = lab.x;
    ab_out[i] = lab.yz;
}

// One direction of the separable bilateral filter on Lab.
@compute @workgroup_size(8, 8)
fn bilateral(@builtin(global_invocation_id) id: vec3<u32>) {
    if (id.x >= P.size.x || id.y >= P.size.y) {
        return;
    }
    let p = vec2<i32>(id.xy);
    let ic = index(p.x, p.y);
    let c = vec3<f32>(l_in[ic], ab_in[ic]);
    var sum = vec3<f32>(0.0);
    var weight = 0.0;
    for (var k = -P.radius; k <= P.radius; k++) {
        let q = p + along(k);
        let j = index(q.x, q.y);
        let s = vec3<f32>(l_in[j], ab_in[j]);
        let d = s - c;
        let w = P.taps[k + MAX_RADIUS].z * exp(-dot(d, d) / (2.0 * P.sigma_r * P.sigma_r));
        sum += w * s;
        weight += w;
    }
    let i = id.y * P.size.x + id.x;
    let v = sum / weight;
    l_out[i] = v.x;
    ab_out[i] = v.yz;
}

// The DoG's two Gaussian blurs of L along x: S(σe), S(√1.6 σe).
@compute @workgroup_size(8, 8)
fn blur(@builtin(global_invocation_id) id: vec3<u32>) {
    if (id.x >= P.size.x || id.y >= P.size.y) {
        return;
    }
    let p = vec2<i32>(id.xy);
    var sum = vec2<f32>(0.0);
    for (var k = -P.radius; k <= P.radius; k++) {
        sum += P.taps[k + MAX_RADIUS].xy * l_in[index(p.x + k, p.y)];
    }
    pair[id.y * P.size.x + id.x] = sum;
}

// The DoG's blurs along y, soft quantization of L (sharpness adapted to the luminance
// gradient), DoG edges, back to sRGB8.
@compute @workgroup_size(8, 8)
fn combine(@builtin(global_invocation_id) id: vec3<u32>) {
    if (id.x >= P.size.x || id.y >= P.size.y) {
        return;
    }
    let p = vec2<i32>(id.xy);
    let i = id.y * P.size.x + id.x;
    let lc = l_in[i];
    let gx = l_in[index(p.x + 1, p.y)] - l_in[index(p.x - 1, p.y)];
    let gy = l_in[index(p.x, p.y + 1)] - l_in[index(p.x, p.y - 1)];
    let grad = 0.5 * length(vec2<f32>(gx, gy));
    let phi = mix(P.phi_lo, P.phi_hi, clamp(grad / P.grad_scale, 0.0, 1.0));
    let dq = 100.0 / P.levels;
    let qn = floor(lc / dq + 0.5) * dq;
    var l = qn + 0.5 * dq * tanh(phi * (lc - qn));
    if (P.dog != 0u) {
        var s = vec2<f32>(0.0);
        for (var k = -P.dog_radius; k <= P.dog_radius; k++) {
            s += P.taps[k + MAX_RADIUS].xy * pair[index(p.x, p.y + k)];
        }
        let diff = s.x - P.tau * s.y;
        l *= select(1.0 + tanh(P.phi_e * diff), 1.0, diff > 0.0);
    }
    let rgb = lab_to_rgb(vec3<f32>(l, ab_in[i]));
    let q = vec3<u32>(round(vec3<f32>(to_srgb(rgb.r), to_srgb(rgb.g), to_srgb(rgb.b)) * 255.0));
    out8[i] = q.r | (q.g << 8u) | (q.b << 16u) | (rgba8[i] & 0xff000000u);
}
