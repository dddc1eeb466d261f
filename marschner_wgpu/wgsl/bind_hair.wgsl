// requires: mw_hair_shading.wgsl, mw_shadow.wgsl, mw_dual.wgsl, mw_coverage.wgsl
//
// bind_hair.wgsl — bindings, override constants and the shared vertex and shading helpers of
// the hair passes: entry_hair_oit.wgsl (line strips weighted by coverage, vs_hair_oit /
// fs_hair_oit), entry_hair_ribbon.wgsl (camera-facing ribbons, vs_hair_ribbon /
// fs_hair_ribbon) and entry_hair_lines.wgsl (opaque unweighted 1-px lines, vs_hair / fs_hair:
// the pre-coverage baseline of the benchmark). Not a library file: it declares bindings. An
// entry point cannot be called from another, so the stages' bodies live here as hair_vertex,
// hair_raster and hair_fragment_radiance, each entry file wrapping them.
//
// References: [M03], [GG2], [CS], [SPEC] — see mw_hair_shading.wgsl.
//
// Bindings
//   @group(0) @binding(0) frame      uniform MwFrame
//   @group(0) @binding(1) lights     uniform MwLights
//   @group(0) @binding(2) hair_material uniform MwMarschnerParams (mw_marschner.wgsl; read by
//                         MW_SHADING = 3 only)
//   @group(1) @binding(0) lut_m      texture_2d<f32>        (M_R, M_TT, M_TRT, cos θ_d)
//   @group(1) @binding(1) lut_n      texture_2d_array<f32>  (mw_lut.wgsl layout)
//   @group(1) @binding(2) lut_sampler sampler (clamp-to-edge; linear or nearest)
//   @group(1) @binding(3) lut_dual   texture_2d<f32>  dual-scattering table (mw_dual.wgsl;
//                         read with MW_MULTIPLE_SCATTERING, or MW_AMBIENT with Marschner
//                         shading; a zero dummy otherwise)
//   @group(1) @binding(4) lut_dual_response texture_3d<f32>  mw_dual_response(…, S = 0) over
//                         (θ_i, θ_r, n) (mw_dual_response_table; read with MW_DUAL_TABLE, a
//                         zero dummy otherwise)
//   @group(2) @binding(0) shadow_frames  uniform MwShadows (mw_shadow.wgsl; MW_SHADOWS ≠ 0)
//   @group(2) @binding(1) shadow_maps    texture_2d_array<f32>  opacity planes, 4 per layer
//   @group(2) @binding(2) shadow_first_depth texture_depth_2d_array  head depth, z₀ (MW_SHADOWS 2)
//   @group(2) @binding(3) shadow_sampler sampler (linear, clamp-to-edge)
//   @group(2) @binding(4) shadow_gather_sampler sampler (nearest, clamp-to-edge; non-filtering:
//                         the deep maps' depth layers are gathered, mw_shadow_deep_strands)
//   @group(3) @binding(0) strand_raster  uniform MwStrandRaster (mw_coverage.wgsl; read by
//                         hair_raster only: the coverage-weighted passes)
// Vertex buffer 0 (stride 52 bytes): @location(0) position, @location(1) tangent (unit,
// root → tip), @location(2) colour, @location(3) axis (unit major axis of the cross section,
// ⊥ tangent; marschner_wgpu.hair.cross_section.vertex_axes; read by MW_SHADING = 3 with MW_ECCENTRIC
// only, any value otherwise) — float32x3 each, object space; @location(4) radius (float32,
// scene units; marschner_wgpu.gpu.geometry). entry_hair_ribbon.wgsl reads the same 13 floats
// per point from a storage buffer.
//
// Override constants (set by marschner_wgpu.plan.build_plan, keys "hair" and "hair_oit"):
//   MW_SHADING      0 flat colour (diffuse_color·c), 1 Kajiya–Kay (diffuse + ambient only),
//                   2 LUT Marschner (+ diffuse + ambient),
//                   3 analytic Marschner, no LUT (+ diffuse + ambient)
//   MW_LOBE_R, MW_LOBE_TT, MW_LOBE_TRT   lobe weights w_p ∈ {0, 1} of the specular
//   MW_RGB          the N LUT holds RGB N_TT/N_TRT (two layers)
//   MW_DIFFUSE      add the Kajiya–Kay filler (the seed's look; off by default)
//   MW_AMBIENT      add the ambient term: with Marschner shading (2, 3) the environment
//                   term mw_dual_environment (ambient_color = a uniform sky's radiance, times
//                   the fibre's albedo from lut_dual, attenuated by the first light's
//                   forward transmittance); with Kajiya–Kay (1) the filler ambient_color·c
//   MW_LIGHT_COUNT  lights evaluated (≤ MW_MAX_LIGHTS)
//   MW_PER_VERTEX   shade at the vertices and interpolate (shading_rate "vertex")
//   MW_SMOOTH_PER_VERTEX  split evaluation (effects.smooth_rate "vertex",
//                   plan.evaluation): the vertex stage evaluates the smooth terms — each
//                   light's strand count n (its e^(−n) for lights 0–3 in `direct`), the
//                   multiple scattering beyond e^(−n)·S (mw_dual_response with S = 0), the
//                   diffuse filler and the ambient / environment term — into `smooth_rad`;
//                   the fragment stage evaluates only the sharp single scattering
//                   S·E·cos θ_i·e^(−n) (LUT or analytic) and adds the interpolated rest.
//                   The sum is the same F of mw_dual_response (linear in S); at most 4 lights
//   MW_N_AXIS_PHI   LUT path: the N LUT's first axis is φ/π (n_axis "phi"), not cos φ
//   MW_TRT_CAUSTIC, MW_ABSORPTION_PAPER  analytic path: [M03] §4.3 caustic TRT (else plain
//                   N_P(2)); path 4cos²γ_t [M03] (else the chord 2cos γ_t [Z07])
//   MW_ECCENTRIC    analytic path: η*(φ_h) for TRT ([M03] §5.2.3), a = hair_material.eccentricity
//   MW_SHADOWS      0 none, 1 opacity shadow maps, 2 deep opacity maps: each light's direct
//                   terms × exp(−κ·O) (mw_shadow.wgsl); MW_SHADOW_LAYERS planes per light
//   MW_MULTIPLE_SCATTERING  dual scattering [Z08] (mw_dual.wgsl; LUT and analytic paths):
//                   the specular becomes mw_dual_response(…, n, S) with n =
//                   mw_shadow_light_strands (0 when MW_SHADOWS = 0); the diffuse filler
//                   keeps the direct transmittance e^(−n)
//   MW_DUAL_TABLE   the multiple-scattering response F(S = 0) from lut_dual_response (one
//                   trilinear sample; plan.evaluation "multiple scattering from a table")
//                   instead of mw_dual_response's 8 lut_dual reads and widened lobes

