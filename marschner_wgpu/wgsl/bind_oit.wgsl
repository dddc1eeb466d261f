// requires: bind_hair.wgsl, mw_oit.wgsl, mw_visibility.wgsl
//
// bind_oit.wgsl — the bindings, override constants and fragment helpers shared by the two
// coverage-weighted hair entry files (entry_hair_oit.wgsl: line strips, entry_hair_ribbon.wgsl:
// ribbons) for their three passes over the same strands, each with the same vertex stage:
//   eye_depth    the first hair depth of each pixel (the vertex stage alone: depth test
//                "less" on the strands' own clip positions; no fragment stage);
//   eye_opacity  fs_*_eye_opacity: each fragment's optical depth τ = −ln(1 − α) into the
//                planes behind ℓ₀ (additive, up to four rgba16float targets);
//   hair_oit     fs_hair_oit / fs_hair_ribbon: the shaded fragment, weighted by its visibility
//                V (or by [MB13]'s depth weight without the eye planes), V < MW_EYE_VISIBLE_MIN
//                discarded before it is shaded (mw_visibility.wgsl).
// The eye passes are run with MW_PER_VERTEX and MW_SMOOTH_PER_VERTEX off, so their vertex
// stage is only the transform.
//
// Bindings (group 3, with bind_hair.wgsl's binding 0 and the ribbon's 1–3)
//   @group(3) @binding(4) eye_visibility    uniform MwEyeVisibility (mw_visibility.wgsl)
//   @group(3) @binding(5) eye_planes        texture_2d_array<f32> (K/4 layers; hair_oit)
//   @group(3) @binding(6) eye_first_depth   texture_depth_2d (d₀; eye_opacity and hair_oit)
// (a pass binds 1×1 dummies for what it writes itself).
//
// Override constants (marschner_wgpu.plan, keys "hair_oit", "eye_depth", "eye_opacity"):
//   MW_EYE_VISIBILITY  hair_oit weights fragments by V (the eye planes were built)
//   MW_EYE_LAYERS      K, the eye planes (4, 8, 12 or 16)

override MW_EYE_VISIBILITY: bool = false;
override MW_EYE_LAYERS: u32 = 8u;

@group(3) @binding(4) var<uniform> eye_visibility: MwEyeVisibility;
@group(3) @binding(5) var eye_planes: texture_2d_array<f32>;
@group(3) @binding(6) var eye_first_depth: texture_depth_2d;

// Four rgba16float targets: eye planes 1–4, 5–8, 9–12, 13–16 (targets beyond K/4 absent).
struct EyePlanes {
    @location(0) p0: vec4f,
    @location(1) p1: vec4f,
    @location(2) p2: vec4f,
    @location(3) p3: vec4f,
}

// ℓ₀ of the pixel at framebuffer position `pixel`.
fn oit_eye_first(pixel: vec2f) -> f32 {
    return mw_eye_depth_of_window(eye_visibility,
                                  textureLoad(eye_first_depth, vec2i(floor(pixel)), 0));
}

// Planes pass: τ of a fragment of alpha `alpha` at world point `world` in the pixel at
// framebuffer position `pixel`, into the planes it lies in front of.
fn oit_eye_planes(world: vec3f, pixel: vec2f, alpha: f32) -> EyePlanes {
    let dz = mw_eye_depth(eye_visibility, world) - oit_eye_first(pixel);
    let tau = mw_eye_optical_depth(alpha);
    let x = mw_eye_plane_coord(dz, eye_visibility);
    var out: EyePlanes;
    out.p0 = tau * mw_shadow_plane_mask(x, 0u, MW_EYE_LAYERS);
    out.p1 = tau * mw_shadow_plane_mask(x, 1u, MW_EYE_LAYERS);
    out.p2 = tau * mw_shadow_plane_mask(x, 2u, MW_EYE_LAYERS);
    out.p3 = tau * mw_shadow_plane_mask(x, 3u, MW_EYE_LAYERS);
    return out;
}

// The OIT weight of a fragment at world point `world` in the pixel at `pixel`, window depth
// `depth`: its visibility V with the eye planes, else mw_oit_weight(depth).
fn oit_weight(world: vec3f, pixel: vec2f, depth: f32) -> f32 {
    if (!MW_EYE_VISIBILITY) {
        return mw_oit_weight(depth);
    }
    return mw_eye_visibility(eye_planes, vec2i(floor(pixel)), oit_eye_first(pixel),
                             mw_eye_depth(eye_visibility, world), eye_visibility);
}

// True when a fragment of alpha `alpha` and OIT weight `weight` adds nothing worth shading:
// no coverage, or hidden behind V < MW_EYE_VISIBLE_MIN.
fn oit_hidden(alpha: f32, weight: f32) -> bool {
    return alpha <= 0.0 || (MW_EYE_VISIBILITY && weight < MW_EYE_VISIBLE_MIN);
}
