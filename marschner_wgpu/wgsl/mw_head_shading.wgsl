// requires: mw_constants.wgsl, mw_shadow.wgsl, mw_dual.wgsl
//
// mw_head_shading.wgsl — radiance of the opaque head: a Lambert surface lit by the scene's
// lights, each times its shadow transmittance, and by the environment term of the hair (a
// uniform sky). Float64 twins: marschner_wgpu.model.head_shading (tests/render/
// test_head_light.py holds them together).
//
// Symbols
//   ρ    head albedo (linear RGB, head.color);  N  unit surface normal (turned toward the
//        eye for back faces);  L  unit vector toward a light;  E  its irradiance (colour ×
//        intensity, mw_light_at);  n  the strands crossed toward the light
//        (mw_shadow_light_strands: the hair's strands in front, and the head's own depth map);
//        T  its transmittance per channel (mw_head_transmittance): e^(−n), or with multiple
//        scattering e^(−n(1 − ā_f)) — the crossings are Poisson of mean n and each passes
//        ā_f of what it intercepts on forward (the hair's dual-scattering forward albedo, TT
//        mostly: light through blond hair reaches the face), E[ā_f^N] = e^(−n(1 − ā_f)). No
//        density factor d_f: a Lambert receiver integrates over the forward spread, so none
//        of that light is lost to direction. ā_f is lut_dual's a_f averaged over the fibre's
//        inclination θ (cos θ weights, MW_HEAD_FORWARD_SAMPLES midpoints: the strands' angle
//        to the light is not known at a head point).
//   A    ambient_color: the radiance of a uniform sky (the hair's environment term,
//        mw_dual_environment); w ∈ {0, 1} whether the plan has the ambient term.
//
// Radiance
//   L_o = Σ_l (ρ/π)·E_l·T_l·max(N·L_l, 0)     (mw_head_lambert, per light, T_l per channel)
//       + w·ρ·A                                (mw_head_environment)
// The environment term: ∫ over the hemisphere of (ρ/π)·A·cos θ dω = ρ·A, with no occlusion
// (a uniform sky seen whole: the hair's own ambient term is not occluded by the head either).
//
// Receiver offset (mw_head_shadow_point): the head reads its own shadow from the head depth
// layer of the deep maps (a receiver behind the first head surface seen from the light, by
// more than one plane spacing Δ, is unlit). On a surface sloped against the light the depth
// map's 2×2 bilinear footprint holds depths up to ≈ s·tan θ nearer the light than the
// receiver (s the texel size), which would shadow the surface by itself (acne). The receiver
// is therefore moved MW_HEAD_SHADOW_NORMAL_OFFSET texels along its normal N turned toward the
// light (normal-offset shadow mapping), clear of the depths of its footprint. Measured on a
// sphere (tests/render/test_head_light.py): with the offset ≤ 1 % of the pixels with
// N·L ≥ 0.1 darken by itself, without it 1.1 % (head-on light) to 23 % (grazing light). Opacity maps draw the head into the planes
// (MW_SHADOW_HEAD_OPACITY strands per fragment), so there the receiver is moved further,
// MW_HEAD_SHADOW_PLANE_OFFSET plane spacings toward the light, so that its own fragment does
// not enter the planes it reads (which it would within ½Δ: mw_shadow_opacity reads O(z − ½Δ)
// interpolated between planes): a cost there is that hair within Δ of the scalp casts less.

// Normal offset of a head receiver, in shadow-map texels s.
const MW_HEAD_SHADOW_NORMAL_OFFSET: f32 = 1.5;
// Opacity maps only: extra offset of a head receiver toward the light, in plane spacings Δ.
const MW_HEAD_SHADOW_PLANE_OFFSET: f32 = 1.0;
// Midpoints over θ ∈ (−π/2, π/2) of the forward-albedo average.
const MW_HEAD_FORWARD_SAMPLES: u32 = 8u;

// One light's Lambert radiance (ρ/π)·E·T·max(N·L, 0); n, l unit; T per channel.
fn mw_head_lambert(albedo: vec3f, n: vec3f, l: vec3f, irradiance: vec3f,
                   transmittance: vec3f) -> vec3f {
    let t = clamp(transmittance, vec3f(0.0), vec3f(1.0));
    return albedo * (1.0 / MW_PI) * irradiance * t * max(dot(n, l), 0.0);
}

// T of a head receiver behind n strands: e^(−n(1 − ā_f)) when `forward`, else e^(−n)
// (n clamped to [0, 88], ā_f to [0, 1]).
fn mw_head_transmittance(n_strands: f32, forward_albedo: vec3f, forward: bool) -> vec3f {
    let n = min(max(n_strands, 0.0), 88.0);
    let a = select(vec3f(0.0), clamp(forward_albedo, vec3f(0.0), vec3f(1.0)), forward);
    return exp(-n * (vec3f(1.0) - a));
}

// ā_f: lut_dual's a_f (row 0) averaged over θ_k = π((k + ½)/K − ½), k < K =
// MW_HEAD_FORWARD_SAMPLES, with weights cos θ_k / Σ cos θ_k.
fn mw_head_forward_albedo(t: texture_2d<f32>, s: sampler) -> vec3f {
    var sum = vec3f(0.0);
    var wsum = 0.0;
    for (var k = 0u; k < MW_HEAD_FORWARD_SAMPLES; k++) {
        let theta = MW_PI * ((f32(k) + 0.5) / f32(MW_HEAD_FORWARD_SAMPLES) - 0.5);
        let w = cos(theta);
        sum += w * mw_dual_row(t, s, theta, 0u);
        wsum += w;
    }
    return sum / wsum;
}

// The environment term w·ρ·A of a Lambert surface under a uniform sky of radiance A.
fn mw_head_environment(albedo: vec3f, ambient_color: vec3f, weight: f32) -> vec3f {
    return weight * albedo * ambient_color;
}

// World length of one unit of light clip depth z (the light frame's depth range):
// view_proj's z row is forward/depth_range.
fn mw_head_shadow_depth_range(light: MwShadowLight) -> f32 {
    let row = vec3f(light.view_proj[0][2], light.view_proj[1][2], light.view_proj[2][2]);
    return 1.0 / max(length(row), 1.0e-30);
}

// The point at which a head receiver at p (unit normal n, unit L toward the light) reads its
// shadow: p + N'·(MW_HEAD_SHADOW_NORMAL_OFFSET·s), N' = n turned toward the light
// (sign(N·L)), plus, for opacity maps (deep = false), MW_HEAD_SHADOW_PLANE_OFFSET·Δ toward
// the light (Δ in world units: layer_depth × the depth range).
fn mw_head_shadow_point(light: MwShadowLight, p: vec3f, n: vec3f, l: vec3f,
                        deep: bool) -> vec3f {
    let toward = select(-n, n, dot(n, l) >= 0.0);
    let planes = select(MW_HEAD_SHADOW_PLANE_OFFSET, 0.0, deep)
        * light.layer_depth * mw_head_shadow_depth_range(light);
    return p + toward * (MW_HEAD_SHADOW_NORMAL_OFFSET * light.texel_size) + l * planes;
}