override MW_SHADING: u32 = 2u;
override MW_LOBE_R: bool = true;
override MW_LOBE_TT: bool = true;
override MW_LOBE_TRT: bool = true;
override MW_RGB: bool = true;
override MW_DIFFUSE: bool = true;
override MW_AMBIENT: bool = true;
override MW_LIGHT_COUNT: u32 = 1u;
override MW_PER_VERTEX: bool = false;
override MW_SMOOTH_PER_VERTEX: bool = false;
override MW_N_AXIS_PHI: bool = false;
override MW_TRT_CAUSTIC: bool = true;
override MW_ABSORPTION_PAPER: bool = false;
override MW_ECCENTRIC: bool = false;
override MW_SHADOWS: u32 = 0u;
override MW_SHADOW_LAYERS: u32 = 16u;
override MW_MULTIPLE_SCATTERING: bool = false;
override MW_DUAL_TABLE: bool = false;

@group(0) @binding(0) var<uniform> frame: MwFrame;
@group(0) @binding(1) var<uniform> lights: MwLights;
@group(0) @binding(2) var<uniform> hair_material: MwMarschnerParams;
@group(1) @binding(0) var lut_m: texture_2d<f32>;
@group(1) @binding(1) var lut_n: texture_2d_array<f32>;
@group(1) @binding(2) var lut_sampler: sampler;
@group(1) @binding(3) var lut_dual: texture_2d<f32>;
@group(1) @binding(4) var lut_dual_response: texture_3d<f32>;
@group(2) @binding(0) var<uniform> shadow_frames: MwShadows;
@group(2) @binding(1) var shadow_maps: texture_2d_array<f32>;
@group(2) @binding(2) var shadow_first_depth: texture_depth_2d_array;
@group(2) @binding(3) var shadow_sampler: sampler;
@group(2) @binding(4) var shadow_gather_sampler: sampler;
@group(3) @binding(0) var<uniform> strand_raster: MwStrandRaster;

struct HairVertexIn {
    @location(0) position: vec3f,  // object space
    @location(1) tangent: vec3f,   // unit, root → tip, object space
    @location(2) color: vec3f,     // hair colour c (linear RGB)
    @location(3) axis: vec3f,      // cross-section major axis, object space
    @location(4) radius: f32,      // strand radius r, scene units
}

