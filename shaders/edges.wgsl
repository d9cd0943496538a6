// analysis.edges (Algorithm 1, lines 1-3): silhouette weight ws (Sobel on depth), crease
// weight wc (dihedral angle between neighbouring normals), conductance c = 1 - max(ws, wc),
// the per-pixel diffusion iteration count, and the diffusion state (g0, c, count) with the
// depth gradient g0 = -n.xy / nz.

@group(0) @binding(1) var gbuf: texture_2d<u32>;
@group(0) @binding(2) var<storage, read> importance: array<f32>;
@group(0) @binding(3) var<storage, read_write> edges: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read_write> state: array<vec4<f32>>;

fn texel(x: i32, y: i32) -> vec4<f32> {
    // Clamp to the border: the image edge is not a silhouette.
    let c = clamp(vec2<i32>(x, y), vec2<i32>(0), vec2<i32>(P.size) - 1);
    return bitcast<vec4<f32>>(textureLoad(gbuf, c, 0));
}

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if (id.x >= P.size.x || id.y >= P.size.y) {
        return;
    }
    let x = i32(id.x);
    let y = i32(id.y);
    let i = pixel_index(x, y);
    let t = texel(x, y);
    if (t.w <= 0.0) {
        edges[i] = vec4<f32>(1.0, 0.0, 0.0, 0.0);
        state[i] = vec4<f32>(0.0);
        return;
    }
    var outline = false;
    var min_cos = 1.0;
    var gx = 0.0;
    var gy = 0.0;
    for (var dy = -1; dy <= 1; dy++) {
        for (var dx = -1; dx <= 1; dx++) {
            let q = texel(x + dx, y + dy);
            if (q.w <= 0.0) {
                outline = true;
            }
            min_cos = min(min_cos, dot(q.xyz, t.xyz));
            gx += f32(dx) * sobel_weight(dy) * q.w;
            gy += f32(dy) * sobel_weight(dx) * q.w;
        }
    }
    // Sobel sum / 8 is depth change per pixel; over the pixel's world size it is the slope
    // of the surface against the image plane, independent of model scale and distance.
    let slope = length(vec2<f32>(gx, gy)) / 8.0 / (t.w * P.footprint.x + P.footprint.y);
    let ws = select(smoothstep(P.slope.x, P.slope.y, slope), 1.0, outline);
    let wc = smoothstep(P.angle.x, P.angle.y, acos(clamp(min_cos, -1.0, 1.0)));
    var scale = 1.0;
    if (P.has_importance != 0u) {
        scale = 1.0 - clamp(importance[i], 0.0, 1.0);
    }
    let c = 1.0 - max(ws, wc);
    let count = round(f32(P.iterations) * scale);
    edges[i] = vec4<f32>(ws, wc, c, count);
    state[i] = vec4<f32>(-t.xy / max(t.z, P.nz_min), c, count);
}

// Sobel's smoothing weights 1, 2, 1 across the derivative direction.
fn sobel_weight(d: i32) -> f32 {
    return select(1.0, 2.0, d == 0);
}
