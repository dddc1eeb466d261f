// requires: bind_hair.wgsl
//
// entry_hair_lines.wgsl — entry file of the opaque hair pass: strands drawn as 1-pixel line
// strips (topology line-strip, uint32 indices, primitive restart 0xFFFFFFFF between strands),
// shaded per fragment (or per vertex) with mw_hair_shading.wgsl, written to an rgba16float
// HDR target with a depth test against the head. Every fragment counts fully, whatever the
// strand's width: the renderer draws hair with coverage (entry_hair_oit.wgsl,
// entry_hair_ribbon.wgsl) and runs this pass only as the benchmark's baseline; it remains
// the simplest complete hair pass to copy.
//
// References: [M03], [GG2], [CS], [SPEC] — see mw_hair_shading.wgsl.
//
// Bindings, vertex buffer 0 and override constants: bind_hair.wgsl.

@vertex
fn vs_hair(v: HairVertexIn) -> HairVertexOut {
    return hair_vertex(v);
}

@fragment
fn fs_hair(f: HairVertexOut) -> @location(0) vec4f {
    return vec4f(hair_fragment_radiance(f), 1.0);
}
