// Lit, flat-shaded triangles (plates, Kresling panels, feet, bellows, ghost, the scale bar).

struct Frame {
    view_proj: mat4x4<f32>,
    eye: vec4<f32>,
    // xyz: direction towards the light; w: ambient share.
    light: vec4<f32>,
};

@group(0) @binding(0) var<uniform> frame: Frame;

struct VsIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) color: vec4<f32>,
};

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) normal: vec3<f32>,
    @location(1) color: vec4<f32>,
};

@vertex
fn vs_main(v: VsIn) -> VsOut {
    var out: VsOut;
    out.clip = frame.view_proj * vec4<f32>(v.position, 1.0);
    out.normal = v.normal;
    out.color = v.color;
    return out;
}

@fragment
fn fs_main(in: VsOut) -> @location(0) vec4<f32> {
    let n = normalize(in.normal);
    let l = normalize(frame.light.xyz);
    // Two-sided: a thin paper panel is lit from whichever side faces the light.
    let diffuse = abs(dot(n, l));
    let ambient = frame.light.w;
    let rgb = in.color.rgb * (ambient + (1.0 - ambient) * diffuse);
    return vec4<f32>(rgb, in.color.a);
}
