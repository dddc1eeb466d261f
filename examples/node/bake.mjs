// bake.mjs — bake marschner_wgpu's Marschner LUTs with Dawn (npm `webgpu`), using only the
// plain WGSL files: entry_bake_m.wgsl / entry_bake_n.wgsl composed from their `// requires:`
// headers, their override constants, and the uniform struct MwMarschnerParams
// (mw_marschner.wgsl, bound by bind_bake.wgsl) whose byte layout is computed here from the WGSL
// text itself (the struct is the source of truth).
//
// What it does (the same as marschner_wgpu/bake/__init__.py, minus the copy into textures):
//   binding 0  uniform MwMarschnerParams, filled field by field at the offsets parsed from the
//              WGSL
//   binding 1  storage array<u32>: the staging buffer, rows padded to 256 bytes
//   overrides  MW_LUT_WIDTH = MW_LUT_HEIGHT = size, MW_WG_X = MW_WG_Y = 8, MW_OUTPUT_F16,
//              MW_LOBE_R/TT/TRT, and for bake_n MW_RGB, MW_TRT_CAUSTIC, MW_ABSORPTION_PAPER,
//              MW_SUPERSAMPLE
//   dispatch   ⌈size/8⌉ × ⌈size/8⌉ workgroups per LUT
// then reads the staging buffers back and strips the row padding.
//
// Output (--out DIR):
//   DIR/lut_m.f32   float32 little-endian, shape (H_m, W_m, 4): (M_R, M_TT, M_TRT, cos θ_d)
//   DIR/lut_n.f32   float32 little-endian, shape (layers, H_n, W_n, 4), the lut_n texture layout
//                   (docs/lut-format.md): single-channel 1 layer (N_R, N_TT, N_TRT, 0); RGB
//                   2 layers (N_R, N_TT.rgb), (N_TRT.rgb, 0)  [1 layer when TRT is disabled]
//   DIR/meta.json   sizes, layers, overrides, the uniform values and offsets, the adapter
// Rows index y (sin θ_r, cos θ_d), columns x (sin θ_i, cos φ), as in the npz format.
//
// Where Dawn executes: backend=opengl (default) on Mesa llvmpipe needs EGL_PLATFORM=surfaceless
// (set here when unset) and featureLevel 'compatibility'. backend=vulkan needs Mesa ≥ 25.
// backend=null does not execute shaders and is refused.
//
// Usage:
//   node examples/node/bake.mjs --out DIR [--uniform U.json] [--m-size 64] [--n-size 64]
//        [--format rgba32float|rgba16float] [--supersample 1] [--lobes R,TT,TRT]
//        [--rgb true|false] [--trt caustic|plain] [--absorption chord|paper]
//        [--backend opengl|opengles|vulkan]
// U.json: { "sigma_a": [r, g, b], "eta": η, "alpha": [..3 rad], "glint_scale": k_G,
//           "beta": [..3 rad], "caustic_width": rad, "caustic_fade": Δη', "caustic_limit": Δh_M }
// (the MwMarschnerParams field names; `_pad*` fields may be omitted, and so may "eccentricity",
// which the bake ignores: 1 is written). Python writes it with
// marschner_wgpu.bake.marschner_params_array(params). Without --uniform the defaults below are
// used.
// --rgb defaults to false when the three sigma_a values are equal, true otherwise (pass it
// explicitly to match a MarschnerParams whose scalar/RGB kind you know).

