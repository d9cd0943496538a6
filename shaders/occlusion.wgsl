// occlusion (Section 6.1): ambient occlusion per pixel, plain or warped, by rays against the
// mesh's BVH traversed with a stack (no ray-query extension, so every backend runs it).
// Mirrors src/occlusion/mod.rs (sampling, origins, the warp test) and src/occlusion/bvh.rs
// (the node layout). warping.wgsl is prepended.

struct Occlusion {
    size: vec2<u32>,        // the G-buffer window
    origin: vec2<u32>,      // where the window starts in the frame
    frame: vec2<u32>,       // the whole frame's size
    k: u32,                 // supersampling
    rays: u32,              // rays per frame pixel
    seed: u32,
    alpha: f32,             // 0: plain
    offset: f32,            // off the surface along n, in pixels at the point's depth
    reach: f32,             // occluders count up to here (f32::MAX: any distance)
    ortho_height: f32,      // 0: perspective
    tan_half: f32,
    footprint: vec2<f32>,   // a pixel's world size at depth d: d * x + y
    world_from_view: array<vec4<f32>, 3>, // columns of a 3x3 rotation
    eye: vec4<f32>,
    first_row: u32,         // the band of rows this dispatch traces starts here
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(0) var<uniform> O: Occlusion;
@group(0) @binding(1) var gbuf: texture_2d<u32>;
@group(0) @binding(2) var<storage, read> curv: array<vec4<f32>>;
// Two texels a node: (min, count) and (max, index), count and index as bits. count 0: an
// inner node whose children are index and index + 1; else the leaf's triangles.
@group(0) @binding(3) var<storage, read> nodes: array<vec4<f32>>;
// Three texels a triangle, in leaf order: v0, e1 = v1 - v0, e2 = v2 - v0.
@group(0) @binding(4) var<storage, read> tris: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read_write> ao: array<f32>;

const TAU: f32 = 6.28318531;
const STACK: u32 = 64u;

fn hash(x: u32) -> u32 {
    let state = x * 747796405u + 2891336453u;
    let word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

fn sample(start: vec2<u32>, i: u32) -> vec2<f32> {
    let s = start + i * vec2<u32>(3242174889u, 2447445414u);
    return vec2<f32>(s >> vec2<u32>(8u)) * (1.0 / 16777216.0);
}

fn cosine_dir(n: vec3<f32>, u: vec2<f32>) -> vec3<f32> {
    let sign = select(1.0, -1.0, (bitcast<u32>(n.z) >> 31u) != 0u); // copysign(1, n.z)
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    let t = vec3<f32>(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x);
    let bt = vec3<f32>(b, sign + n.y * n.y * a, -n.y);
    let r = sqrt(u.x);
    let phi = TAU * u.y;
    return normalize(t * (r * cos(phi)) + bt * (r * sin(phi)) + n * sqrt(max(1.0 - u.x, 0.0)));
}

fn view_point(p: vec2<u32>, depth: f32) -> vec3<f32> {
    let w = f32(O.frame.x);
    let h = f32(O.frame.y);
    let ndc = vec2<f32>((f32(p.x) + 0.5) / w * 2.0 - 1.0, 1.0 - (f32(p.y) + 0.5) / h * 2.0);
    if (O.ortho_height > 0.0) {
        let half = 0.5 * O.ortho_height;
        return vec3<f32>(ndc.x * half * w / h, ndc.y * half, -depth);
    }
    return vec3<f32>(ndc.x * O.tan_half * w / h, ndc.y * O.tan_half, -1.0) * depth;
}

// Slab test: whether the ray enters node j's box before `reach`.
fn enters(j: u32, o: vec3<f32>, inv: vec3<f32>, reach: f32) -> bool {
    let t0 = (nodes[2u * j].xyz - o) * inv;
    let t1 = (nodes[2u * j + 1u].xyz - o) * inv;
    let lo = max(max(min(t0.x, t1.x), min(t0.y, t1.y)), max(min(t0.z, t1.z), 0.0));
    let hi = min(min(max(t0.x, t1.x), max(t0.y, t1.y)), min(max(t0.z, t1.z), reach));
    return lo <= hi;
}

// Möller–Trumbore, either side: whether the ray hits triangle j in (0, reach).
fn hits(j: u32, o: vec3<f32>, d: vec3<f32>, reach: f32) -> bool {
    let v0 = tris[3u * j].xyz;
    let e1 = tris[3u * j + 1u].xyz;
    let e2 = tris[3u * j + 2u].xyz;
    let p = cross(d, e2);
    let det = dot(e1, p);
    if (abs(det) < 1e-20) {
        return false;
    }
    let f = 1.0 / det;
    let s = o - v0;
    let u = f * dot(s, p);
    if (u < 0.0 || u > 1.0) {
        return false;
    }
    let q = cross(s, e1);
    let v = f * dot(d, q);
    if (v < 0.0 || u + v > 1.0) {
        return false;
    }
    let t = f * dot(e2, q);
    return t > 0.0 && t < reach;
}

// 1/d with components nearer zero than 1e-20 taken as ±1e-20 (bvh.rs's safe_recip): no
// 0 * inf in the slab test.
fn safe_recip(d: vec3<f32>) -> vec3<f32> {
    let tiny = select(vec3<f32>(-1e-20), vec3<f32>(1e-20), d >= vec3<f32>(0.0));
    return 1.0 / select(d, tiny, abs(d) < vec3<f32>(1e-20));
}

// Any hit along the ray within reach.
fn occluded(o: vec3<f32>, d: vec3<f32>) -> bool {
    let inv = safe_recip(d);
    var stack: array<u32, STACK>;
    var top = 1u;
    stack[0] = 0u;
    while (top > 0u) {
        top -= 1u;
        let j = stack[top];
        if (!enters(j, o, inv, O.reach)) {
            continue;
        }
        let count = bitcast<u32>(nodes[2u * j].w);
        let index = bitcast<u32>(nodes[2u * j + 1u].w);
        if (count == 0u) {
            // GpuBvh::upload refuses a tree deeper than the stack, so two more fit.
            stack[top] = index;
            stack[top + 1u] = index + 1u;
            top += 2u;
            continue;
        }
        for (var t = index; t < index + count; t++) {
            if (hits(t, o, d, O.reach)) {
                return true;
            }
        }
    }
    return false;
}

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let at = vec2<u32>(id.x, id.y + O.first_row);
    if (at.x >= O.size.x || at.y >= O.size.y) {
        return;
    }
    let i = at.y * O.size.x + at.x;
    let g = bitcast<vec4<f32>>(textureLoad(gbuf, vec2<i32>(at), 0));
    if (g.w <= 0.0) {
        ao[i] = 1.0;
        return;
    }
    let n = g.xyz;
    let p = at + O.origin;
    let m = mat3x3<f32>(O.world_from_view[0].xyz, O.world_from_view[1].xyz, O.world_from_view[2].xyz);
    let offset = O.offset * (g.w * O.footprint.x + O.footprint.y) + 4.0 * 1.1920929e-7 * g.w;
    let o = O.eye.xyz + m * (view_point(p, g.w) + n * offset);
    let px = p / vec2<u32>(O.k);
    let a = hash(px.x ^ hash(px.y ^ hash(O.seed)));
    let start = vec2<u32>(a, hash(a));
    let first = (p.y % O.k) * O.k + p.x % O.k;
    let step = O.k * O.k;
    let k = curv[i];
    let lam = vec2<f32>(lambda(O.alpha, k.x), lambda(O.alpha, k.y));
    var open = 0u;
    for (var r = 0u; r < O.rays; r++) {
        let l = cosine_dir(n, sample(start, first + r * step));
        if (any(lam != vec2<f32>(1.0)) && dot(n, to_view(k.zw, warp(to_local(k.zw, l), lam))) <= 0.0) {
            continue;
        }
        if (!occluded(o, m * l)) {
            open += 1u;
        }
    }
    ao[i] = f32(open) / f32(O.rays);
}
