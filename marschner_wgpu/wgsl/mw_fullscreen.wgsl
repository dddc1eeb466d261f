// requires:
//
// mw_fullscreen.wgsl — the fullscreen triangle of the image passes (entry_tonemap.wgsl,
// entry_oit_composite.wgsl): one triangle covering the viewport, drawn with 3 vertices and no
// vertex buffer, so that every pixel runs its fragment shader exactly once (no diagonal seam).
//
// References: none (the standard fullscreen-triangle construction).
//
// Vertices, clip space (z = 0, w = 1), from the vertex index i ∈ {0, 1, 2}:
//   x = 4·(i & 1) − 1,  y = 4·(i >> 1) − 1   →   (−1, −1), (3, −1), (−1, 3).
// The viewport [−1, 1]² lies inside; the parts outside are clipped.

// Clip-space position of vertex `vertex_index` of the fullscreen triangle (see the header).
fn mw_fullscreen_position(vertex_index: u32) -> vec4f {
    let x = f32(i32(vertex_index & 1u) * 4 - 1);
    let y = f32(i32(vertex_index >> 1u) * 4 - 1);
    return vec4f(x, y, 0.0, 1.0);
}
