// gbuffer: rasterizes the mesh into view-space unit normals and linear view depth,
// packed bit-exact as f32 into an Rgba32Uint target (float32 targets are not renderable on
// every backend, and 16-bit floats are too coarse for the depth gradient).
// Cleared texels are all zero: depth 0 means "no surface".

struct Camera {
    view: mat4x4<f32>,
    proj: mat4x4<f32>,
}

@group(0) @binding(0) var<uniform> cam: Camera;

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) normal: vec3<f32>,
    @location(1) pos: vec3<f32>,
}

@vertex
fn vs_main(@location(0) position: vec3<f32>, @location(1) normal: vec3<f32>) -> VsOut {
    let p = cam.view * vec4<f32>(position, 1.0);
    var out: VsOut;
    out.clip = cam.proj * p;
    // The view transform is rigid, so it also maps normals.
    out.normal = (cam.view * vec4<f32>(normal, 0.0)).xyz;
    out.pos = p.xyz;
    return out;
}

@fragment
fn fs_main(in: VsOut, @builtin(front_facing) front: bool) -> @location(0) vec4<u32> {
    // Two-sided: the inside of an open mesh faces the camera too.
    var n = normalize(in.normal);
    if (!front) {
        n = -n;
    }
    return bitcast<vec4<u32>>(vec4<f32>(n, -in.pos.z));
}
