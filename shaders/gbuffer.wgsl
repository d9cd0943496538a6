// gbuffer: rasterizes the mesh into view-space unit normals and linear view depth,
// packed bit-exact as f32 into an Rgba32Uint target (float32 targets are not renderable on
// every backend, and 16-bit floats are too coarse for the depth gradient).
// Cleared texels are all zero: depth 0 means "no surface". A second target holds the linear
// base colour (albedo) in Rgba16Float.

struct Camera {
    view: mat4x4<f32>,
    proj: mat4x4<f32>,
}

@group(0) @binding(0) var<uniform> cam: Camera;

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) normal: vec3<f32>,
    @location(1) pos: vec3<f32>,
    @location(2) color: vec3<f32>,
}

struct FsOut {
    @location(0) gbuf: vec4<u32>,
    @location(1) albedo: vec4<f32>,
}

@vertex
fn vs_main(@location(0) position: vec3<f32>, @location(1) normal: vec3<f32>, @location(2) color: vec3<f32>) -> VsOut {
    let p = cam.view * vec4<f32>(position, 1.0);
    var out: VsOut;
    out.clip = cam.proj * p;
    // The view transform is rigid, so it also maps normals.
    out.normal = (cam.view * vec4<f32>(normal, 0.0)).xyz;
    out.pos = p.xyz;
    out.color = color;
    return out;
}

@fragment
fn fs_main(in: VsOut) -> FsOut {
    // Two-sided, and blind to the mesh's winding (OBJ files often have it inverted or mixed):
    // the triangle's own plane, from screen derivatives, faces the camera wherever it is
    // visible, and the shading normal is turned to the same side.
    let to_camera = select(vec3<f32>(0.0, 0.0, 1.0), -in.pos, cam.proj[2][3] != 0.0);
    var plane = cross(dpdx(in.pos), dpdy(in.pos));
    plane = select(plane, -plane, dot(plane, to_camera) < 0.0);
    var n = normalize(in.normal);
    n = select(n, -n, dot(n, plane) < 0.0);
    var out: FsOut;
    out.gbuf = bitcast<vec4<u32>>(vec4<f32>(n, -in.pos.z));
    out.albedo = vec4<f32>(in.color, 1.0);
    return out;
}

// The clear of a scratch block's scissor ([`GBufferPass::render_window`]): a triangle over
// the whole frame on the far plane writes what a cleared target holds (zeros, depth 1), so
// a draw clears only the pixels it is kept to, not the whole block.
@vertex
fn vs_clear(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let corner = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(corner * 4.0 - 1.0, 1.0, 1.0);
}

@fragment
fn fs_clear() -> FsOut {
    return FsOut(vec4<u32>(0u), vec4<f32>(0.0));
}
