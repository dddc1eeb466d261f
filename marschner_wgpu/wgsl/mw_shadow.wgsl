// requires: mw_constants.wgsl
//
// mw_shadow.wgsl — hair self-shadowing from opacity shadow maps [KN01, GG2] and deep opacity
// maps [YK08], per directional light: light-space mapping, the plane mask that the
// light-space pass accumulates, and the receiver's opacity lookup and transmittance.
//
// References: [KN01] Kim & Neumann, "Opacity Shadow Maps", EGWR 2001;
//             [GG2]  Nguyen & Donnelly, GPU Gems 2 ch. 23 (16 opacity slices, Nalu);
//             [YK08] Yuksel & Keyser, "Deep Opacity Maps", Eurographics 2008.
//
// Definitions
//   z      light-space depth in [0, 1] (MwShadowLight.view_proj's clip z, orthographic: depth
//          grows linearly away from the light over the scene's bounds).
//   z₀     where the planes start: 0 for opacity maps; for deep maps the first hair depth in
//          this texel (a depth pre-pass; the head has its own depth map there).
//   Δ      plane spacing in z (MwShadowLight.layer_depth): 1/K for opacity maps (the K planes
//          cover the bounds), (deep depth)/K/(depth range) for deep maps.
//   b_k    = z₀ + k·Δ, k = 1..K: plane k.
//   O_k    = Σ α over the strand fragments of this texel with z < b_k; O_0 = 0. Deep maps drop
//          fragments past the last plane (so no receiver is shadowed by itself or by hair
//          behind it; a receiver beyond b_K sees O_K, the first K·Δ of hair).
//          Stored cumulatively, four planes per rgba16float array layer: plane k in layer
//          (k − 1)/4, channel (k − 1) mod 4 (so no prefix sum is needed).
//   α      a strand fragment's opacity (material.opacity·(1 − transparency)). Opacity maps:
//          the head counts as MW_SHADOW_HEAD_OPACITY per fragment, opaque for every allowed
//          κ; deep maps: the head is a depth map, a receiver behind it (z − Δ ≥ z_head) is
//          unlit.
//   O(z)   the piecewise-linear interpolation of O_k between planes; the receiver reads
//          O(z − Δ), one plane spacing toward the light, so that its own fragment (and
//          anything behind it) never shadows it; fragments more than 2Δ in front count fully.
//   T      = exp(−κ·O(z − Δ)): the transmittance applied to the light's direct terms.
//          n strand fragments of opacity α in front give T = exp(−κ·n·α).

// Opacity of one head fragment, in strand units: κ ≥ 0.01 gives T ≤ exp(−81.9) < 1e-35.
// Two to four head fragments per texel stay below f16's 65504.
const MW_SHADOW_HEAD_OPACITY: f32 = 8192.0;

// One light's shadow frame (uniform; host layout gpu.structs.SHADOW_LIGHT_DTYPE, generated
// from this struct).
struct MwShadowLight {
    view_proj: mat4x4f,  // world → light clip: x, y ∈ [−1, 1], z ∈ [0, 1] (orthographic)
    layer_depth: f32,    // Δ, plane spacing in light clip z
    kappa: f32,          // κ, optical thickness per unit of O
    layer_base: u32,     // first array layer of this light's opacity maps
    depth_layer: u32,    // deep maps: head depth in this array layer, z₀ in the next one
}

// Every light's shadow frame (uniform); entries at and above the light count are unused.
struct MwShadows {
    lights: array<MwShadowLight, MW_MAX_LIGHTS>,  // indexed like MwLights.lights
}

// Light-space position of world point p: (u, v) texture coordinates in [0, 1] (v down, as
// WebGPU textures), z ∈ [0, 1].
fn mw_shadow_coords(light: MwShadowLight, p: vec3f) -> vec3f {
    let c = light.view_proj * vec4f(p, 1.0);
    return vec3f(0.5 + 0.5 * c.x, 0.5 - 0.5 * c.y, c.z);
}

