// compose.mjs — compose marschner_wgpu's plain WGSL files by following their `// requires:`
// headers, independently of the Python package (marschner_wgpu.wgsl.source does the same).
//
// Every file under wgsl/ starts with `// requires: a.wgsl, b.wgsl` (possibly empty). Composing a
// file = its requirements, recursively, each once, dependencies first, in header order, then the
// file itself. Each part is preceded by a `// ---- name ----` banner line, exactly as the
// Python package writes it, so line numbers in error messages can be mapped back with `locate()`.
//
// Usage as a module:
//   import { compose, locate, listFiles } from './compose.mjs';
//   const { code, parts } = compose('entry_bake_m.wgsl');
// Usage from the command line (prints the composed source):
//   node examples/node/compose.mjs entry_bake_m.wgsl > entry_bake_m.composed.wgsl

import { readFileSync, readdirSync } from 'node:fs';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';

/** The repository's wgsl/ folder (override with the MW_WGSL_DIR environment variable). */
export const WGSL_DIR = resolve(process.env.MW_WGSL_DIR ??
    join(dirname(fileURLToPath(import.meta.url)), '..', '..', 'marschner_wgpu', 'wgsl'));

const REQUIRES = /^\/\/\s*requires:(.*)$/;

/** Names of every .wgsl file in `dir`, sorted. */
export function listFiles(dir = WGSL_DIR) {
  return readdirSync(dir).filter((n) => n.endsWith('.wgsl')).sort();
}

/** The files named on `name`'s first line, in order. Throws if the header is missing. */
export function directRequirements(name, dir = WGSL_DIR) {
  const first = readFileSync(join(dir, name), 'utf8').split('\n', 1)[0].trim();
  const m = REQUIRES.exec(first);
  if (!m) {
    throw new Error(`${name}: the first line must be '// requires: a.wgsl, ...' (may be empty), ` +
                    `found ${JSON.stringify(first)}`);
  }
  return m[1].split(',').map((s) => s.trim()).filter((s) => s.length > 0);
}

/** Every file that must precede `name`, each once, dependencies first. Throws on a cycle. */
export function requirements(name, dir = WGSL_DIR) {
  const order = [];
  const visit = (n, stack) => {
    if (stack.includes(n)) throw new Error(`WGSL requirement cycle: ${[...stack, n].join(' -> ')}`);
    if (order.includes(n)) return;
    for (const r of directRequirements(n, dir)) visit(r, [...stack, n]);
    order.push(n);
  };
  visit(name, []);
  return order.slice(0, -1);
}

/**
 * Compose `name`: returns { code, parts } where parts[k] = { name, firstLine, lineCount } gives
 * the 1-based line of the composed code at which file k's own first line sits.
 */
export function compose(name, dir = WGSL_DIR) {
  const names = [...requirements(name, dir), name];
  const chunks = [];
  const parts = [];
  let line = 1;
  for (const n of names) {
    const text = readFileSync(join(dir, n), 'utf8');
    const chunk = `// ---- ${n} ----\n${text}`;
    const lineCount = text.split('\n').length;
    parts.push({ name: n, firstLine: line + 1, lineCount });
    chunks.push(chunk);
    line += chunk.split('\n').length; // the "\n" joiner starts the next chunk on a new line
  }
  return { code: chunks.join('\n'), parts };
}

/** Map a 1-based line of composed code back to { file, line } in the original file. */
export function locate(parts, composedLine) {
  for (const p of parts) {
    if (composedLine >= p.firstLine && composedLine < p.firstLine + p.lineCount) {
      return { file: p.name, line: composedLine - p.firstLine + 1 };
    }
  }
  return { file: '<banner>', line: composedLine };
}

if (process.argv[1] && resolve(process.argv[1]) === fileURLToPath(import.meta.url)) {
  const name = process.argv[2];
  if (!name) {
    console.error('usage: node examples/node/compose.mjs FILE.wgsl   (prints the composed source)');
    process.exit(2);
  }
  process.stdout.write(compose(name).code);
}
