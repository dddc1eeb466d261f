// requires: mw_fullscreen.wgsl, mw_visibility.wgsl
//
// entry_eye_resolve.wgsl — entry file of the eye splat's resolve (plan pass "eye_resolve",
// after entry_eye_splat.wgsl), so that eye_cut and hair_oit read the same maps as after the
// rasterised eye_depth and eye_opacity passes:
//   vs_eye_front, fs_eye_front  fullscreen: ℓ₀ = 1 − the bits of splat_front as the window
//                               depth d₀ = mw_eye_window_of_depth(ℓ₀) of the first-depth map
//                               (1 where no hair: the clear value of eye_depth)
//   cs_eye_resolve              per pixel, the running sum of its K slices: the optical depths
//                               τ_1 … τ_K, four per rgba16float array layer (the layout
//                               fs_hair_oit_eye_opacity blends into)
// Every pixel is written by both.
//
// Bindings
//   @group(0) @binding(0) eye_visibility  uniform MwEyeVisibility (fs_eye_front)
//   @group(0) @binding(1) strand_raster   uniform MwStrandRaster: the target size (fs_eye_front)
//   @group(0) @binding(2) resolve_front   storage array<u32>, read (fs_eye_front)
//   @group(0) @binding(3) resolve_slices  storage array<u32>, read (cs_eye_resolve)
//   @group(0) @binding(4) resolve_planes  texture_storage_2d_array<rgba16float, write>: the
//                                         ⌈K/4⌉ layers of the eye planes (cs_eye_resolve)
// (two bind groups: bindings 0–2 for the fullscreen pass, 3–4 for the compute pass).
//
// Override constants (marschner_wgpu.plan, key "eye_resolve"):
//   MW_EYE_LAYERS  K, the eye planes (4, 8, 12 or 16)

override MW_EYE_LAYERS: u32 = 8u;

@group(0) @binding(0) var<uniform> eye_visibility: MwEyeVisibility;
@group(0) @binding(1) var<uniform> strand_raster: MwStrandRaster;
@group(0) @binding(2) var<storage, read> resolve_front: array<u32>;
@group(0) @binding(3) var<storage, read> resolve_slices: array<u32>;
@group(0) @binding(4) var resolve_planes: texture_storage_2d_array<rgba16float, write>;

@vertex
fn vs_eye_front(@builtin(vertex_index) i: u32) -> @builtin(position) vec4f {
    return mw_fullscreen_position(i);
}

@fragment
fn fs_eye_front(@builtin(position) pos: vec4f) -> @builtin(frag_depth) f32 {
    let t = vec2u(floor(pos.xy));
    let bits = resolve_front[t.y * u32(strand_raster.viewport.x) + t.x];
    let d0 = clamp(mw_eye_window_of_depth(eye_visibility, mw_shadow_front_depth(bits)), 0.0,
                   1.0);
    return select(1.0, d0, bits != 0u);
}

// Workgroup side, pixels (passes.oit.RESOLVE_WORKGROUP).
const MW_EYE_RESOLVE_WORKGROUP: u32 = 8u;

@compute @workgroup_size(MW_EYE_RESOLVE_WORKGROUP, MW_EYE_RESOLVE_WORKGROUP)
fn cs_eye_resolve(@builtin(global_invocation_id) id: vec3u) {
    let size = textureDimensions(resolve_planes);
    if (id.x >= size.x || id.y >= size.y) {
        return;
    }
    let base = (id.y * size.x + id.x) * MW_EYE_LAYERS;
    var units = 0u;
    for (var j = 0u; j < (MW_EYE_LAYERS + 3u) / 4u; j++) {
        var o = vec4f(0.0);
        for (var c = 0u; c < 4u; c++) {
            let k = 4u * j + c;
            if (k < MW_EYE_LAYERS) {
                units += resolve_slices[base + k];
            }
            o[c] = f32(units) / MW_SHADOW_SLICE_SCALE;
        }
        textureStore(resolve_planes, vec2i(id.xy), i32(j), o);
    }
}
