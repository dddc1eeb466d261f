// requires: mw_constants.wgsl, mw_coverage.wgsl
//
// mw_shadow.wgsl — hair self-shadowing from opacity shadow maps [KN01, GG2] and deep opacity
// maps [YK08], per directional light: light-space mapping, the plane mask that the
// light-space pass accumulates with each strand fragment's coverage, and the receiver's strand
// count n and transmittance exp(−n).
//
// References: [KN01] Kim & Neumann, "Opacity Shadow Maps", EGWR 2001;
//             [GG2]  Nguyen & Donnelly, GPU Gems 2 ch. 23 (16 opacity slices, Nalu);
//             [YK08] Yuksel & Keyser, "Deep Opacity Maps", Eurographics 2008;
//             [Z08]  Zinke et al., "Dual Scattering Approximation for Fast Multiple
//                    Scattering in Hair", SIGGRAPH 2008 (n, the strands in front).
//
// Definitions
//   z      light-space depth in [0, 1] (MwShadowLight.view_proj's clip z, orthographic: depth
//          grows linearly away from the light over the scene's bounds).
//   z₀     where the planes start: 0 for opacity maps; for deep maps the first hair depth in
//          this texel (a depth pre-pass; the head has its own depth map there).
//   Δ      the first plane spacing in z (MwShadowLight.layer_depth): 1/K for opacity maps
//          (the K planes cover the bounds), for deep maps D·(g − 1)/(g^K − 1)/(depth range),
//          D = effects.shadow_deep_depth the depth the K planes span, g below.
//   g      the growth of the plane spacing (MwShadowLight.layer_growth, effects.
//          shadow_deep_growth; 1 for opacity maps): each spacing is g times the one before, so
//          the planes are fine where receivers are lit (just behind z₀) and still reach the
//          hair far behind it (a rim light's far side). g − 1 < MW_SHADOW_GROWTH_MIN: even.
//   b_k    = z₀ + Δ·(g^k − 1)/(g − 1) (z₀ + k·Δ when even), k = 1..K: plane k
//          (mw_shadow_plane_depth); x(dz) = log(1 + dz·(g − 1)/Δ)/log g (dz/Δ when even or
//          dz ≤ 0), the plane coordinate of dz = z − z₀ (mw_shadow_plane_coord): b_k − z₀ at
//          x = k, so every plane test below is one comparison of x with k.
//   O_k    = Σ α over the strand fragments of this texel with z < b_k; O_0 = 0. Deep maps drop
//          fragments past the last plane (so no receiver is shadowed by itself or by hair
//          behind it; a receiver beyond b_K sees O_K, the first K·Δ of hair).
//          Stored cumulatively, four planes per rgba16float array layer: plane k in layer
//          (k − 1)/4, channel (k − 1) mod 4 (so no prefix sum is needed).
//   α      a strand fragment's opacity (material.opacity·(1 − transparency)).
//   c      a strand fragment's coverage of its texel (mw_shadow_strand_coverage): the line is
//          1 texel wide, the strand 2r/s texels (r its radius, s the texel's world size; the
//          frame is square, so s is the same along u and v). A rasteriser that draws one
//          fragment per major-axis texel (the diamond-exit rule): c = mw_line_coverage(2r/s, d),
//          d the unit texel-space direction of the strand's tangent; one that draws lines as
//          1-texel-wide rectangles (lavapipe: one fragment per texel of length, measured once
//          per device, MwShadowLight.line_rule = 1): c = mw_line_coverage(2r/s, (1, 0)) =
//          min(1, 2r/s). Either way Σ fragments × c = 2r·L/s², the strand's projected area
//          in texels (L its projected length).
//   O_k    = Σ α·c over the strand fragments of this texel with z < b_k; O_0 = 0: the expected
//          number of strands a light ray through the texel crosses before plane k. Deep maps
//          drop fragments past the last plane (so no receiver is shadowed by itself or by hair
//          behind it; a receiver beyond b_K sees O_K, the first K·Δ of hair).
//          Stored cumulatively, four planes per rgba16float array layer: plane k in layer
//          (k − 1)/4, channel (k − 1) mod 4 (so no prefix sum is needed).
//          Opacity maps: the head counts as MW_SHADOW_HEAD_OPACITY strands per fragment;
//          deep maps: the head is a depth map, a receiver behind it (z − Δ ≥ z_head) is unlit.
//   O(x)   the piecewise-linear interpolation of O_k between planes (in plane coordinate x);
//          the receiver reads O(x(z − z₀) − ρ), ρ = MW_SHADOW_RECEIVER_OFFSET = ½ of its
//          local plane spacing toward the light: its own fragment adds at most α·c/2 to its
//          own n, and hair more than 1 + ρ spacings in front counts fully (ρ = 1 ignored every
//          strand within Δ: lit share +15 % over a ray-cast count at 30k strands; ½ matched
//          the path tracer's shadowed/unshadowed ratio within 6 % on the default head, bench
//          pathtrace; ¼ and growing planes measured darker than Mitsuba: docs/shadows.md,
//          "Plane placement").
//   n      = κ·O(x − ρ), capped at MW_SHADOW_HEAD_OPACITY (mw_shadow_light_strands): strand
//          crossings between the receiver and the light, what dual scattering [Z08] needs;
//          κ (MwShadowLight.kappa, effects.shadow_kappa) is a calibration factor, 1 = physical.
//   T      = exp(−n) (mw_shadow_light_transmittance): the transmittance applied to the light's
//          direct terms. Strands crossing a ray independently (a Poisson count of mean n)
//          leave it unblocked with probability exp(−n).

