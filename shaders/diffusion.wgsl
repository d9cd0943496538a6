// analysis.diffusion (Algorithm 1, lines 4-6): one explicit Perona-Malik step on the depth
// gradient g, with the conductance c of analysis.edges. The flux between two pixels uses
// min(c_p, c_q), so it is symmetric and nothing crosses a silhouette or crease (c = 0).
// A pixel stops once `step` reaches its own iteration count (the importance map I(p)).

struct Step {
    index: u32,
}

@group(0) @binding(1) var<storage, read> edges: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> g_in: array<vec2<f32>>;
@group(0) @binding(3) var<storage, read_write> g_out: array<vec2<f32>>;
@group(1) @binding(0) var<uniform> step: Step;

fn flux(x: i32, y: i32, cp: f32, gp: vec2<f32>) -> vec2<f32> {
    if (!inside(x, y)) {
        return vec2<f32>(0.0);
    }
    let j = pixel_index(x, y);
    return min(cp, edges[j].z) * (g_in[j] - gp);
}

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if (id.x >= P.size.x || id.y >= P.size.y) {
        return;
    }
    let x = i32(id.x);
    let y = i32(id.y);
    let i = pixel_index(x, y);
    let e = edges[i];
    let gp = g_in[i];
    if (f32(step.index) >= e.w || e.z <= 0.0) {
        g_out[i] = gp;
        return;
    }
    let sum = flux(x - 1, y, e.z, gp) + flux(x + 1, y, e.z, gp) + flux(x, y - 1, e.z, gp) + flux(x, y + 1, e.z, gp);
    g_out[i] = gp + 0.25 * sum;
}