// Which of planes k = 4j + 1 … 4j + 4 a fragment at z − z₀ = dz adds its α to:
// 1 where dz < k·Δ and k ≤ K, else 0.
fn mw_shadow_plane_mask(dz: f32, layer_depth: f32, j: u32, layers: u32) -> vec4f {
    let k = vec4f(f32(4u * j + 1u), f32(4u * j + 2u), f32(4u * j + 3u), f32(4u * j + 4u));
    let kk = f32(layers);
    let inside = vec4f(dz) < k * layer_depth;
    let used = k <= vec4f(kk);
    return select(vec4f(0.0), vec4f(1.0), inside & used);
}

// Interpolation weights of planes 4j + 1 … 4j + 4 at fractional plane position t = dz/Δ:
// w_k = max(0, 1 − |t − k|) (a hat) for k < K, w_K = clamp(t − (K − 1), 0, 1) (O(z) = O_K
// past the last plane), so Σ_k w_k·O_k is the piecewise-linear O through (0, 0), (k, O_k).
fn mw_shadow_plane_weights(t: f32, j: u32, layers: u32) -> vec4f {
    let k = vec4f(f32(4u * j + 1u), f32(4u * j + 2u), f32(4u * j + 3u), f32(4u * j + 4u));
    let kk = f32(layers);
    let hat = max(vec4f(0.0), vec4f(1.0) - abs(vec4f(t) - k));
    let tail = vec4f(clamp(t - (kk - 1.0), 0.0, 1.0));
    let w = select(hat, tail, k == vec4f(kk));
    return select(vec4f(0.0), w, k <= vec4f(kk));
}

// O(z − Δ) at texture coordinates uv for a receiver at dz = z − z₀: the opacity in front of
// the receiver, from `layers` planes stored in array layers layer_base … (filtered sampler).
fn mw_shadow_opacity(maps: texture_2d_array<f32>, s: sampler, uv: vec2f, layer_base: u32,
                     layers: u32, dz: f32, layer_depth: f32) -> f32 {
    let t = dz / max(layer_depth, 1.0e-12) - 1.0;
    var o = 0.0;
    for (var j = 0u; j < (layers + 3u) / 4u; j++) {
        let v = textureSampleLevel(maps, s, uv, i32(layer_base + j), 0.0);
        o += dot(max(v, vec4f(0.0)), mw_shadow_plane_weights(t, j, layers));
    }
    return o;
}

// T = exp(−κ·O), O ≥ 0 (κ·O capped at 88, where exp underflows f32 anyway: no inf, no NaN).
fn mw_shadow_transmittance(kappa: f32, opacity: f32) -> f32 {
    return exp(-min(max(kappa, 0.0) * max(opacity, 0.0), 88.0));
}

// Texel of uv in a size×size map (clamped to the map).
fn mw_shadow_texel(uv: vec2f, size: u32) -> vec2i {
    let n = f32(size);
    return vec2i(clamp(floor(uv * n), vec2f(0.0), vec2f(n - 1.0)));
}

// True when uv lies on the map (receivers outside it are unshadowed).
fn mw_shadow_on_map(uv: vec2f) -> bool {
    return all(uv >= vec2f(0.0)) && all(uv <= vec2f(1.0));
}

// O at one texel from textureLoad: Σ_k w_k(t)·O_k (mw_shadow_plane_weights) at plane position t.
fn mw_shadow_opacity_texel(maps: texture_2d_array<f32>, texel: vec2i, layer_base: u32,
                           layers: u32, t: f32) -> f32 {
    var o = 0.0;
    for (var j = 0u; j < (layers + 3u) / 4u; j++) {
        let v = textureLoad(maps, texel, i32(layer_base + j), 0);
        o += dot(max(v, vec4f(0.0)), mw_shadow_plane_weights(t, j, layers));
    }
    return o;
}