// Opacity of one head fragment, in strand crossings, and the largest n: exp(−8192·κ) = 0 in
// f32 for every allowed κ ≥ 0.01 (T ≤ exp(−81.9) < 1e-35). Two to four head fragments per
// texel stay below f16's 65504.
const MW_SHADOW_HEAD_OPACITY: f32 = 8192.0;

// Deep maps: the smallest visible fraction V of the 2×2 filter footprint (texels in front of
// the head, bilinearly weighted) for which n = −ln Σ b_i·v_i·e^(−n_i) is evaluated; below it
// the receiver is behind the head (n = MW_SHADOW_HEAD_OPACITY). exp(−n) ≤ 1e-6 there anyway.
// Also the floor of that sum (≥ the weight of its smallest-n texel, which can be tinier).
const MW_SHADOW_VISIBLE_MIN: f32 = 1.0e-6;
// Smallest MwShadowLight.strand_weight used: a record below it (0: a host that leaves the
// former padding float zero) counts each drawn strand once, never zero times.
const MW_SHADOW_STRAND_WEIGHT_MIN: f32 = 1.0;
// Receiver offset ρ toward the light, in plane spacings (see O(x) above;
// plan.shadows.RECEIVER_OFFSET).
const MW_SHADOW_RECEIVER_OFFSET: f32 = 0.5;
// Growth g of the plane spacing below which the planes are evenly spaced (g − 1 <
// MW_SHADOW_GROWTH_MIN): (g^k − 1)/(g − 1) and log(1 + x·(g − 1))/log g lose their digits in
// f32 as g → 1 (plan.shadows.GROWTH_MIN).
const MW_SHADOW_GROWTH_MIN: f32 = 1.0e-3;

// Deep maps, the opacity pass's depth cut (entry_shadow_cut.wgsl): a hair fragment at z adds
// to no plane when x(z − z₀) ≥ K, and no receiver reads its planes when it lies more than
// 2 − ρ plane coordinates behind the head's (a receiver at z reads planes up to x(z − z₀) +
// 1 − ρ, and only where z − Δ < z_head, so x(z − z₀) < x(z_head − z₀) + 1: a spacing is ≥
// Δ). The cut keeps MW_SHADOW_CUT_HEAD_PLANES = 2 ≥ 2 − ρ plane coordinates behind the head,
// plus MW_SHADOW_CUT_SLACK in z for the rounding of the plane depth, so the depth test drops
// only fragments that would change nothing a receiver reads.
const MW_SHADOW_CUT_HEAD_PLANES: f32 = 2.0;
const MW_SHADOW_CUT_SLACK: f32 = 1.0e-6;

