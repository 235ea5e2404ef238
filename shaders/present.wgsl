// jetflex present shader (the live window, src/view/shell.rs): puts the window's composite (the
// panel as egui last painted it, the 3D view copied in) on a surface that cannot be copied
// into, one texel per pixel. A full-screen triangle, no vertex buffer. Where the surface can be
// a copy's destination (Vulkan, as lavapipe's is) the composite is copied instead and this
// shader is not used.

@group(0) @binding(0) var composite: texture_2d<f32>;

@vertex
fn vs_fullscreen(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    // (-1, -1), (3, -1), (-1, 3): covers the whole viewport.
    let x = f32((i << 1u) & 2u) * 2.0 - 1.0;
    let y = f32(i & 2u) * 2.0 - 1.0;
    return vec4<f32>(x, y, 0.0, 1.0);
}

@fragment
fn fs_present(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    return textureLoad(composite, vec2<i32>(floor(p.xy)), 0);
}
