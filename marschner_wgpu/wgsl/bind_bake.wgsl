// requires: mw_constants.wgsl, mw_math.wgsl, mw_marschner.wgsl
//
// bind_bake.wgsl — bindings, pipeline constants and the texel store shared by the two LUT
// bake entry files (entry_bake_m.wgsl, entry_bake_n.wgsl). Not a library file: it declares
// bindings.
//
// References: docs/lut-format.md (the GPU texture layout and the staging-buffer layout below).
//
// Bindings (group 0)
//   0  uniform MwMarschnerParams     per-bake material parameters (struct in mw_marschner.wgsl;
//                                    eccentricity is ignored: the LUTs are of a round fibre;
//                                    marschner_wgpu.bake fills it through the NumPy structured
//                                    dtype generated from the struct, gpu.structs
//                                    .MARSCHNER_PARAMS_DTYPE); mw_hair_params unpacks it
//   1  storage array<u32>, rw        staging buffer, copied by copy_buffer_to_texture into the
//                                    LUT texture (rgba16float or rgba32float) after the dispatch
//
// Why a staging buffer and not a storage texture: a storage texture's format is part of its
// WGSL type (texture_storage_2d<rgba16float, write>), so one text could serve only one LUT
// format. Writing the texel bytes of either format into a buffer (MW_OUTPUT_F16 selects
// pack2x16float or bitcast) keeps a single plain-WGSL file per LUT; the copy costs one
// buffer-to-texture copy per LUT (measured in marschner_wgpu/bench.py).
//
// Staging layout: texel (x, y) of layer l starts at u32 word
//   (l·MW_LUT_HEIGHT + y)·mw_bake_row_words() + x·(2 for f16 | 4 for f32),
// rows padded to 256 bytes (the bytes_per_row alignment copy_buffer_to_texture requires).
//
// Pipeline constants (override):
//   MW_LUT_WIDTH, MW_LUT_HEIGHT   texels along x (first axis) and y (second axis)
//   MW_WG_X, MW_WG_Y              workgroup size; dispatch ⌈W/MW_WG_X⌉ × ⌈H/MW_WG_Y⌉
//   MW_OUTPUT_F16                 true: rgba16float texel bytes, false: rgba32float
//   MW_LOBE_R, MW_LOBE_TT, MW_LOBE_TRT   enabled lobes; a disabled lobe's channels hold 0

@group(0) @binding(0) var<uniform> mw_bake_params: MwMarschnerParams;
@group(0) @binding(1) var<storage, read_write> mw_bake_out: array<u32>;

override MW_LUT_WIDTH: u32 = 256u;
override MW_LUT_HEIGHT: u32 = 256u;
override MW_WG_X: u32 = 8u;
override MW_WG_Y: u32 = 8u;
override MW_OUTPUT_F16: bool = true;
override MW_LOBE_R: bool = true;
override MW_LOBE_TT: bool = true;
override MW_LOBE_TRT: bool = true;

// u32 words per staging row: W·(8 | 16) bytes rounded up to a multiple of 256 bytes.
fn mw_bake_row_words() -> u32 {
    let bytes = MW_LUT_WIDTH * select(16u, 8u, MW_OUTPUT_F16);
    return ((bytes + 255u) / 256u) * 64u;
}

// Store min(value, MW_LUT_VALUE_MAX) as texel (x, y) of layer `layer`.
fn mw_bake_store(x: u32, y: u32, layer: u32, value: vec4f) {
    let v = min(value, vec4f(MW_LUT_VALUE_MAX));
    let row = (layer * MW_LUT_HEIGHT + y) * mw_bake_row_words();
    if (MW_OUTPUT_F16) {
        let i = row + 2u * x;
        mw_bake_out[i] = pack2x16float(v.xy);
        mw_bake_out[i + 1u] = pack2x16float(v.zw);
    } else {
        let i = row + 4u * x;
        mw_bake_out[i] = bitcast<u32>(v.x);
        mw_bake_out[i + 1u] = bitcast<u32>(v.y);
        mw_bake_out[i + 2u] = bitcast<u32>(v.z);
        mw_bake_out[i + 3u] = bitcast<u32>(v.w);
    }
}