// Deep opacity maps [YK08], filtered by hand: T = Σ_i b_i·v_i·exp(−κ·O_i(z − Δ)) over the 2×2
// texels i around uv with bilinear weights b_i, each texel's planes starting at its own z₀
// (first_depth layer depth_layer + 1), and v_i = 1 when z − Δ < z_head,i (head depth, layer
// depth_layer), else 0: the head is opaque. Filtering O across texels with different z₀ (a
// hardware sampler) would mix planes that start at different depths.
fn mw_shadow_deep_transmittance(maps: texture_2d_array<f32>,
                                first_depth: texture_depth_2d_array, light: MwShadowLight,
                                uv: vec2f, z: f32, layers: u32) -> f32 {
    let size = vec2i(textureDimensions(first_depth).xy);
    let x = uv * vec2f(size) - vec2f(0.5);
    let x0 = floor(x);
    let fr = x - x0;
    var t = 0.0;
    for (var k = 0u; k < 4u; k++) {
        let off = vec2i(i32(k & 1u), i32(k >> 1u));
        let texel = clamp(vec2i(x0) + off, vec2i(0), size - vec2i(1));
        let b = select(1.0 - fr.x, fr.x, off.x == 1) * select(1.0 - fr.y, fr.y, off.y == 1);
        let z_head = textureLoad(first_depth, texel, i32(light.depth_layer), 0);
        let z0 = textureLoad(first_depth, texel, i32(light.depth_layer + 1u), 0);
        let d = max(light.layer_depth, 1.0e-12);
        let o = mw_shadow_opacity_texel(maps, texel, light.layer_base, layers, (z - z0) / d - 1.0);
        let lit = select(0.0, 1.0, z - d < z_head);
        t += b * lit * mw_shadow_transmittance(light.kappa, o);
    }
    return t;
}

// Transmittance toward one light at world point p (for the hair pass): opacity maps
// T = exp(−κ·O(z − Δ)) (sampler-filtered, z₀ = 0, the head inside O); deep maps
// mw_shadow_deep_transmittance. 1 off the map.
//
// No early return: the lookups always run (at uv clamped onto the map, so every texel and
// coordinate is in range) and select() picks 1 off the map. A divergent `return` before
// the texture lookups, with the caller's light loop running more than once
// (MW_LIGHT_COUNT ≥ 2), crashed Mesa 22.3 lavapipe's shader compiler (SIGSEGV in
// libvulkan_lvp.so at the first draw, killing the process) for the sampled opacity path;
// tests/test_shadows.py::test_multi_light_shadows_subprocess guards this.
fn mw_shadow_light_transmittance(maps: texture_2d_array<f32>, s: sampler,
                                 first_depth: texture_depth_2d_array, light: MwShadowLight,
                                 p: vec3f, layers: u32, deep: bool) -> f32 {
    let c = mw_shadow_coords(light, p);
    let uv = clamp(c.xy, vec2f(0.0), vec2f(1.0));
    var t = 1.0;
    if (deep) {
        t = mw_shadow_deep_transmittance(maps, first_depth, light, uv, c.z, layers);
    } else {
        let o = mw_shadow_opacity(maps, s, uv, light.layer_base, layers, c.z,
                                  light.layer_depth);
        t = mw_shadow_transmittance(light.kappa, o);
    }
    return select(1.0, t, mw_shadow_on_map(c.xy));
}

// Floor on the transmittance in mw_shadow_light_strands: n ≤ −ln(1e-20) ≈ 46 strands (light
// that deep is black either way: e^(−46) and ā_f^46 < 1e-4 for ā_f ≤ 0.8).
const MW_SHADOW_STRANDS_T_MIN: f32 = 1.0e-20;

// Expected number of strands crossed toward the light, n, with direct transmittance e^(−n)
// (the dual scattering's input, mw_dual.wgsl). In this model n = κ·O = −ln T of
// mw_shadow_light_transmittance (T floored at MW_SHADOW_STRANDS_T_MIN); 0 off the map.
fn mw_shadow_light_strands(maps: texture_2d_array<f32>, s: sampler,
                           first_depth: texture_depth_2d_array, light: MwShadowLight,
                           p: vec3f, layers: u32, deep: bool) -> f32 {
    let t = mw_shadow_light_transmittance(maps, s, first_depth, light, p, layers, deep);
    return -log(max(t, MW_SHADOW_STRANDS_T_MIN));
}
