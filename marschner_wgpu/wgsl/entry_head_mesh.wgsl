// requires: mw_hair_shading.wgsl
//
// entry_head_mesh.wgsl — entry file of the opaque head pass, drawn before the hair into the
// same HDR colour and depth targets so that the head occludes the hair behind it.
//
// Shading (not physics, a backdrop): Lambert plus ambient,
//   L_o = (albedo/π)·Σ_l E_l·max(N·L_l, 0) + head_ambient·ambient_color·albedo,
// with the same lights (mw_light_at) as the hair. Back faces are lit with the flipped normal.
//
// Bindings
//   @group(0) @binding(0) frame   uniform MwFrame
//   @group(0) @binding(1) lights  uniform MwLights
// Vertex buffer 0 (stride 24 bytes): @location(0) position, @location(1) normal — float32x3,
// object space (normals transformed with frame.model as directions: uniform scale only).

@group(0) @binding(0) var<uniform> frame: MwFrame;
@group(0) @binding(1) var<uniform> lights: MwLights;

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
    var out = frame.head_ambient * frame.ambient_color * frame.head_color;
    for (var i = 0u; i < min(frame.light_count, MW_MAX_LIGHTS); i++) {
        let ls = mw_light_at(lights.lights[i], f.world);
        out += frame.head_color * (1.0 / MW_PI) * ls.irradiance * max(dot(n, ls.dir), 0.0);
    }
    return vec4f(min(out, vec3f(MW_HDR_MAX)), 1.0);
}
