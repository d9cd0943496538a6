// Shared by the analysis passes (edges, diffusion, hessian). Prepended to each of them.
// Pixel buffers are row-major with row 0 at the top; vectors are in view space (y up),
// so a derivative along +y is minus the derivative along the row index.

struct Params {
    size: vec2<u32>,        // width, height in pixels
    iterations: u32,        // diffusion iterations at full scale
    has_importance: u32,    // 1: read importance[], else uniform
    footprint: vec2<f32>,   // world size of a pixel at depth d: d * x + y
    slope: vec2<f32>,       // ws dead zone: depth slope where ws starts, and reaches 1
    angle: vec2<f32>,       // wc dead zone: dihedral angle (radians) where wc starts, and reaches 1
    nz_min: f32,            // guard for g0 = -n.xy / nz near silhouettes
    per_height: f32,        // image height in pixels / 8: Sobel sum -> derivative per image height
}

@group(0) @binding(0) var<uniform> P: Params;

fn pixel_index(x: i32, y: i32) -> u32 {
    return u32(y) * P.size.x + u32(x);
}

fn inside(x: i32, y: i32) -> bool {
    return x >= 0 && y >= 0 && x < i32(P.size.x) && y < i32(P.size.y);
}
