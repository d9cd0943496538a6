// stylize.quantize (Winnemöller, Olsen and Gooch 2006): CIELab, iterated separable
// bilateral abstraction, DoG edges and soft luminance quantization. One file, four entry
// points; every pass reads `src`, writes `dst`, and `combine` also reads the DoG blurs in
// `aux`. Pixels are (L, a, b, alpha) in the passes, linear RGB + alpha at both ends.

struct Q {
    size: vec2<u32>,
    axis: u32,          // 0: along x, 1: along y
    radius: i32,
    sigma_d: f32,       // bilateral: spatial sigma, pixels
    sigma_r: f32,       // bilateral: range sigma, Lab units
    sigma_e: f32,       // DoG: inner sigma (outer is sqrt(1.6) times it)
    levels: f32,        // quantization bins over L in [0, 100]
    phi_lo: f32,        // sharpness in flat regions
    phi_hi: f32,        // sharpness at luminance edges
    grad_scale: f32,    // |grad L| (per pixel) at which phi reaches phi_hi
    tau: f32,
    phi_e: f32,
    dog: u32,
    _pad0: u32,
    _pad1: u32,
}

@group(0) @binding(0) var<uniform> P: Q;
@group(0) @binding(1) var<storage, read> src: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> dst: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> aux: array<vec4<f32>>;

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
    let c = src[i];
    dst[i] = vec4<f32>(rgb_to_lab(c.rgb), c.a);
}

// One direction of the separable bilateral filter on Lab.
@compute @workgroup_size(8, 8)
fn bilateral(@builtin(global_invocation_id) id: vec3<u32>) {
    if (id.x >= P.size.x || id.y >= P.size.y) {
        return;
    }
    let p = vec2<i32>(id.xy);
    let c = src[index(p.x, p.y)];
    var sum = vec3<f32>(0.0);
    var weight = 0.0;
    for (var k = -P.radius; k <= P.radius; k++) {
        let q = p + along(k);
        let s = src[index(q.x, q.y)];
        let d = s.xyz - c.xyz;
        let w = exp(-f32(k * k) / (2.0 * P.sigma_d * P.sigma_d) - dot(d, d) / (2.0 * P.sigma_r * P.sigma_r));
        sum += w * s.xyz;
        weight += w;
    }
    dst[id.y * P.size.x + id.x] = vec4<f32>(sum / weight, c.w);
}

// One direction of the two Gaussian blurs of L for the DoG: x = S(σe), y = S(√1.6 σe).
// The first pass reads L from src.x, the second the pair from src.xy.
@compute @workgroup_size(8, 8)
fn blur(@builtin(global_invocation_id) id: vec3<u32>) {
    if (id.x >= P.size.x || id.y >= P.size.y) {
        return;
    }
    let p = vec2<i32>(id.xy);
    let se = P.sigma_e;
    let sr = sqrt(1.6) * se;
    var sum = vec2<f32>(0.0);
    var weight = vec2<f32>(0.0);
    for (var k = -P.radius; k <= P.radius; k++) {
        let q = p + along(k);
        let s = src[index(q.x, q.y)];
        let v = select(s.xy, s.xx, P.axis == 0u);
        let w = vec2<f32>(exp(-f32(k * k) / (2.0 * se * se)), exp(-f32(k * k) / (2.0 * sr * sr)));
        sum += w * v;
        weight += w;
    }
    dst[id.y * P.size.x + id.x] = vec4<f32>(sum / weight, 0.0, 0.0);
}

// Soft quantization of L (sharpness adapted to the luminance gradient), DoG edges, to RGB.
@compute @workgroup_size(8, 8)
fn combine(@builtin(global_invocation_id) id: vec3<u32>) {
    if (id.x >= P.size.x || id.y >= P.size.y) {
        return;
    }
    let p = vec2<i32>(id.xy);
    let c = src[index(p.x, p.y)];
    let gx = src[index(p.x + 1, p.y)].x - src[index(p.x - 1, p.y)].x;
    let gy = src[index(p.x, p.y + 1)].x - src[index(p.x, p.y - 1)].x;
    let grad = 0.5 * length(vec2<f32>(gx, gy));
    let phi = mix(P.phi_lo, P.phi_hi, clamp(grad / P.grad_scale, 0.0, 1.0));
    let dq = 100.0 / P.levels;
    let qn = floor(c.x / dq + 0.5) * dq;
    var l = qn + 0.5 * dq * tanh(phi * (c.x - qn));
    if (P.dog != 0u) {
        let s = aux[id.y * P.size.x + id.x];
        let diff = s.x - P.tau * s.y;
        l *= select(1.0 + tanh(P.phi_e * diff), 1.0, diff > 0.0);
    }
    dst[id.y * P.size.x + id.x] = vec4<f32>(max(lab_to_rgb(vec3<f32>(l, c.y, c.z)), vec3<f32>(0.0)), c.w);
}