struct HairVertexOut {
    @builtin(position) clip: vec4f,
    @location(0) world: vec3f,     // world-space position
    @location(1) tangent: vec3f,   // world-space tangent (renormalised per fragment)
    @location(2) color: vec3f,     // c, or the shaded radiance when MW_PER_VERTEX
    @location(3) axis: vec3f,      // world-space major axis (orthogonalised per fragment)
    // Coverage (hair_raster; zero in the unweighted pass), screen-linear, pixels (y down):
    @location(4) @interpolate(linear) screen_px: vec2f,  // a point of the centreline
    @location(5) @interpolate(linear) dir_px: vec2f,     // the strand's screen direction
    @location(6) @interpolate(linear) width_px: f32,     // projected width w = 2r·focal/depth
    // Split evaluation (MW_SMOOTH_PER_VERTEX; else 0 and 1):
    @location(7) smooth_rad: vec3f,  // the smooth terms' radiance (HairShade.soft)
    @location(8) direct: vec4f,      // e^(−n) toward lights 0–3 (HairShade.direct)
}

// The hair's radiance split by where it is evaluated (hair_shade).
struct HairShade {
    sharp: vec3f,   // single scattering Σ_l S·E·cos θ_i·e^(−n_l) (or the flat colour)
    soft: vec3f,    // Σ_l (F − e^(−n_l)·S)·E·cos θ_i (dual scattering), diffuse, ambient
    direct: vec4f,  // e^(−n_l) of lights 0–3 (1 unshadowed)
}

// Lights whose e^(−n) the split evaluation carries from vertex to fragment (HairShade.direct).
const MW_SPLIT_LIGHTS: u32 = 4u;

// The hair's radiance at world point p with world tangent t (any length), colour c and
// cross-section major axis `axis` (world; used by the eccentric analytic path only), split in
// HairShade's parts: `sharp` evaluates the single scattering, `soft` the smooth rest. With `sharp`
// alone (the fragment half of the split evaluation) n is not looked up: each light's e^(−n)
// is `direct_in` (interpolated from the vertices); otherwise it is mw_shadow_light_strands'.
// With dual scattering, F = mw_dual_response(…, S) = e^(−n)·S + mw_dual_response(…, 0)
// (linear in S): the sharp part is e^(−n)·S, the smooth part the response with S = 0.
fn hair_shade(p: vec3f, t: vec3f, c: vec3f, axis: vec3f, sharp: bool, soft: bool,
              direct_in: vec4f) -> HairShade {
    var sh = HairShade(vec3f(0.0), vec3f(0.0), vec4f(1.0));
    if (MW_SHADING == 0u) {
        sh.sharp = frame.diffuse_color * c;
        return sh;
    }
    let given = sharp && !soft;
    let tangent = mw_safe_normalize(t);
    let view = mw_safe_normalize(frame.eye - p);
    let lobes = vec3f(select(0.0, 1.0, MW_LOBE_R), select(0.0, 1.0, MW_LOBE_TT),
                      select(0.0, 1.0, MW_LOBE_TRT));
    let hp = mw_hair_params(hair_material);
    let absorption = select(MW_ABSORB_CHORD, MW_ABSORB_PAPER, MW_ABSORPTION_PAPER);
    // n of the first light: the environment term's depth proxy (mw_dual_environment).
    var n_first = 0.0;
    for (var i = 0u; i < min(MW_LIGHT_COUNT, MW_MAX_LIGHTS); i++) {
        var ls = mw_light_at(lights.lights[i], p);
        // n: expected strands crossed toward the light; t_direct = e^(−n), its direct
        // transmittance.
        var n_strands = 0.0;
        if (MW_SHADOWS != 0u && !given) {
            n_strands = mw_shadow_light_strands(
                shadow_maps, shadow_sampler, shadow_first_depth, shadow_gather_sampler,
                shadow_frames.lights[i], p, MW_SHADOW_LAYERS, MW_SHADOWS == 2u);
        }
        var t_direct = exp(-n_strands);
        let slot = min(i, MW_SPLIT_LIGHTS - 1u);
        if (given) {
            t_direct = direct_in[slot];
        }
        sh.direct[slot] = t_direct;
        n_first = select(n_first, n_strands, i == 0u);
        let angles = mw_hair_angles(ls.dir, view, tangent);
        if (MW_SHADING >= 2u && sharp) {
            var S = vec3f(0.0);
            if (MW_SHADING == 2u) {
                if (MW_N_AXIS_PHI) {
                    S = mw_lut_scattering_phi(lut_m, lut_n, lut_sampler, angles, lobes, MW_RGB);
                } else {
                    S = mw_lut_scattering(lut_m, lut_n, lut_sampler, angles, lobes, MW_RGB);
                }
            }
            if (MW_SHADING == 3u) {
                var phi_h = 0.0;
                if (MW_ECCENTRIC) {
                    phi_h = mw_half_azimuth(ls.dir, view, tangent, axis);
                }
                S = mw_analytic_scattering(angles, phi_h, hp, hair_material.eccentricity,
                                           lobes, absorption, MW_TRT_CAUSTIC, MW_ECCENTRIC);
            }
            sh.sharp += mw_specular_radiance(S, ls.irradiance * t_direct, angles.x);
        }
        if (MW_SHADING >= 2u && soft && MW_MULTIPLE_SCATTERING) {
            let theta_i = mw_safe_asin(angles.x);
            let theta_r = mw_safe_asin(angles.y);
            var F = vec3f(0.0);
            if (MW_DUAL_TABLE) {
                F = mw_dual_response_table(lut_dual_response, lut_sampler, theta_i, theta_r,
                                           n_strands);
            } else {
                let d = mw_dual_sample(lut_dual, lut_sampler, theta_i, 0.5 * (theta_r - theta_i));
                F = mw_dual_response(angles.x, angles.y, angles.w, n_strands, vec3f(0.0), d,
                                     hp.alpha, hp.beta, hp.longitudinal == MW_LONGITUDINAL_PAPER);
            }
            sh.soft += mw_specular_radiance(F, ls.irradiance, angles.x);
        }
        if (MW_DIFFUSE && soft) {
            sh.soft += mw_diffuse_radiance(angles.x, ls.irradiance * t_direct,
                                             frame.diffuse_color, frame.diffuse_strength, c);
        }
    }
    if (MW_AMBIENT && soft) {
        if (MW_SHADING >= 2u) {
            sh.soft += mw_dual_environment(lut_dual, lut_sampler, frame.ambient_color,
                                             mw_safe_asin(dot(view, tangent)), n_first);
        } else {
            sh.soft += mw_ambient_radiance(frame.ambient_color, c);
        }
    }
    sh.soft = min(sh.soft, vec3f(MW_HDR_MAX));
    return sh;
}

