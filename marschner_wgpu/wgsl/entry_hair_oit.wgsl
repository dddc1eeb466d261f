// requires: bind_hair.wgsl
//
// entry_hair_oit.wgsl — entry points of the transparent hair pass: the hair of
// entry_hair_lines.wgsl (the same bindings, overrides, hair_vertex and hair_fragment_radiance,
// all in bind_hair.wgsl) drawn with weighted blended order-independent transparency [MB13]
// into two targets, depth-tested against the opaque head (no depth write);
// entry_oit_composite.wgsl then blends the result over the opaque image.
//
// References: [MB13] McGuire & Bavoil, "Weighted Blended Order-Independent Transparency",
//             JCGT 2(2), 2013 (eqs. 6–10).
//
//   accum  (rgba16float, blend one + one)              Σ (C·α·w, α·w)
//   reveal (r16float, blend zero + (1 − src))          Π (1 − α)
//   w(d) = clamp(MW_OIT_WEIGHT_MAX·(1 − d)³, MW_OIT_WEIGHT_MIN, MW_OIT_WEIGHT_MAX) with d the
//   fragment's window depth ∈ [0, 1] (the camera's near/far are fitted to the scene bounds):
//   [MB13] eq. 10 with its range compressed from [1e-2, 3e3] to [1e-2, 8], so that
//   Σ C·α·w stays inside f16 (65504) for up to 32 fragments of radiance ≤ MW_OIT_RADIANCE_MAX.
// Bindings: bind_hair.wgsl. Vertex buffers: buffer 0 as in bind_hair.wgsl; buffer 1 stride 4,
// @location(7) α float32 (strand-point alpha, shadows.strand_alpha).

// Radiance clamp of a transparent fragment (keeps the weighted sums finite in f16).
const MW_OIT_RADIANCE_MAX: f32 = 256.0;
const MW_OIT_WEIGHT_MIN: f32 = 0.01;
const MW_OIT_WEIGHT_MAX: f32 = 8.0;

struct HairOitVertexOut {
    @builtin(position) clip: vec4f,
    @location(0) world: vec3f,
    @location(1) tangent: vec3f,
    @location(2) color: vec3f,
    @location(3) axis: vec3f,
    @location(7) alpha: f32,       // strand-point alpha ∈ [0, 1]
}

struct HairOitOut {
    @location(0) accum: vec4f,     // (C·α·w, α·w)
    @location(1) reveal: f32,      // α (the blend multiplies the target by 1 − α)
}

// [MB13] weight, compressed range (see the header).
fn mw_oit_weight(depth: f32) -> f32 {
    let a = clamp(1.0 - depth, 0.0, 1.0);
    return clamp(MW_OIT_WEIGHT_MAX * a * a * a, MW_OIT_WEIGHT_MIN, MW_OIT_WEIGHT_MAX);
}

@vertex
fn vs_hair_oit(v: HairVertexIn, @location(7) alpha: f32) -> HairOitVertexOut {
    // vs_hair of entry_hair_lines.wgsl, plus α.
    let h = hair_vertex(v);
    return HairOitVertexOut(h.clip, h.world, h.tangent, h.color, h.axis, clamp(alpha, 0.0, 1.0));
}

@fragment
fn fs_hair_oit(f: HairOitVertexOut) -> HairOitOut {
    let h = HairVertexOut(f.clip, f.world, f.tangent, f.color, f.axis);
    let c = min(hair_fragment_radiance(h), vec3f(MW_OIT_RADIANCE_MAX));
    let aw = f.alpha * mw_oit_weight(f.clip.z);
    var out: HairOitOut;
    out.accum = vec4f(c * aw, aw);
    out.reveal = f.alpha;
    return out;
}
