// jetflex composite shader: lays the multisampled pass's resolved image (solids, trail, plumes,
// premultiplied, over a transparent clear) over the single-sampled ground pass's image, one
// texel per pixel, with premultiplied-alpha blending. A full-screen triangle, no vertex buffer,
// drawn with the viewport on the region of the frame the image covers. The live window draws its
// composite on a surface that cannot be copied into with it too (origin 0, no blending).

@group(0) @binding(0) var overlay: texture_2d<f32>;
// xy: the frame pixel of the image's texel (0, 0).
@group(0) @binding(1) var<uniform> origin: vec4<i32>;

@vertex
fn vs_fullscreen(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    // (-1, -1), (3, -1), (-1, 3): covers the whole viewport.
    let x = f32((i << 1u) & 2u) * 2.0 - 1.0;
    let y = f32(i & 2u) * 2.0 - 1.0;
    return vec4<f32>(x, y, 0.0, 1.0);
}

@fragment
fn fs_composite(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    return textureLoad(overlay, vec2<i32>(floor(p.xy)) - origin.xy, 0);
}