// Radiance of the hair at world point p, every term evaluated here (hair_shade's parts
// summed), capped at MW_HDR_MAX.
fn hair_radiance(p: vec3f, t: vec3f, c: vec3f, axis: vec3f) -> vec3f {
    let sh = hair_shade(p, t, c, axis, true, true, vec4f(1.0));
    return min(sh.sharp + sh.soft, vec3f(MW_HDR_MAX));
}

// The vertex stage of the hair (vs_hair of entry_hair_lines.wgsl, vs_hair_oit of
// entry_hair_oit.wgsl): object → world → clip, and with MW_PER_VERTEX the shaded radiance in
// place of the colour; with MW_SMOOTH_PER_VERTEX the smooth terms and each light's e^(−n)
// (hair_shade without the sharp part).
fn hair_vertex(v: HairVertexIn) -> HairVertexOut {
    let world = (frame.model * vec4f(v.position, 1.0)).xyz;
    let tangent = mw_safe_normalize((frame.model * vec4f(v.tangent, 0.0)).xyz);
    var out: HairVertexOut;
    out.clip = frame.view_proj * vec4f(world, 1.0);
    out.world = world;
    out.tangent = tangent;
    out.color = v.color;
    out.axis = (frame.model * vec4f(v.axis, 0.0)).xyz;
    out.smooth_rad = vec3f(0.0);
    out.direct = vec4f(1.0);
    if (MW_PER_VERTEX) {
        out.color = hair_radiance(world, tangent, v.color, out.axis);
    } else if (MW_SMOOTH_PER_VERTEX) {
        let sh = hair_shade(world, tangent, v.color, out.axis, false, true, vec4f(1.0));
        out.smooth_rad = sh.soft;
        out.direct = sh.direct;
    }
    return out;
}

// The coverage varyings of a vertex at a centreline point (hair_vertex's `h`, radius r
// in scene units): its pixel position, the world tangent's screen direction and the projected
// width (mw_coverage.wgsl).
fn hair_raster(h: HairVertexOut, radius: f32) -> HairVertexOut {
    var out = h;
    let vp = strand_raster.viewport;
    out.screen_px = mw_clip_to_px(h.clip, vp);
    out.dir_px = mw_clip_dir_to_px(h.clip, frame.view_proj * vec4f(h.tangent, 0.0), vp);
    out.width_px = mw_strand_width_px(radius, h.clip.w, strand_raster.focal_px);
    return out;
}

// The fragment's radiance (fs_hair of entry_hair_lines.wgsl, fs_hair_oit of
// entry_hair_oit.wgsl): the interpolated per-vertex radiance with MW_PER_VERTEX; with
// MW_SMOOTH_PER_VERTEX the sharp part here (with the interpolated e^(−n)) plus the
// interpolated smooth part; else hair_radiance of the interpolated values.
fn hair_fragment_radiance(f: HairVertexOut) -> vec3f {
    if (MW_PER_VERTEX) {
        return f.color;
    }
    if (MW_SMOOTH_PER_VERTEX) {
        let sh = hair_shade(f.world, f.tangent, f.color, f.axis, true, false, f.direct);
        return min(sh.sharp + f.smooth_rad, vec3f(MW_HDR_MAX));
    }
    return hair_radiance(f.world, f.tangent, f.color, f.axis);
}
