// analysis.diffusion (Algorithm 1, lines 4-6): one explicit Perona-Malik step on the depth
// gradient g, with the conductance c of analysis.edges. The flux between two pixels uses
// min(c_p, c_q), so it is symmetric and nothing crosses a silhouette or crease (c = 0).
// A pixel stops once `step` reaches its own iteration count (the importance map I(p)).
//
// Speed: the step is bound by memory loads. The state is one vec4 per pixel (g, c, count),
// and each invocation walks a block of BW columns down BH rows keeping three rows of it in
// registers, so a pixel costs about 1.25 loads instead of 10.

struct Step {
    index: u32,
}

@group(0) @binding(1) var<storage, read> state_in: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> state_out: array<vec4<f32>>;
@group(1) @binding(0) var<uniform> step: Step;

const BW: i32 = 8;
const BH: i32 = 16;

// Outside the image c = 0, so the flux from there is zero.
fn load(x: i32, y: i32) -> vec4<f32> {
    if (!inside(x, y)) {
        return vec4<f32>(0.0);
    }
    return state_in[pixel_index(x, y)]; // g, c, iteration count
}

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let x0 = i32(id.x) * BW;
    let y0 = i32(id.y) * BH;
    if (x0 >= i32(P.size.x) || y0 >= i32(P.size.y)) {
        return;
    }
    let s = f32(step.index);
    var up: array<vec4<f32>, 8>;
    var cur: array<vec4<f32>, 10>; // with one column of halo on each side
    var dn: array<vec4<f32>, 8>;
    for (var k = 0; k < BW; k++) {
        up[k] = load(x0 + k, y0 - 1);
    }
    for (var k = 0; k < BW + 2; k++) {
        cur[k] = load(x0 + k - 1, y0);
    }
    let y_end = min(y0 + BH, i32(P.size.y));
    for (var y = y0; y < y_end; y++) {
        for (var k = 0; k < BW; k++) {
            dn[k] = load(x0 + k, y + 1);
        }
        for (var k = 0; k < BW; k++) {
            let x = x0 + k;
            if (x < i32(P.size.x)) {
                let p = cur[k + 1];
                var g = p.xy;
                if (s < p.w && p.z > 0.0) {
                    let l = cur[k];
                    let r = cur[k + 2];
                    let sum = min(p.z, l.z) * (l.xy - p.xy) + min(p.z, r.z) * (r.xy - p.xy)
                        + min(p.z, up[k].z) * (up[k].xy - p.xy) + min(p.z, dn[k].z) * (dn[k].xy - p.xy);
                    g = p.xy + 0.25 * sum;
                }
                state_out[pixel_index(x, y)] = vec4<f32>(g, p.zw);
            }
        }
        for (var k = 0; k < BW; k++) {
            up[k] = cur[k + 1];
            cur[k + 1] = dn[k];
        }
        cur[0] = load(x0 - 1, y + 1);
        cur[BW + 1] = load(x0 + BW, y + 1);
    }
}
