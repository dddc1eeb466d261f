// requires: mw_fullscreen.wgsl
//
// entry_oit_composite.wgsl — entry file of the weighted-blended OIT composite [MB13]: a fullscreen
// triangle over the resolved opaque HDR image (head and background), blended with
// (src one, dst src-alpha) so that
//   out = (accum.rgb / max(accum.a, MW_OIT_EPS))·(1 − r) + opaque·r,   r = Π(1 − α).
// One layer of alpha α and radiance C gives exactly C·α + opaque·(1 − α). Where no hair was
// drawn (accum = 0, r = 1) the opaque pixel is unchanged. accum is clamped to 65504 first, so
// an f16 overflow (inf) cannot become NaN.
//
// Bindings
//   @group(0) @binding(0) oit_accum   texture_2d<f32> (resolved rgba16float accumulation)
//   @group(0) @binding(1) oit_reveal  texture_2d<f32> (resolved r16float revealage)

// Floor on Σ α·w in the division (a pixel with only α = 0 fragments).
const MW_OIT_EPS: f32 = 1.0e-5;

@group(0) @binding(0) var oit_accum: texture_2d<f32>;
@group(0) @binding(1) var oit_reveal: texture_2d<f32>;

// The fullscreen triangle (mw_fullscreen.wgsl).
@vertex
fn vs_oit_fullscreen(@builtin(vertex_index) i: u32) -> @builtin(position) vec4f {
    return mw_fullscreen_position(i);
}

@fragment
fn fs_oit_composite(@builtin(position) pos: vec4f) -> @location(0) vec4f {
    let texel = vec2i(floor(pos.xy));
    let accum = min(max(textureLoad(oit_accum, texel, 0), vec4f(0.0)), vec4f(65504.0));
    let r = clamp(textureLoad(oit_reveal, texel, 0).r, 0.0, 1.0);
    let avg = accum.rgb / max(accum.a, MW_OIT_EPS);
    return vec4f(avg * (1.0 - r), r);
}