import { mkdirSync, readFileSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { parseArgs } from 'node:util';
import { compose } from './compose.mjs';

// MarschnerParams() defaults of marschner_wgpu 0.1 as MwMarschnerParams values ([M03] Table 1:
// α_R = −7.5°, α_TT = −α_R/2, α_TRT = −3α_R/2, β_R = 7.5°, β_TT = β_R/2, β_TRT = 2β_R; η = 1.55;
// w_c = 15°, Δη' = 0.3, Δh_M = 0.5; σ_a: the package's default brown).
const DEG = Math.PI / 180;
const DEFAULT_UNIFORM = {
  sigma_a: [0.5447, 0.9061, 1.781], eta: 1.55,
  alpha: [-7.5 * DEG, 3.75 * DEG, 11.25 * DEG], glint_scale: 1.0,
  beta: [7.5 * DEG, 3.75 * DEG, 15 * DEG], caustic_width: 15 * DEG,
  caustic_fade: 0.3, caustic_limit: 0.5,
};
// MwMarschnerParams fields the bake does not read, with the value written when omitted.
const UNREAD_BY_BAKE = { eccentricity: 1.0 };
const WG = [8, 8];

const { values: opt } = parseArgs({
  options: {
    out: { type: 'string' }, uniform: { type: 'string' },
    'm-size': { type: 'string', default: '64' }, 'n-size': { type: 'string', default: '64' },
    format: { type: 'string', default: 'rgba32float' },
    supersample: { type: 'string', default: '1' }, lobes: { type: 'string', default: 'R,TT,TRT' },
    rgb: { type: 'string' }, trt: { type: 'string', default: 'caustic' },
    absorption: { type: 'string', default: 'chord' },
    backend: { type: 'string', default: 'opengl' },
  },
});
const die = (msg, code = 2) => { console.error(`bake.mjs: ${msg}`); process.exit(code); };
if (!opt.out) die('--out DIR is required');
const mSize = Number(opt['m-size']);
const nSize = Number(opt['n-size']);
const k = Number(opt.supersample);
for (const [n, v, lo, hi] of [['m-size', mSize, 16, 2048], ['n-size', nSize, 16, 2048],
                              ['supersample', k, 1, 8]]) {
  if (!Number.isInteger(v) || v < lo || v > hi) die(`--${n} = ${v}: expected an integer ${lo} … ${hi}`);
}
if (!['rgba32float', 'rgba16float'].includes(opt.format)) die(`--format ${opt.format}: expected rgba32float or rgba16float`);
if (!['caustic', 'plain'].includes(opt.trt)) die(`--trt ${opt.trt}: expected caustic or plain`);
if (!['chord', 'paper'].includes(opt.absorption)) die(`--absorption ${opt.absorption}: expected chord or paper`);
const lobes = opt.lobes.split(',').map((s) => s.trim()).filter(Boolean);
if (lobes.some((l) => !['R', 'TT', 'TRT'].includes(l))) die(`--lobes ${opt.lobes}: expected names from R,TT,TRT`);
if (opt.backend === 'null') die('backend=null validates but does not execute shaders: use opengl');

const uniformValues = opt.uniform ? JSON.parse(readFileSync(opt.uniform, 'utf8')) : DEFAULT_UNIFORM;
const sig = uniformValues.sigma_a;
const rgb = opt.rgb !== undefined ? opt.rgb === 'true'
  : !(Array.isArray(sig) && sig[0] === sig[1] && sig[1] === sig[2]);
const f16 = opt.format === 'rgba16float';

// ---- the uniform layout, from the WGSL struct ------------------------------------------------
// WGSL alignment/size of the scalar and vector types MwMarschnerParams may use (WGSL §14.4.1).
const TYPES = {
  f32: [4, 4, 1], u32: [4, 4, 1], i32: [4, 4, 1],
  vec2f: [8, 8, 2], vec3f: [16, 12, 3], vec4f: [16, 16, 4],
  'vec2<f32>': [8, 8, 2], 'vec3<f32>': [16, 12, 3], 'vec4<f32>': [16, 16, 4],
};

/** [{ name, type, offset, count }] and size of `struct NAME` in `code`. */
function structLayout(code, name) {
  const m = new RegExp(`struct\\s+${name}\\s*\\{([^}]*)\\}`).exec(code);
  if (!m) throw new Error(`struct ${name} not found in the WGSL`);
  const body = m[1].replace(/\/\/[^\n]*/g, '');
  const fields = [];
  let offset = 0;
  let maxAlign = 1;
  for (const decl of body.split(',').map((s) => s.trim()).filter(Boolean)) {
    const fm = /^([A-Za-z_][A-Za-z0-9_]*)\s*:\s*([A-Za-z0-9_<>]+)$/.exec(decl.replace(/\s+/g, ' '));
    if (!fm || !(fm[2] in TYPES)) throw new Error(`struct ${name}: cannot lay out field '${decl}'`);
    const [align, size, count] = TYPES[fm[2]];
    offset = Math.ceil(offset / align) * align;
    fields.push({ name: fm[1], type: fm[2], offset, count });
    offset += size;
    maxAlign = Math.max(maxAlign, align);
  }
  return { fields, size: Math.ceil(offset / maxAlign) * maxAlign };
}

function packUniform(layout, values) {
  const known = new Set(layout.fields.map((f) => f.name));
  const unknown = Object.keys(values).filter((key) => !known.has(key));
  if (unknown.length) throw new Error(`unknown MwMarschnerParams field(s) ${unknown.join(', ')}; expected ${[...known].join(', ')}`);
  const buf = new ArrayBuffer(layout.size);
  const view = new DataView(buf);
  for (const f of layout.fields) {
    let v = values[f.name];
    if (v === undefined) {
      if (f.name.startsWith('_pad')) v = 0;
      else if (f.name in UNREAD_BY_BAKE) v = UNREAD_BY_BAKE[f.name];
      else throw new Error(`MwMarschnerParams.${f.name} (${f.type}) is missing from the uniform values`);
    }
    const arr = Array.isArray(v) ? v : [v];
    if (arr.length !== f.count) throw new Error(`MwMarschnerParams.${f.name}: expected ${f.count} value(s), got ${arr.length}`);
    arr.forEach((x, i) => {
      if (f.type === 'u32') view.setUint32(f.offset + 4 * i, x, true);
      else if (f.type === 'i32') view.setInt32(f.offset + 4 * i, x, true);
      else view.setFloat32(f.offset + 4 * i, x, true);
    });
  }
  return buf;
}

function halfToFloat(h) {
  const s = h & 0x8000 ? -1 : 1;
  const e = (h >> 10) & 0x1f;
  const f = h & 0x3ff;
  if (e === 0) return s * f * 2 ** -24;
  if (e === 31) return f ? NaN : s * Infinity;
  return s * (1 + f / 1024) * 2 ** (e - 15);
}

// ---- Dawn ----------------------------------------------------------------------------------
process.env.EGL_PLATFORM ??= 'surfaceless';
let webgpu;
try {
  webgpu = await import('webgpu');
} catch (e) {
  die(`the npm package 'webgpu' (Dawn) is not installed: run 'npm install' (${e.message.split('\n')[0]})`);
}
Object.assign(globalThis, webgpu.globals);
const gpu = webgpu.create([`backend=${opt.backend}`]);
const compat = opt.backend === 'opengl' || opt.backend === 'opengles';
const adapter = await gpu.requestAdapter(compat ? { featureLevel: 'compatibility' } : {});
if (!adapter) {
  // Exit status 3: "Dawn cannot execute here" (tests turn it into a skip with this message).
  die(`Dawn found no ${opt.backend} adapter (for OpenGL on Mesa: EGL_PLATFORM=surfaceless, ` +
      `packages libegl1 libegl-mesa0 libgl1-mesa-dri; for Vulkan: Mesa >= 25)`, 3);
}
const device = await adapter.requestDevice();
const errors = [];
device.addEventListener?.('uncapturederror', (ev) => errors.push(ev.error.message));

const mCode = compose('entry_bake_m.wgsl').code;
const nCode = compose('entry_bake_n.wgsl').code;
const layout = structLayout(mCode, 'MwMarschnerParams');
const uniformBytes = packUniform(layout, uniformValues);
const uniform = device.createBuffer({ label: 'MwMarschnerParams', size: layout.size,
                                      usage: GPUBufferUsage.UNIFORM | GPUBufferUsage.COPY_DST });
device.queue.writeBuffer(uniform, 0, uniformBytes);

const common = (size) => ({
  MW_LUT_WIDTH: size, MW_LUT_HEIGHT: size, MW_WG_X: WG[0], MW_WG_Y: WG[1],
  MW_OUTPUT_F16: f16 ? 1 : 0,
  MW_LOBE_R: lobes.includes('R') ? 1 : 0, MW_LOBE_TT: lobes.includes('TT') ? 1 : 0,
  MW_LOBE_TRT: lobes.includes('TRT') ? 1 : 0,
});
const nLayers = rgb && lobes.includes('TRT') ? 2 : 1;
const jobs = [
  { name: 'entry_bake_m.wgsl', entry: 'mw_bake_m', code: mCode, size: mSize, layers: 1,
    constants: common(mSize) },
  { name: 'entry_bake_n.wgsl', entry: 'mw_bake_n', code: nCode, size: nSize, layers: nLayers,
    constants: { ...common(nSize), MW_RGB: rgb ? 1 : 0, MW_TRT_CAUSTIC: opt.trt === 'caustic' ? 1 : 0,
                 MW_ABSORPTION_PAPER: opt.absorption === 'paper' ? 1 : 0, MW_SUPERSAMPLE: k } },
];

device.pushErrorScope('validation');
const encoder = device.createCommandEncoder({ label: 'lut bake' });
const pass = encoder.beginComputePass({ label: 'lut bake' });
for (const job of jobs) {
  const module = device.createShaderModule({ label: job.name, code: job.code });
  const pipeline = device.createComputePipeline({
    label: job.name, layout: 'auto',
    compute: { module, entryPoint: job.entry, constants: job.constants },
  });
  job.rowBytes = Math.ceil((job.size * (f16 ? 8 : 16)) / 256) * 256;
  const bytes = job.rowBytes * job.size * job.layers;
  job.staging = device.createBuffer({ label: `${job.name} staging`, size: bytes,
                                      usage: GPUBufferUsage.STORAGE | GPUBufferUsage.COPY_SRC });
  job.readback = device.createBuffer({ label: `${job.name} readback`, size: bytes,
                                       usage: GPUBufferUsage.MAP_READ | GPUBufferUsage.COPY_DST });
  pass.setPipeline(pipeline);
  pass.setBindGroup(0, device.createBindGroup({
    layout: pipeline.getBindGroupLayout(0),
    entries: [{ binding: 0, resource: { buffer: uniform } },
              { binding: 1, resource: { buffer: job.staging } }],
  }));
  pass.dispatchWorkgroups(Math.ceil(job.size / WG[0]), Math.ceil(job.size / WG[1]));
}
pass.end();
for (const job of jobs) encoder.copyBufferToBuffer(job.staging, 0, job.readback, 0, job.readback.size);
device.queue.submit([encoder.finish()]);
const scopeError = await device.popErrorScope();
if (scopeError) die(`Dawn validation error: ${scopeError.message}`, 1);

mkdirSync(opt.out, { recursive: true });
for (const job of jobs) {
  await job.readback.mapAsync(GPUMapMode.READ);
  const raw = job.readback.getMappedRange();
  const out = new Float32Array(job.layers * job.size * job.size * 4);
  for (let row = 0; row < job.layers * job.size; row++) {
    const base = row * job.rowBytes;
    const dst = row * job.size * 4;
    if (f16) {
      const h = new Uint16Array(raw, base, job.size * 4);
      for (let i = 0; i < h.length; i++) out[dst + i] = halfToFloat(h[i]);
    } else {
      out.set(new Float32Array(raw, base, job.size * 4), dst);
    }
  }
  job.readback.unmap();
  writeFileSync(join(opt.out, job.name === 'entry_bake_m.wgsl' ? 'lut_m.f32' : 'lut_n.f32'),
                Buffer.from(out.buffer));
}
if (errors.length) die(`Dawn reported: ${errors.join('; ')}`, 1);

const info = adapter.info ?? {};
const meta = {
  m_size: mSize, n_size: nSize, n_layers: nLayers, rgb, format: opt.format, supersample: k,
  lobes, trt: opt.trt, absorption: opt.absorption,
  lut_m: { file: 'lut_m.f32', shape: [mSize, mSize, 4], constants: jobs[0].constants },
  lut_n: { file: 'lut_n.f32', shape: [nLayers, nSize, nSize, 4], constants: jobs[1].constants },
  uniform: { values: uniformValues, layout: layout.fields, size: layout.size },
  adapter: { backend: opt.backend, vendor: info.vendor, architecture: info.architecture,
             device: info.device, description: info.description },
};
writeFileSync(join(opt.out, 'meta.json'), JSON.stringify(meta, null, 2));
console.log(`bake.mjs: ${opt.backend} (${info.description || info.device || 'unknown adapter'}): ` +
            `lut_m ${mSize}², lut_n ${nSize}² × ${nLayers} → ${opt.out}`);
device.destroy();
process.exit(0);
