// The window's compositor: copies a texture 1:1 into the viewport (the 3D view, then the UI
// over it with premultiplied alpha), or clears the scissored rectangles of the UI texture.
// One triangle covers the viewport; texels are loaded at the pixel's own position in the
// texture, not filtered, so the copy is exact.

@group(0) @binding(0) var source: texture_2d<f32>;

struct VertexOutput {
    @builtin(position) position: vec4<f32>,
    // 0..1 across the viewport.
    @location(0) uv: vec2<f32>,
};

@vertex
fn vs_main(@builtin(vertex_index) i: u32) -> VertexOutput {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    var out: VertexOutput;
    out.position = vec4<f32>(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0, 0.0, 1.0);
    out.uv = uv;
    return out;
}

@fragment
fn fs_copy(in: VertexOutput) -> @location(0) vec4<f32> {
    let size = vec2<f32>(textureDimensions(source));
    let texel = min(vec2<i32>(in.uv * size), vec2<i32>(size) - vec2<i32>(1));
    return textureLoad(source, texel, 0);
}

@fragment
fn fs_clear() -> @location(0) vec4<f32> {
    return vec4<f32>(0.0);
}
