// The import graph of the GUI's modules (src/**/*.ts, *.tsx), read from the tree, and its circles: every relative
// `import … from './x'`, `export … from './x'` and `import('./x')`, type-only imports included (a type import ties
// the modules together as much as any). Prints each circle (a strongly connected component of more than one
// module); exit status 1 if there is one. Usage: node tools/import-circles.mjs
import { existsSync, readdirSync, readFileSync, statSync } from 'node:fs';
import { dirname, join, relative, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';

const SRC = join(dirname(fileURLToPath(import.meta.url)), '..', 'src');

function files(dir) {
  return readdirSync(dir).flatMap((n) => {
    const p = join(dir, n);
    return statSync(p).isDirectory() ? files(p) : /\.tsx?$/.test(n) ? [p] : [];
  });
}

/** The module file a relative specifier names (`./x` → x.ts, x.tsx or x/index.ts), if it is one of ours. */
function target(from, spec) {
  const base = resolve(dirname(from), spec);
  return [base, `${base}.ts`, `${base}.tsx`, join(base, 'index.ts')].find((p) => existsSync(p) && statSync(p).isFile());
}

const graph = new Map();
for (const f of files(SRC)) {
  const text = readFileSync(f, 'utf8').replace(/\/\*[\s\S]*?\*\//g, '').replace(/^\s*\/\/.*$/gm, '');
  const specs = [...text.matchAll(/(?:\bfrom\s*|\bimport\s*\(\s*|^\s*import\s+)['"](\.[^'"]+)['"]/gm)].map((m) => m[1]);
  graph.set(f, new Set(specs.map((s) => target(f, s)).filter((t) => t && t !== f)));
}

// Tarjan's strongly connected components.
let index = 0;
const idx = new Map();
const low = new Map();
const stack = [];
const on = new Set();
const circles = [];
function visit(v) {
  idx.set(v, index);
  low.set(v, index++);
  stack.push(v);
  on.add(v);
  for (const w of graph.get(v) ?? []) {
    if (!idx.has(w)) {
      visit(w);
      low.set(v, Math.min(low.get(v), low.get(w)));
    } else if (on.has(w)) low.set(v, Math.min(low.get(v), idx.get(w)));
  }
  if (low.get(v) === idx.get(v)) {
    const c = [];
    let w;
    do {
      w = stack.pop();
      on.delete(w);
      c.push(w);
    } while (w !== v);
    if (c.length > 1) circles.push(c);
  }
}
for (const v of graph.keys()) if (!idx.has(v)) visit(v);

for (const c of circles) console.log(`circle: ${c.map((f) => relative(SRC, f)).sort().join(' ↔ ')}`);
console.log(`${graph.size} modules, ${circles.length} circle(s)`);
process.exit(circles.length ? 1 : 0);
