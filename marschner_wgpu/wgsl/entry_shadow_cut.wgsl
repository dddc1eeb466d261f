// requires: mw_fullscreen.wgsl, mw_shadow.wgsl
//
// entry_shadow_cut.wgsl — entry file of the deep maps' depth cut (plan pass "shadow_cut", one
// fullscreen pass per shadowed light, after shadow_depth): writes, per texel, the light-space
// depth mw_shadow_cut_depth of this light's z₀ and head depth into a depth target that the
// opacity pass (entry_shadow_opacity.wgsl) then tests with "less-equal" and does not write,
// so that the hair which adds to no plane a receiver reads (past the last plane, or behind
// the head) is rejected before its fragment is shaded and blended. Every texel is written.
//
// Bindings
//   @group(0) @binding(0) shadow_light  uniform MwShadowLight (this pass's light)
//   @group(0) @binding(1) first_depth   texture_depth_2d_array (layer depth_layer: the head's
//                                       depth; depth_layer + 1: z₀)
//
// Override constants (marschner_wgpu.plan, key "shadow_cut"):
//   MW_SHADOW_LAYERS  K, the number of planes (4, 8, 12 or 16)

override MW_SHADOW_LAYERS: u32 = 16u;

@group(0) @binding(0) var<uniform> shadow_light: MwShadowLight;
@group(0) @binding(1) var first_depth: texture_depth_2d_array;

@vertex
fn vs_shadow_cut(@builtin(vertex_index) i: u32) -> @builtin(position) vec4f {
    return mw_fullscreen_position(i);
}

@fragment
fn fs_shadow_cut(@builtin(position) pos: vec4f) -> @builtin(frag_depth) f32 {
    let texel = vec2i(floor(pos.xy));
    let z_head = textureLoad(first_depth, texel, i32(shadow_light.depth_layer), 0);
    let z0 = textureLoad(first_depth, texel, i32(shadow_light.depth_layer + 1u), 0);
    return mw_shadow_cut_depth(z0, z_head, shadow_light.layer_depth, shadow_light.layer_growth,
                               MW_SHADOW_LAYERS);
}
