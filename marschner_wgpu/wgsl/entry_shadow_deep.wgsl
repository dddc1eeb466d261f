// requires: mw_shadow.wgsl
//
// entry_shadow_deep.wgsl — entry file of the deep-opacity-map depth pre-pass [YK08] (one depth-only
// render pass per shadowed light and kind): the head's triangles into array layer
// depth_layer (its depth map: opaque), the hair's line strips into layer depth_layer + 1,
// depth test "less", so each texel keeps z₀, the first hair depth seen from the light;
// entry_shadow_opacity.wgsl then starts its planes there. No fragment stage.
//
// Bindings
//   @group(0) @binding(0) shadow_light  uniform MwShadowLight (this pass's light)
// Vertex buffer 0: the hair vertex (gpu.geometry.VERTEX_STRIDE) or the head's (stride 24),
// @location(0) position float32x3 at offset 0.

@group(0) @binding(0) var<uniform> shadow_light: MwShadowLight;

@vertex
fn vs_shadow_depth(@location(0) position: vec3f) -> @builtin(position) vec4f {
    return shadow_light.view_proj * vec4f(position, 1.0);
}
