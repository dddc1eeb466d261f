// requires: mw_fullscreen.wgsl, mw_visibility.wgsl
//
// entry_eye_cut.wgsl — entry file of the eye cut (plan pass "eye_cut", after eye_opacity): a
// fullscreen triangle that writes, per pixel, the window depth behind which the hair in front
// lets through less than MW_EYE_VISIBLE_MIN (mw_eye_cut) into the hair pass's depth target,
// with depth test "less" (so it holds min(head, cut)), so that the hair pass's depth test
// rejects those fragments before they are shaded. Pixels without hair, or whose planes never
// reach MW_EYE_CUT_DEPTH, are discarded (their depth stays).
//
// Bindings
//   @group(0) @binding(0) eye_visibility   uniform MwEyeVisibility
//   @group(0) @binding(1) eye_planes       texture_2d_array<f32> (the eye planes)
//   @group(0) @binding(2) eye_first_depth  texture_depth_2d (d₀, the first hair depth)

@group(0) @binding(0) var<uniform> eye_visibility: MwEyeVisibility;
@group(0) @binding(1) var eye_planes: texture_2d_array<f32>;
@group(0) @binding(2) var eye_first_depth: texture_depth_2d;

@vertex
fn vs_eye_cut(@builtin(vertex_index) i: u32) -> @builtin(position) vec4f {
    return mw_fullscreen_position(i);
}

@fragment
fn fs_eye_cut(@builtin(position) pos: vec4f) -> @builtin(frag_depth) f32 {
    let texel = vec2i(floor(pos.xy));
    let d0 = textureLoad(eye_first_depth, texel, 0);
    let cut = mw_eye_cut(eye_planes, texel, mw_eye_depth_of_window(eye_visibility, d0),
                         eye_visibility);
    if (d0 >= 1.0 || cut < 0.0) {
        discard;
    }
    return clamp(mw_eye_window_of_depth(eye_visibility, cut), 0.0, 1.0);
}
