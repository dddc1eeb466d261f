// requires: mw_fullscreen.wgsl
//
// entry_tonemap.wgsl — entry file of the last pass: the resolved rgba16float HDR image (linear
// radiance) scaled by the exposure and encoded to sRGB into an rgba8unorm target.
// A fullscreen triangle; each fragment reads its own HDR texel (textureLoad, no filtering).
//
//   out = sRGB(clamp(2^exposure · hdr, 0, 1)),
//   sRGB(x) = 12.92·x for x ≤ 0.0031308, else 1.055·x^(1/2.4) − 0.055   (IEC 61966-2-1).
// The encode is done here, not by an -srgb target format, so the quantisation step is the same
// on every adapter (rgba8unorm rounds to nearest). Alpha is copied, clamped to [0, 1].
//
// Bindings
//   @group(0) @binding(0) hdr     texture_2d<f32>  (the resolved HDR colour target)
//   @group(0) @binding(1) params  uniform MwTonemap

// Host-shared (uniform; host layout gpu.structs.TONEMAP_DTYPE, generated from this struct).
struct MwTonemap {
    exposure_scale: f32,  // 2^exposure (scene.render.exposure in EV stops)
    _pad0: f32,           // padding to a 16-byte row
    _pad1: f32,
    _pad2: f32,
}

@group(0) @binding(0) var hdr: texture_2d<f32>;
@group(0) @binding(1) var<uniform> params: MwTonemap;

// sRGB encoding of linear x ∈ [0, 1] (IEC 61966-2-1).
fn mw_srgb_encode(x: vec3f) -> vec3f {
    let c = clamp(x, vec3f(0.0), vec3f(1.0));
    let hi = 1.055 * pow(max(c, vec3f(0.0031308)), vec3f(1.0 / 2.4)) - 0.055;
    return select(hi, 12.92 * c, c <= vec3f(0.0031308));
}

// The fullscreen triangle (mw_fullscreen.wgsl).
@vertex
fn vs_fullscreen(@builtin(vertex_index) i: u32) -> @builtin(position) vec4f {
    return mw_fullscreen_position(i);
}

@fragment
fn fs_tonemap(@builtin(position) pos: vec4f) -> @location(0) vec4f {
    let texel = textureLoad(hdr, vec2i(floor(pos.xy)), 0);
    return vec4f(mw_srgb_encode(texel.rgb * params.exposure_scale), clamp(texel.a, 0.0, 1.0));
}
