// requires: mw_constants.wgsl, mw_shadow.wgsl
//
// mw_head_shading.wgsl — radiance of the opaque head: a Lambert surface lit by the scene's
// lights, each times its shadow transmittance, and by the environment term of the hair (a
// uniform sky). Float64 twins: marschner_wgpu.model.head_shading (tests/render/
// test_head_light.py holds them together).
//
// Symbols
//   ρ    head albedo (linear RGB, head.color);  N  unit surface normal (turned toward the
//        eye for back faces);  L  unit vector toward a light;  E  its irradiance (colour ×
//        intensity, mw_light_at);  T  = exp(−n), the light's shadow transmittance at the
//        receiver (mw_shadow_light_strands: the hair's strands in front, and the head's own
//        depth map).
//   A    ambient_color: the radiance of a uniform sky (the hair's environment term,
//        mw_dual_environment); w ∈ {0, 1} whether the plan has the ambient term.
//
// Radiance
//   L_o = Σ_l (ρ/π)·E_l·T_l·max(N·L_l, 0)     (mw_head_lambert, per light)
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

// One light's Lambert radiance (ρ/π)·E·T·max(N·L, 0); n, l unit.
fn mw_head_lambert(albedo: vec3f, n: vec3f, l: vec3f, irradiance: vec3f,
                   transmittance: f32) -> vec3f {
    let t = clamp(transmittance, 0.0, 1.0);
    return albedo * (1.0 / MW_PI) * irradiance * (t * max(dot(n, l), 0.0));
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
