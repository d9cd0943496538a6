// stylize.contrast: Eq. 3, L'γ = (λu λv)^γ L' (Section 6.2). λu·λv comes from the shading
// pass in w; where κu = κv = 0 it is 1 and the radiance is unchanged.

struct Contrast {
    count: u32,
    gamma: f32,
    _pad: vec2<u32>,         // the Rust block is 16 bytes (the smallest uniform binding)
}

@group(0) @binding(0) var<uniform> C: Contrast;
@group(0) @binding(1) var<storage, read_write> radiance: array<vec4<f32>>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3<u32>, @builtin(num_workgroups) n: vec3<u32>) {
    let i = id.y * n.x * 64u + id.x;
    if (i >= C.count) {
        return;
    }
    let r = radiance[i];
    radiance[i] = vec4<f32>(r.rgb * pow(r.w, C.gamma), r.w);
}
