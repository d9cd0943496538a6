// analysis.hessian (Algorithm 1, line 7): H = Sobel of the diffused gradient g, per image
// height, symmetrised, blended to zero by the smallest conductance of the 3x3 stencil
// (curvature is undefined where the stencil touches a silhouette or crease), then its
// eigen-decomposition: ku >= kv and the unit direction u of ku (view space, y up).

@group(0) @binding(1) var<storage, read> state: array<vec4<f32>>; // g, c, count
@group(0) @binding(2) var<storage, read_write> curv: array<vec4<f32>>;

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if (id.x >= P.size.x || id.y >= P.size.y) {
        return;
    }
    let x = i32(id.x);
    let y = i32(id.y);
    var c_min = 1.0;
    var d_col = vec2<f32>(0.0); // Sobel along the columns (+x)
    var d_row = vec2<f32>(0.0); // Sobel along the rows (down)
    for (var dy = -1; dy <= 1; dy++) {
        for (var dx = -1; dx <= 1; dx++) {
            let cx = clamp(x + dx, 0, i32(P.size.x) - 1);
            let cy = clamp(y + dy, 0, i32(P.size.y) - 1);
            let j = pixel_index(cx, cy);
            let st = state[j];
            c_min = min(c_min, st.z);
            let q = st.xy;
            d_col += f32(dx) * select(1.0, 2.0, dy == 0) * q;
            d_row += f32(dy) * select(1.0, 2.0, dx == 0) * q;
        }
    }
    let gx = d_col * P.per_height;
    let gy = -d_row * P.per_height; // rows run down, y runs up
    let hxx = gx.x * c_min;
    let hyy = gy.y * c_min;
    let hxy = 0.5 * (gy.x + gx.y) * c_min;
    let m = 0.5 * (hxx + hyy);
    let r = length(vec2<f32>(0.5 * (hxx - hyy), hxy));
    let theta = 0.5 * atan2(2.0 * hxy, hxx - hyy);
    curv[pixel_index(x, y)] = vec4<f32>(m + r, m - r, cos(theta), sin(theta));
}