// One light's shadow frame (uniform; host layout gpu.structs.SHADOW_LIGHT_DTYPE, generated
// from this struct).
struct MwShadowLight {
    view_proj: mat4x4f,   // world → light clip: x, y ∈ [−1, 1], z ∈ [0, 1] (orthographic)
    layer_depth: f32,     // Δ, the first plane spacing in light clip z
    kappa: f32,           // κ, calibration factor of n (1 = physical)
    layer_base: u32,      // first array layer of this light's opacity maps
    depth_layer: u32,     // deep maps: head depth in this array layer, z₀ in the next one
    texel_size: f32,      // s, world size of one (square) shadow-map texel
    line_rule: u32,       // fragments of a 1-px line: 0 one per major-axis texel (diamond
                          // exit), 1 one per texel of length (rectangular lines: lavapipe)
    strand_weight: f32,   // k, the strands each drawn strand stands for (effects.
                          // shadow_strand_step: every k-th strand drawn, α·c·k each)
    layer_growth: f32,    // g, each plane spacing over the one before (1: even planes)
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

// The depth cut of one texel (deep maps): min(z₀ + K·Δ, z_head + MW_SHADOW_CUT_HEAD_PLANES·Δ)
// + MW_SHADOW_CUT_SLACK, clamped to [0, 1] (a window depth); the opacity pass's depth test
// ("less-equal") skips the hair fragments behind it (see MW_SHADOW_CUT_HEAD_PLANES).
fn mw_shadow_cut_depth(z0: f32, z_head: f32, layer_depth: f32, growth: f32,
                       layers: u32) -> f32 {
    let d = max(layer_depth, 0.0);
    let x_head = mw_shadow_plane_coord(z_head - z0, d, growth);
    let planes = min(f32(layers), x_head + MW_SHADOW_CUT_HEAD_PLANES);
    let cut = z0 + mw_shadow_plane_depth(planes, d, growth);
    return clamp(cut + MW_SHADOW_CUT_SLACK, 0.0, 1.0);
}

// True when the planes are evenly spaced: g − 1 < MW_SHADOW_GROWTH_MIN.
fn mw_shadow_planes_even(growth: f32) -> bool {
    return growth - 1.0 < MW_SHADOW_GROWTH_MIN;
}

// The plane coordinate x of dz = z − z₀ (see x(dz) above): x = k on plane k; dz/Δ when the
// planes are even or dz ≤ 0 (a receiver in front of its texel's z₀), the same slope at 0.
// Branch-free (select) although g is uniform: lavapipe re-compiles, per draw, a shader with an
// `if` on a uniform (docs/memory.md; tests/render/test_memory.py caught a first version).
fn mw_shadow_plane_coord(dz: f32, layer_depth: f32, growth: f32) -> f32 {
    let x = dz / max(layer_depth, 1.0e-12);
    let gm = max(growth - 1.0, MW_SHADOW_GROWTH_MIN);
    let grown = log(1.0 + max(x, 0.0) * gm) / log(1.0 + gm);
    return select(grown, x, mw_shadow_planes_even(growth) || dz <= 0.0);
}

// The depth behind z₀ of plane coordinate x ≥ 0 (the inverse of mw_shadow_plane_coord):
// Δ·(g^x − 1)/(g − 1), x·Δ when even.
fn mw_shadow_plane_depth(x: f32, layer_depth: f32, growth: f32) -> f32 {
    let gm = max(growth - 1.0, MW_SHADOW_GROWTH_MIN);
    let grown = layer_depth * (pow(1.0 + gm, x) - 1.0) / gm;
    return select(grown, x * layer_depth, mw_shadow_planes_even(growth));
}

// Which of planes k = 4j + 1 … 4j + 4 a fragment at plane coordinate x (mw_shadow_plane_coord
// of its z − z₀) adds its α to: 1 where x < k and k ≤ K, else 0.
fn mw_shadow_plane_mask(x: f32, j: u32, layers: u32) -> vec4f {
    let k = vec4f(f32(4u * j + 1u), f32(4u * j + 2u), f32(4u * j + 3u), f32(4u * j + 4u));
    let kk = f32(layers);
    let inside = vec4f(x) < k;
    let used = k <= vec4f(kk);
    return select(vec4f(0.0), vec4f(1.0), inside & used);
}

// Light-space splatting (effects.shadow_raster = "compute", entry_shadow_splat.wgsl): each
// strand sample adds its α·c·k to one u32 slice of its texel with an atomic add, instead of a
// rasterised fragment blended into every plane it lies in front of; entry_shadow_resolve.wgsl
// sums the slices into the planes. Fixed point, 1/MW_SHADOW_SLICE_SCALE strand crossings per
// unit, rounded to nearest (finer than f16 blending, which keeps 11 bits of a plane's sum). One
// sample adds at most MW_SHADOW_SLICE_SAMPLE_MAX (α ≤ 1, c ≤ 1, k ≤ 8: the largest
// shadow_strand_step), so a slice holds 2^32 / (4096·8) = 131 072 samples before it wraps.
const MW_SHADOW_SLICE_SCALE: f32 = 4096.0;
const MW_SHADOW_SLICE_SAMPLE_MAX: f32 = 8.0;

// The slice of a sample at plane coordinate x: s = #{k = 1..K : x ≥ k} = K − Σ_j (planes of
// mw_shadow_plane_mask), the same test, so Σ_(s' < k) slice_s' = O_k; s = K: no plane.
fn mw_shadow_slice(x: f32, layers: u32) -> u32 {
    var inside = 0.0;
    for (var j = 0u; j < 4u; j++) {
        inside += dot(mw_shadow_plane_mask(x, j, layers), vec4f(1.0));
    }
    return layers - u32(inside);
}

// The splat's first-depth word of a sample at light depth z: the bits of 1 − clamp(z, 0,
// MW_SHADOW_FRONT_Z_MAX) (an atomic max of them keeps the smallest z: for f32 ≥ 0 the u32
// order is the f32 order). Never 0, so a texel whose word is 0 has no sample and its slices
// are all 0: entry_shadow_resolve.wgsl writes its planes without reading them. The light
// frame's margin (plan.shadows.FRAME_MARGIN, 1 %) keeps every hair point's z below the clamp.
const MW_SHADOW_FRONT_Z_MAX: f32 = 0.999999;

fn mw_shadow_front_bits(z: f32) -> u32 {
    return bitcast<u32>(1.0 - clamp(z, 0.0, MW_SHADOW_FRONT_Z_MAX));
}

// The depth a first-depth word stands for (the inverse of mw_shadow_front_bits on [0,
// MW_SHADOW_FRONT_Z_MAX]): 1 − the f32 of `bits`; 1, the far plane, for a texel without a
// sample (word 0).
fn mw_shadow_front_depth(bits: u32) -> f32 {
    return 1.0 - bitcast<f32>(bits);
}

// A sample's α·c·k in slice units: round(clamp(x, 0, MW_SHADOW_SLICE_SAMPLE_MAX)·scale).
fn mw_shadow_slice_units(x: f32) -> u32 {
    return u32(clamp(x, 0.0, MW_SHADOW_SLICE_SAMPLE_MAX) * MW_SHADOW_SLICE_SCALE + 0.5);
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

// O(x − ρ) at texture coordinates uv for a receiver at plane coordinate x: the opacity in
// front of the receiver, from `layers` planes stored in array layers layer_base … (filtered
// sampler).
fn mw_shadow_opacity(maps: texture_2d_array<f32>, s: sampler, uv: vec2f, layer_base: u32,
                     layers: u32, x: f32) -> f32 {
    let t = x - MW_SHADOW_RECEIVER_OFFSET;
    var o = 0.0;
    for (var j = 0u; j < (layers + 3u) / 4u; j++) {
        let v = textureSampleLevel(maps, s, uv, i32(layer_base + j), 0.0);
        o += dot(max(v, vec4f(0.0)), mw_shadow_plane_weights(t, j, layers));
    }
    return o;
}

// T = exp(−n), n ≥ 0 (n capped at 88, where exp underflows f32 anyway: no inf, no NaN).
fn mw_shadow_transmittance(n: f32) -> f32 {
    return exp(-min(max(n, 0.0), 88.0));
}

// Coverage c of one line fragment of a strand of radius r (world units) with world tangent
// t: the strand's width 2r/s in texels and the unit texel-space direction d of t (the xy of
// view_proj·t, whose two axes have the same scale: square texels), or d = (1, 0) for a
// rasteriser of rectangular lines (line_rule 1). A tangent along the light has no direction
// (|xy| = 0): d = 0 and mw_line_coverage's floor gives c = min(1, √2·2r/s); such a strand's
// segments are degenerate lines, which draw no fragment on lavapipe (docs/shadows.md), so it
// adds nothing, where its true shadow is its cross-section πr²/s² of one texel.
fn mw_shadow_strand_coverage(light: MwShadowLight, radius: f32, tangent: vec3f) -> f32 {
    let xy = (light.view_proj * vec4f(tangent, 0.0)).xy;
    let len = length(xy);
    let unit = select(xy / max(len, 1.0e-30), vec2f(1.0, 0.0), light.line_rule == 1u);
    let d = select(vec2f(0.0), unit, len > 0.0);
    return mw_line_coverage(2.0 * max(radius, 0.0) / light.texel_size, d);  // host: s > 0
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

// The planes around plane position t for the piecewise-linear O of
// mw_shadow_opacity_texel: (k, f), k = min(⌊t_c⌋, K − 1) ∈ [0, K − 1], f = t_c − k ∈ [0, 1],
// t_c = clamp(t, 0, K), so that O(t) = (1 − f)·O_k + f·O_(k+1) with O_0 = 0.
fn mw_shadow_plane_pair(t: f32, layers: u32) -> vec2f {
    let kk = f32(layers);
    let tc = clamp(t, 0.0, kk);
    let k = min(floor(tc), kk - 1.0);
    return vec2f(k, tc - k);
}

// O at one texel from textureLoad at plane position t: Σ_k w_k(t)·O_k
// (mw_shadow_plane_weights), the piecewise-linear O through (0, 0), (k, O_k), k = 1..K,
// O_K past the last plane, read from the two planes around t alone (mw_shadow_plane_pair; at
// most two hats are non-zero, so two loads, not one per array layer). Plane q (1-based) is
// channel (q − 1) mod 4 of array layer layer_base + (q − 1)/4.
fn mw_shadow_opacity_texel(maps: texture_2d_array<f32>, texel: vec2i, layer_base: u32,
                           layers: u32, t: f32) -> f32 {
    let pair = mw_shadow_plane_pair(t, layers);
    let f = pair.y;
    let hi = u32(pair.x);        // plane k + 1, 0-based
    let lo = max(hi, 1u) - 1u;   // plane k, 0-based (unused when k = 0: O_0 = 0)
    let o_hi = textureLoad(maps, texel, i32(layer_base + hi / 4u), 0)[hi % 4u];
    let o_lo = textureLoad(maps, texel, i32(layer_base + lo / 4u), 0)[lo % 4u];
    return mix(select(0.0, max(o_lo, 0.0), hi >= 1u), max(o_hi, 0.0), f);
}

// Deep opacity maps [YK08], filtered by hand: the 2×2 texels i around uv, bilinear weights
// b_i, v_i = 1 when z − Δ < z_head,i (head depth, layer depth_layer), else 0 (the head is
// opaque), n_i = κ·O_i(x_i − ρ) each texel's strand count from its own planes (starting at its
// own z₀, first_depth layer depth_layer + 1). The filter averages the transmittance, not the
// count: exp(−n) = Σ b_i·v_i·exp(−n_i), as percentage-closer filtering averages the depth
// test's results. Averaging n (exp(−Σ b_i n_i)) is darker wherever the footprint straddles a
// shadow's edge: a receiver half over a lit texel and half over one behind 10 strands got
// exp(−5) instead of ½, which darkened the rim light's terminators (the crown band, the right
// edge: docs/shadows.md, "Filtering the transmittance"). Computed as n_m − ln Σ b_i·v_i·
// exp(−(n_i − n_m)), n_m the smallest n_i with b_i·v_i > 0, so no exp underflows and the sum
// is ≥ that texel's weight > 0. Where the texels agree this is n − ln V (V = Σ b_i·v_i): the
// head's edge is a visible fraction, as before. V < MW_SHADOW_VISIBLE_MIN gives n =
// MW_SHADOW_HEAD_OPACITY. Filtering O across texels with different z₀ (a hardware sampler)
// would mix planes that start at different depths. The 2×2 footprint's head depths and z₀ are
// read with one textureGather each through `gather`, a non-filtering clamp-to-edge sampler
// (WebGPU binds depth textures to non-filtering samplers only): the texels x0 + {0, 1} a
// gather at their shared corner returns, the ones the loop weighs, clamped at the edges as it
// clamps (half the cost of the eight loads on lavapipe's single-threaded vertex stage).
// Returns n (κ applied), before the cap of mw_shadow_light_strands.
fn mw_shadow_deep_strands(maps: texture_2d_array<f32>, first_depth: texture_depth_2d_array,
                          gather: sampler, light: MwShadowLight, uv: vec2f, z: f32,
                          layers: u32) -> f32 {
    let size = vec2i(textureDimensions(first_depth).xy);
    let x = uv * vec2f(size) - vec2f(0.5);
    let x0 = floor(x);
    let fr = x - x0;
    // gather components: x (x0, y0 + 1), y (x0 + 1, y0 + 1), z (x0 + 1, y0), w (x0, y0)
    let corner = (x0 + vec2f(1.0)) / vec2f(size);
    let heads = textureGather(first_depth, gather, corner, i32(light.depth_layer));
    let fronts = textureGather(first_depth, gather, corner, i32(light.depth_layer + 1u));
    let kappa = max(light.kappa, 0.0);
    let d = max(light.layer_depth, 1.0e-12);
    var w = vec4f(0.0);   // b_i·v_i
    var n = vec4f(0.0);   // n_i
    for (var k = 0u; k < 4u; k++) {
        let off = vec2i(i32(k & 1u), i32(k >> 1u));
        let texel = clamp(vec2i(x0) + off, vec2i(0), size - vec2i(1));
        let b = select(1.0 - fr.x, fr.x, off.x == 1) * select(1.0 - fr.y, fr.y, off.y == 1);
        let g = select(select(3u, 2u, off.x == 1), select(0u, 1u, off.x == 1), off.y == 1);
        let xk = mw_shadow_plane_coord(z - fronts[g], d, light.layer_growth);
        let o = mw_shadow_opacity_texel(maps, texel, light.layer_base, layers,
                                        xk - MW_SHADOW_RECEIVER_OFFSET);
        w[k] = b * select(0.0, 1.0, z - d < heads[g]);
        n[k] = kappa * max(o, 0.0);
    }
    let vis = w.x + w.y + w.z + w.w;
    // the smallest n_i among the texels that count (the others: MW_SHADOW_HEAD_OPACITY)
    let nc = select(vec4f(MW_SHADOW_HEAD_OPACITY), n, w > vec4f(0.0));
    let nm = min(min(nc.x, nc.y), min(nc.z, nc.w));
    let sum = dot(w, exp(nm - nc));
    let seen = vis >= MW_SHADOW_VISIBLE_MIN;
    return select(MW_SHADOW_HEAD_OPACITY, nm - log(max(sum, MW_SHADOW_VISIBLE_MIN)), seen);
}

// n, the strands between world point p and one light (the head: MW_SHADOW_HEAD_OPACITY), for
// the hair pass and dual scattering [Z08]: opacity maps κ·O(x − ρ) (sampler-filtered, z₀ = 0,
// the head inside O); deep maps mw_shadow_deep_strands (κ inside its filter); capped at
// MW_SHADOW_HEAD_OPACITY; 0 off the map.
//
// No early return: the lookups always run (at uv clamped onto the map, so every texel and
// coordinate is in range) and select() picks 0 off the map. A divergent `return` before
// the texture lookups, with the caller's light loop running more than once
// (MW_LIGHT_COUNT ≥ 2), crashed Mesa 22.3 lavapipe's shader compiler (SIGSEGV in
// libvulkan_lvp.so at the first draw, killing the process) for the sampled opacity path;
// tests/render/test_shadows.py::test_multi_light_shadows_subprocess guards this.
fn mw_shadow_light_strands(maps: texture_2d_array<f32>, s: sampler,
                           first_depth: texture_depth_2d_array, gather: sampler,
                           light: MwShadowLight, p: vec3f, layers: u32, deep: bool) -> f32 {
    let c = mw_shadow_coords(light, p);
    let uv = clamp(c.xy, vec2f(0.0), vec2f(1.0));
    var n = 0.0;
    if (deep) {
        n = mw_shadow_deep_strands(maps, first_depth, gather, light, uv, c.z, layers);
    } else {
        let o = mw_shadow_opacity(maps, s, uv, light.layer_base, layers,
                                  mw_shadow_plane_coord(c.z, light.layer_depth,
                                                        light.layer_growth));
        n = max(light.kappa, 0.0) * max(o, 0.0);
    }
    n = min(max(n, 0.0), MW_SHADOW_HEAD_OPACITY);
    return select(0.0, n, mw_shadow_on_map(c.xy));
}

// Transmittance toward one light at world point p: T = exp(−n), n from
// mw_shadow_light_strands; 1 off the map.
fn mw_shadow_light_transmittance(maps: texture_2d_array<f32>, s: sampler,
                                 first_depth: texture_depth_2d_array, gather: sampler,
                                 light: MwShadowLight, p: vec3f, layers: u32,
                                 deep: bool) -> f32 {
    return mw_shadow_transmittance(
        mw_shadow_light_strands(maps, s, first_depth, gather, light, p, layers, deep));
}
