// The window's compositor: copies a texture 1:1 into the viewport (the 3D view, then the UI
// over it with premultiplied alpha), or clears the scissored rectangles of the UI texture.
// One triangle covers the viewport; texels are loaded at the pixel's own position in the
// texture, not filtered, so the copy is exact (from an sRGB view, decoded and encoded again,
// to within rounding).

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

// The source's texel at this pixel.
fn texel_at(uv: vec2<f32>) -> vec4<f32> {
    let size = vec2<f32>(textureDimensions(source));
    let texel = min(vec2<i32>(uv * size), vec2<i32>(size) - vec2<i32>(1));
    return textureLoad(source, texel, 0);
}

@fragment
fn fs_copy(in: VertexOutput) -> @location(0) vec4<f32> {
    return texel_at(in.uv);
}

// sRGB encoding of a linear value (IEC 61966-2-1).
fn encode(c: f32) -> f32 {
    return select(1.055 * pow(c, 1.0 / 2.4) - 0.055, 12.92 * c, c <= 0.0031308);
}

// As fs_copy, from a texture sampled through an sRGB view (which decodes it to linear): encoded
// again, so that the texture's own bytes are written to a target viewed without encoding.
@fragment
fn fs_copy_srgb(in: VertexOutput) -> @location(0) vec4<f32> {
    let c = texel_at(in.uv);
    return vec4<f32>(encode(c.r), encode(c.g), encode(c.b), c.a);
}

@fragment
fn fs_clear() -> @location(0) vec4<f32> {
    return vec4<f32>(0.0);
}
