// requires: mw_hair_shading.wgsl, mw_shadow.wgsl, mw_dual.wgsl, mw_head_shading.wgsl
//
// entry_head_mesh.wgsl — entry file of the opaque head pass, drawn before the hair into the
// same HDR colour and depth targets so that the head occludes the hair behind it.
//
// Shading (mw_head_shading.wgsl): Lambert, each light times its shadow transmittance, plus
// the hair's environment term,
//   L_o = Σ_l (ρ/π)·E_l·T_l·max(N·L_l, 0) + head_ambient·ρ·ambient_color,
// with the same lights (mw_light_at) and the same shadow maps as the hair (n_l from
// mw_shadow_light_strands at mw_head_shadow_point: the hair's strands in front and, deep
// maps, the head's own depth map; opacity maps hold the head in their planes), T_l =
// mw_head_transmittance(n_l): e^(−n), with MW_HEAD_FORWARD e^(−n(1 − ā_f)) (light scattered
// forward through the hair). Back faces are lit with the flipped normal.
//
// Bindings
//   @group(0) @binding(0) frame   uniform MwFrame
//   @group(0) @binding(1) lights  uniform MwLights
//   @group(1) @binding(0) shadow_frames  uniform MwShadows (read when MW_SHADOWS ≠ 0)
//   @group(1) @binding(1) shadow_maps    texture_2d_array<f32>  opacity planes, 4 per layer
//   @group(1) @binding(2) shadow_first_depth texture_depth_2d_array  head depth, z₀
//   @group(1) @binding(3) shadow_sampler sampler (linear, clamp-to-edge)
//   @group(1) @binding(4) shadow_gather_sampler sampler (nearest, clamp-to-edge: the depth
//                         layers' gathers)
//   (group 1 is the shadow pass's receiver group, gpu.layouts.shadow_receiver_layout, the
//   one the hair passes bind as their group 2)
//   @group(2) @binding(3) lut_dual texture_2d<f32>, @binding(2) lut_sampler: the hair's LUT
//   group (gpu.layouts.lut_layout; read with MW_HEAD_FORWARD only)
// Vertex buffer 0 (stride 24 bytes): @location(0) position, @location(1) normal — float32x3,
// object space (normals transformed with frame.model as directions: uniform scale only).
//
// Override constants (marschner_wgpu.plan, key "head"):
//   MW_SHADOWS        0 none, 1 opacity shadow maps, 2 deep opacity maps (as the hair's)
//   MW_SHADOW_LAYERS  planes per light
//   MW_HEAD_FORWARD   light forward-scattered through the hair reaches the head (the plan
//                     has dual scattering, so lut_dual holds a_f)
// (the lights evaluated: frame.light_count)

override MW_SHADOWS: u32 = 0u;
override MW_SHADOW_LAYERS: u32 = 16u;
override MW_HEAD_FORWARD: bool = false;

@group(0) @binding(0) var<uniform> frame: MwFrame;
@group(0) @binding(1) var<uniform> lights: MwLights;
@group(1) @binding(0) var<uniform> shadow_frames: MwShadows;
@group(1) @binding(1) var shadow_maps: texture_2d_array<f32>;
@group(1) @binding(2) var shadow_first_depth: texture_depth_2d_array;
@group(1) @binding(3) var shadow_sampler: sampler;
@group(1) @binding(4) var shadow_gather_sampler: sampler;
@group(2) @binding(2) var lut_sampler: sampler;
@group(2) @binding(3) var lut_dual: texture_2d<f32>;

struct HeadVertexIn {
    @location(0) position: vec3f,
    @location(1) normal: vec3f,
}

struct HeadVertexOut {
    @builtin(position) clip: vec4f,
    @location(0) world: vec3f,
    @location(1) normal: vec3f,
}

@vertex
fn vs_head(v: HeadVertexIn) -> HeadVertexOut {
    let world = (frame.model * vec4f(v.position, 1.0)).xyz;
    var out: HeadVertexOut;
    out.clip = frame.view_proj * vec4f(world, 1.0);
    out.world = world;
    out.normal = (frame.model * vec4f(v.normal, 0.0)).xyz;
    return out;
}

@fragment
fn fs_head(f: HeadVertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4f {
    let n = mw_safe_normalize(select(-f.normal, f.normal, front));
    let albedo = frame.head_color;
    var out = mw_head_environment(albedo, frame.ambient_color, frame.head_ambient);
    var a_f = vec3f(0.0);
    if (MW_HEAD_FORWARD) {
        a_f = mw_head_forward_albedo(lut_dual, lut_sampler);
    }
    for (var i = 0u; i < min(frame.light_count, MW_MAX_LIGHTS); i++) {
        let ls = mw_light_at(lights.lights[i], f.world);
        var t = vec3f(1.0);
        if (MW_SHADOWS != 0u) {
            let light = shadow_frames.lights[i];
            let q = mw_head_shadow_point(light, f.world, n, ls.dir, MW_SHADOWS == 2u);
            t = mw_head_transmittance(mw_shadow_light_strands(
                shadow_maps, shadow_sampler, shadow_first_depth, shadow_gather_sampler, light, q,
                MW_SHADOW_LAYERS, MW_SHADOWS == 2u), a_f, MW_HEAD_FORWARD);
        }
        out += mw_head_lambert(albedo, n, ls.dir, ls.irradiance, t);
    }
    return vec4f(min(out, vec3f(MW_HDR_MAX)), 1.0);
}
