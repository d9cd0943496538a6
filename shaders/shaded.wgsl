// view.shaded: radiance to the sRGB8 picture on the GPU, for frames that stay on the device
// (the viewer on a real GPU). The CPU twin is view::shaded::render then view::downsample:
// tone map and encode each sample to sRGB8 (the background where the G-buffer has no
// surface), then average K x K samples in linear light, weighted by alpha.

struct Shaded {
    width: u32,              // the picture's size (the samples are K times larger)
    height: u32,
    k: u32,
    tonemap: u32,            // 0 filmic, 1 clamp
    background: vec4<f32>,   // sRGB8 levels, alpha in 0..255
    premultiplied: u32,      // 1: colour times alpha in sRGB8 levels, as egui blends
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(0) var<uniform> S: Shaded;
@group(0) @binding(1) var gbuf: texture_2d<u32>;
@group(0) @binding(2) var<storage, read> radiance: array<vec4<f32>>;
@group(0) @binding(3) var picture: texture_storage_2d<rgba8unorm, write>;

fn tonemapped(x: f32) -> f32 {
    let v = max(x, 0.0);
    if (S.tonemap == 1u) {
        return min(v, 1.0);
    }
    return clamp(v * (2.51 * v + 0.03) / (v * (2.43 * v + 0.59) + 0.14), 0.0, 1.0);
}

fn encoded(v: f32) -> f32 {
    let c = clamp(v, 0.0, 1.0);
    if (c <= 0.0031308) {
        return c * 12.92;
    }
    return 1.055 * pow(c, 1.0 / 2.4) - 0.055;
}

fn decoded(s: f32) -> f32 {
    if (s <= 0.04045) {
        return s / 12.92;
    }
    return pow((s + 0.055) / 1.055, 2.4);
}

// One level of 0..255, as to_srgb8 rounds.
fn level(v: f32) -> f32 {
    return floor(encoded(v) * 255.0 + 0.5);
}

// A sample's sRGB8 levels and alpha (0..255).
fn sample(p: vec2<u32>) -> vec4<f32> {
    let g = bitcast<vec4<f32>>(textureLoad(gbuf, vec2<i32>(p), 0));
    if (g.w <= 0.0) {
        return S.background;
    }
    let c = radiance[p.y * S.width * S.k + p.x].rgb;
    return vec4<f32>(level(tonemapped(c.r)), level(tonemapped(c.g)), level(tonemapped(c.b)), 255.0);
}

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if (id.x >= S.width || id.y >= S.height) {
        return;
    }
    var out: vec4<f32>;
    if (S.k == 1u) {
        out = sample(id.xy);
    } else {
        var sum = vec4<f32>(0.0);
        for (var dy = 0u; dy < S.k; dy++) {
            for (var dx = 0u; dx < S.k; dx++) {
                let s = sample(id.xy * S.k + vec2<u32>(dx, dy));
                let a = s.w / 255.0;
                sum += vec4<f32>(decoded(s.r / 255.0) * a, decoded(s.g / 255.0) * a, decoded(s.b / 255.0) * a, a);
            }
        }
        let n = f32(S.k * S.k);
        let a = sum.w / n;
        var rgb = vec3<f32>(0.0);
        if (a > 0.0) {
            rgb = vec3<f32>(level(sum.r / n / a), level(sum.g / n / a), level(sum.b / n / a));
        }
        out = vec4<f32>(rgb, floor(a * 255.0 + 0.5));
    }
    if (S.premultiplied == 1u) {
        // On the encoded levels, as egui premultiplies its own pictures (it blends in sRGB).
        out = vec4<f32>(floor(out.rgb * (out.w / 255.0) + 0.5), out.w);
    }
    textureStore(picture, vec2<i32>(id.xy), out / 255.0);
}
