// requires: mw_shadow.wgsl
//
// entry_shadow_opacity.wgsl — entry file of the light-space opacity pass (one render pass per
// shadowed light): hair line strips and the head's triangles, no depth test, additive
// blending (one, one) into up to four rgba16float targets = K ≤ 16 cumulative opacity planes
// O_k (mw_shadow.wgsl): each hair fragment adds α·c, its expected strand crossings. Opacity maps [KN01, GG2]: z₀ = 0; deep opacity maps [YK08]: z₀ is
// read from the first-hair-depth map written by entry_shadow_deep.wgsl, and the head is not drawn
// (it has its own depth map).
//
// Bindings
//   @group(0) @binding(0) shadow_light  uniform MwShadowLight (this pass's light)
//   @group(0) @binding(1) first_depth   texture_depth_2d_array (deep: z₀; else a dummy)
// Vertex buffers, hair (vs_shadow_hair): buffer 0 the hair vertex (stride
// gpu.geometry.VERTEX_STRIDE), @location(0) position float32x3 at offset 0, @location(2) unit
// tangent float32x3 at offset 12, @location(3) radius float32 at offset 48
// (gpu.geometry.RADIUS_OFFSET); buffer 1 stride 4, @location(1) α float32.
// Head (vs_shadow_head): buffer 0 stride 24, @location(0) position float32x3 at offset 0.
//
// Override constants (marschner_wgpu.plan, key "shadow_opacity"):
//   MW_SHADOW_LAYERS  K, the number of planes (4, 8, 12 or 16)
//   MW_SHADOW_DEEP    planes start at z₀ from first_depth (deep opacity maps)

override MW_SHADOW_LAYERS: u32 = 16u;
override MW_SHADOW_DEEP: bool = false;

@group(0) @binding(0) var<uniform> shadow_light: MwShadowLight;
@group(0) @binding(1) var first_depth: texture_depth_2d_array;

struct ShadowVertexOut {
    @builtin(position) clip: vec4f,
    @location(0) alpha: f32,  // α·c, strand crossings per fragment (head: MW_SHADOW_HEAD_OPACITY)
}

// Four rgba16float targets: planes 1–4, 5–8, 9–12, 13–16 (targets beyond K/4 are absent).
struct ShadowPlanes {
    @location(0) p0: vec4f,
    @location(1) p1: vec4f,
    @location(2) p2: vec4f,
    @location(3) p3: vec4f,
}

// A hair vertex adds α·c·k to the planes (c: mw_shadow_strand_coverage, interpolated along
// the segment), from the vertex's own radius (the camera passes' radius, taper included); k =
// MwShadowLight.strand_weight, at least MW_SHADOW_STRAND_WEIGHT_MIN: the pass draws every
// k-th strand (effects.shadow_strand_step), so each stands for k (the expected n is kept).
@vertex
fn vs_shadow_hair(@location(0) position: vec3f, @location(1) alpha: f32,
                  @location(2) tangent: vec3f, @location(3) radius: f32) -> ShadowVertexOut {
    var out: ShadowVertexOut;
    out.clip = shadow_light.view_proj * vec4f(position, 1.0);
    out.alpha = clamp(alpha, 0.0, 1.0) * mw_shadow_strand_coverage(shadow_light, radius, tangent)
        * max(shadow_light.strand_weight, MW_SHADOW_STRAND_WEIGHT_MIN);
    return out;
}

@vertex
fn vs_shadow_head(@location(0) position: vec3f) -> ShadowVertexOut {
    var out: ShadowVertexOut;
    out.clip = shadow_light.view_proj * vec4f(position, 1.0);
    out.alpha = MW_SHADOW_HEAD_OPACITY;
    return out;
}

@fragment
fn fs_shadow_opacity(f: ShadowVertexOut) -> ShadowPlanes {
    var z0 = 0.0;
    if (MW_SHADOW_DEEP) {
        z0 = textureLoad(first_depth, vec2i(floor(f.clip.xy)), i32(shadow_light.depth_layer + 1u),
                         0);
    }
    let x = mw_shadow_plane_coord(f.clip.z - z0, shadow_light.layer_depth,
                                  shadow_light.layer_growth);
    var out: ShadowPlanes;
    out.p0 = f.alpha * mw_shadow_plane_mask(x, 0u, MW_SHADOW_LAYERS);
    out.p1 = f.alpha * mw_shadow_plane_mask(x, 1u, MW_SHADOW_LAYERS);
    out.p2 = f.alpha * mw_shadow_plane_mask(x, 2u, MW_SHADOW_LAYERS);
    out.p3 = f.alpha * mw_shadow_plane_mask(x, 3u, MW_SHADOW_LAYERS);
    return out;
}
