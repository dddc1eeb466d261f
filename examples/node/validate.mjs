// validate.mjs — validate every WGSL file of marschner_wgpu with Tint (Dawn's WGSL compiler),
// a second implementation beside naga (wgpu-py), so that the files stay in the WGSL both accept.
//
// Each file under wgsl/ is composed ALONE from its own `// requires:` header (compose.mjs) and
// compiled with createShaderModule on Dawn's null backend (`create(['backend=null'])`: the full
// Tint front end — parse, resolve, uniformity analysis — without executing anything). Compute
// entry points are also turned into pipelines (layout 'auto', default override values), which
// runs the checks that depend on override values (workgroup size, binding use).
//
// Output: one line per file, `ok   NAME  (...)` or `FAIL NAME  (...)`, followed for a failure by
// one indented line per message, `wgsl/FILE:LINE:COL: error: MESSAGE` (the position mapped back
// from the composed source to the original file), and the offending source line.
// Exit status: 0 when every file is valid, 1 when any file has an error, 2 when Dawn is missing.
//
// Usage: node examples/node/validate.mjs [FILE.wgsl ...]    (default: every file)
//        MW_WGSL_DIR=/some/dir node examples/node/validate.mjs   (another folder of .wgsl files)

import { readFileSync } from 'node:fs';
import { join, relative } from 'node:path';
import { compose, listFiles, locate, WGSL_DIR } from './compose.mjs';

let webgpu;
try {
  webgpu = await import('webgpu');
} catch (e) {
  console.error(`validate.mjs: the npm package 'webgpu' (Dawn) is not installed: run 'npm install' ` +
                `in the repository root (${e.message.split('\n')[0]})`);
  process.exit(2);
}
Object.assign(globalThis, webgpu.globals);

const gpu = webgpu.create(['backend=null']);
const adapter = await gpu.requestAdapter();
if (!adapter) {
  console.error("validate.mjs: Dawn's null backend gave no adapter");
  process.exit(2);
}
const device = await adapter.requestDevice();

const shown = (dirFile) => {
  const rel = relative(process.cwd(), join(WGSL_DIR, dirFile));
  return rel.startsWith('..') ? join(WGSL_DIR, dirFile) : rel;
};

// Compute entry-point names of a composed source (entry files only; library files have none).
function computeEntryPoints(code) {
  const names = [];
  const re = /@compute[\s\S]*?\bfn\s+([A-Za-z_][A-Za-z0-9_]*)/g;
  for (let m; (m = re.exec(code)) !== null;) names.push(m[1]);
  return names;
}

// Messages of one module: [{ type, file, line, col, text, source }].
async function check(name) {
  const { code, parts } = compose(name);
  const messages = [];
  const lines = code.split('\n');
  const add = (type, text, lineNum = 0, linePos = 0) => {
    const where = lineNum > 0 ? locate(parts, lineNum) : { file: name, line: 0 };
    messages.push({ type, file: where.file, line: where.line, col: linePos, text,
                    source: lineNum > 0 ? lines[lineNum - 1] : undefined });
  };

  device.pushErrorScope('validation');
  const module = device.createShaderModule({ label: name, code });
  const info = await module.getCompilationInfo();
  const scopeError = await device.popErrorScope();
  for (const m of info.messages) add(m.type, m.message, m.lineNum, m.linePos);
  if (scopeError && !info.messages.some((m) => m.type === 'error')) {
    add('error', scopeError.message);
  }

  const entries = computeEntryPoints(code);
  if (!messages.some((m) => m.type === 'error')) {
    for (const entryPoint of entries) {
      device.pushErrorScope('validation');
      device.createComputePipeline({ label: `${name}:${entryPoint}`, layout: 'auto',
                                     compute: { module, entryPoint } });
      const e = await device.popErrorScope();
      if (e) add('error', `compute pipeline '${entryPoint}' (default overrides): ${e.message}`);
    }
  }
  return { messages, parts, lineCount: lines.length, entries };
}

const names = process.argv.length > 2 ? process.argv.slice(2) : listFiles();
let failed = 0;
for (const name of names) {
  let result;
  try {
    result = await check(name);
  } catch (e) {
    console.log(`FAIL ${name}  (cannot compose: ${e.message})`);
    failed += 1;
    continue;
  }
  const { messages, parts, lineCount, entries } = result;
  const errors = messages.filter((m) => m.type === 'error');
  const warnings = messages.filter((m) => m.type === 'warning');
  const what = [`${parts.length} file${parts.length > 1 ? 's' : ''}`, `${lineCount} lines`];
  if (entries.length) what.push(`compute pipeline${entries.length > 1 ? 's' : ''} ${entries.join(', ')}`);
  if (errors.length) what.push(`${errors.length} error${errors.length > 1 ? 's' : ''}`);
  if (warnings.length) what.push(`${warnings.length} warning${warnings.length > 1 ? 's' : ''}`);
  console.log(`${errors.length ? 'FAIL' : 'ok  '} ${name}  (${what.join(', ')})`);
  for (const m of messages) {
    if (m.type === 'info') continue;
    const pos = m.line > 0 ? `${shown(m.file)}:${m.line}:${m.col}` : shown(m.file);
    console.log(`    ${pos}: ${m.type}: ${m.text.replace(/\s*\n\s*/g, ' | ')}`);
    if (m.source !== undefined) {
      console.log(`        ${m.source.trimEnd()}`);
      if (m.col > 0) console.log(`        ${' '.repeat(m.col - 1)}^`);
    }
  }
  if (errors.length) failed += 1;
}
console.log(failed ? `Tint: ${failed} of ${names.length} files have errors`
                   : `Tint: all ${names.length} files are valid`);
device.destroy();
process.exit(failed ? 1 : 0);
