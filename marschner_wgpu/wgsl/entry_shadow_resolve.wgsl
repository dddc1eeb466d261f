// requires: mw_fullscreen.wgsl, mw_shadow.wgsl
//
// entry_shadow_resolve.wgsl — entry file of the splat's resolve (plan pass "shadow_resolve",
// after entry_shadow_splat.wgsl, per shadowed light), so that the receivers read the same
// maps as after the rasterised passes:
//   vs_shadow_front, fs_shadow_front  fullscreen: z₀ = 1 − the bits of splat_front (1 where
//                                     no hair) as the depth of array layer depth_layer + 1
//   cs_shadow_resolve                 per texel, the running sum of its K slices, in strand
//                                     crossings: the cumulative planes O_1 … O_K, four per
//                                     rgba16float array layer (the layout
//                                     entry_shadow_opacity.wgsl blends into); zeros, unread,
//                                     where its first-depth word is 0 (no sample:
//                                     mw_shadow_front_bits; 75–80 % of the default's texels)
// Every texel is written by both.
//
// Bindings
//   @group(0) @binding(0) resolve_front   storage array<u32>, read (fs_shadow_front and
//                                         cs_shadow_resolve)
//   @group(0) @binding(1) resolve_slices  storage array<u32>, read (cs_shadow_resolve)
//   @group(0) @binding(2) resolve_planes  texture_storage_2d_array<rgba16float, write>: this
//                                         light's ⌈K/4⌉ layers (cs_shadow_resolve)
//
// Override constants (marschner_wgpu.plan, key "shadow_resolve"):
//   MW_SHADOW_LAYERS  K, the number of planes (4, 8, 12 or 16)
//   MW_SHADOW_SIZE    the maps' side, texels

override MW_SHADOW_LAYERS: u32 = 16u;
override MW_SHADOW_SIZE: u32 = 1024u;

@group(0) @binding(0) var<storage, read> resolve_front: array<u32>;
@group(0) @binding(1) var<storage, read> resolve_slices: array<u32>;
@group(0) @binding(2) var resolve_planes: texture_storage_2d_array<rgba16float, write>;

@vertex
fn vs_shadow_front(@builtin(vertex_index) i: u32) -> @builtin(position) vec4f {
    return mw_fullscreen_position(i);
}

@fragment
fn fs_shadow_front(@builtin(position) pos: vec4f) -> @builtin(frag_depth) f32 {
    let t = vec2u(floor(pos.xy));
    return mw_shadow_front_depth(resolve_front[t.y * MW_SHADOW_SIZE + t.x]);
}

// Workgroup side, texels (passes.shadow_maps.RESOLVE_WORKGROUP).
const MW_SHADOW_RESOLVE_WORKGROUP: u32 = 8u;

@compute @workgroup_size(MW_SHADOW_RESOLVE_WORKGROUP, MW_SHADOW_RESOLVE_WORKGROUP)
fn cs_shadow_resolve(@builtin(global_invocation_id) id: vec3u) {
    if (id.x >= MW_SHADOW_SIZE || id.y >= MW_SHADOW_SIZE) {
        return;
    }
    let texel = id.y * MW_SHADOW_SIZE + id.x;
    if (resolve_front[texel] == 0u) {  // no sample: every slice is 0
        for (var j = 0u; j < (MW_SHADOW_LAYERS + 3u) / 4u; j++) {
            textureStore(resolve_planes, vec2i(id.xy), i32(j), vec4f(0.0));
        }
        return;
    }
    let base = texel * MW_SHADOW_LAYERS;
    var units = 0u;
    for (var j = 0u; j < (MW_SHADOW_LAYERS + 3u) / 4u; j++) {
        var o = vec4f(0.0);
        for (var c = 0u; c < 4u; c++) {
            let k = 4u * j + c;
            if (k < MW_SHADOW_LAYERS) {
                units += resolve_slices[base + k];
            }
            o[c] = f32(units) / MW_SHADOW_SLICE_SCALE;
        }
        textureStore(resolve_planes, vec2i(id.xy), i32(j), o);
    }
}
