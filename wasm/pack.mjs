#!/usr/bin/env node
// pack.mjs - writes the npm package's dist/ from js/src and the wasm builds
// (run by `make js`; docs/WASM.md).
//
//   node wasm/pack.mjs --wasm build/wasm/dmc_decoder.wasm [--simd build/wasm/dmc_decoder_simd.wasm]
//                      --famc build/wasm/dmc_decoder_famc.wasm
//                      [--simd-default true|false] --version 0.1.0 [--src js/src] [--out js/dist]
//
// Reads js/src/decoder.js (a function body ending in `return {api}`, with a
// line `// @LOADER@` where a loader goes), the loaders js/src/wasm_*.js and
// js/src/index.d.ts, and writes:
//   dist/index.mjs        ES module, the default entry: loads the one wasm
//                         file it needs from beside it (wasm_fetch.js)
//   dist/index.cjs        CommonJS, the default for require(): reads it (wasm_node.js)
//   dist/dmc_decoder.wasm, dist/dmc_decoder_simd.wasm   the two builds (without FAMC)
//   dist/dmc_decoder_famc.wasm   the FAMC module (scalar), loaded only for FAMC files
//   dist/embedded.mjs     ES module with both builds and the FAMC module
//                         inside as base64 (wasm_embedded.js)
//   dist/dmc_decoder.js   classic script (<script src>: one global, DMC),
//                         and CommonJS when required; embedded too
//   dist/embedded.cjs     CommonJS, embedded: requires dmc_decoder.js
//   dist/index.d.mts, dist/index.d.cts   the types for each
// The JS is minified twice: comments and indentation dropped with Debian's
// acorn (the tokenizer emcc uses), then Debian's terser (local names and the
// internal properties of INTERNAL renamed, what compresses folded). The
// output is a pure function of the inputs (no dates), so rebuilding gives
// the same bytes.
import { createHash } from 'node:crypto';
import { mkdirSync, readFileSync, renameSync, rmSync, writeFileSync } from 'node:fs';
import { createRequire } from 'node:module';
import { join } from 'node:path';

const args = { src: 'js/src', out: 'js/dist', 'simd-default': 'true' };
for (let i = 2; i < process.argv.length; i += 2) {
  const k = process.argv[i].replace(/^--/, '');
  if (!(k in { wasm: 1, simd: 1, famc: 1, 'simd-default': 1, version: 1, src: 1, out: 1 }) ||
      i + 1 >= process.argv.length) {
    console.error(`pack.mjs: bad argument ${process.argv[i]}`);
    process.exit(2);
  }
  args[k] = process.argv[i + 1];
}
if (!args.wasm || !args.famc || !args.version) {
  console.error('pack.mjs: --wasm, --famc and --version are required');
  process.exit(2);
}

// acorn from node's path, else Debian's (emscripten depends on node-acorn)
function loadAcorn() {
  const require = createRequire(import.meta.url);
  try {
    return require('acorn');
  } catch {
    return require('/usr/share/nodejs/acorn');
  }
}
const acorn = loadAcorn();

// terser (Debian's package: make deps), after the token minifier: it
// mangles local names (and INTERNAL's properties) and folds what
// compresses, about 15% of the loader's gzip size; deterministic, so the
// bytes still repeat.
function loadTerser() {
  const require = createRequire(import.meta.url);
  // Debian's terser finds its own dependencies in /usr/share/nodejs, which
  // a Node not from Debian does not search
  if (!(process.env.NODE_PATH || '').split(':').includes('/usr/share/nodejs')) {
    process.env.NODE_PATH = [process.env.NODE_PATH, '/usr/share/nodejs'].filter(Boolean).join(':');
    require('node:module')._initPaths();
  }
  try {
    return require('terser');
  } catch {
    try {
      return require('/usr/share/nodejs/terser');
    } catch {
      // the package still builds and works, only larger (about 0.8 KB
      // gzipped: tests/js/sizes.test.mjs then fails its budgets)
      console.error('pack.mjs: terser not found (Debian package terser: make deps): ' +
                    'the JS is minified without it, and larger');
      return null;
    }
  }
}
const terser = loadTerser();
const KEEP = /webpackIgnore|@vite-ignore/;
// Properties terser may rename too (mangle.properties): those of the
// loader's own objects (the instance wrapper, the session) and the private
// fields (_name) of the public classes, about 0.1 KB of the default entry's
// gzip. A list, not a pattern (/^_/ would take the wasm's _initialize): the
// API's names (index.d.ts), the wasm's exports and imports (looked up by
// name: e._initialize, env), what three.js and the tests read and the
// host's (fs.readFile, process.getBuiltinModule) must keep theirs, and a
// property left off the list only stays long. Checked below: none of them
// is a word of the types or of three.js.
const INTERNAL = ['scratch', 'clearError', 'inputSize', 'u8', 'U8', 'U32', 'I32', 'F32', 'F64', 'fail',
  'stage', 'seen', 'ptr', 'framePtr', 'pick', 'alive', 'raise', 'abandon', '_w', '_s', '_famcNow', '_famc',
  '_load', '_open', '_session', '_originalOrder', '_vertexMap', '_pushOptions'];
for (const file of ['index.d.ts', 'three.d.ts', 'three.js']) {
  const words = new Set(readFileSync(join(args.src, file), 'utf8').match(/[\w$]+/g));
  const clash = INTERNAL.filter((name) => words.has(name));
  if (clash.length) throw new Error(`pack.mjs: ${clash.join(', ')} in js/src/${file}: not internal, take off INTERNAL`);
}
const MANGLE = { properties: { regex: new RegExp(`^(${INTERNAL.map((n) => n.replace(/\$/g, '\\$')).join('|')})$`) } };
async function squeeze(text, module) {
  if (!terser) return text.endsWith('\n') ? text : text + '\n';
  const r = await terser.minify(text, { module, compress: { passes: 2 }, mangle: MANGLE,
    format: { comments: (node, c) => KEEP.test(c.value), quote_style: 3 } });
  return r.code + '\n';
}

// Drops comments and indentation. A line break between two tokens stays
// one (so automatic semicolon insertion reads the code as before), except
// after ; { , ( [ : and before ) ] } , ; . : where no line break can matter;
// other whitespace goes unless the two tokens would run together. Comments
// that bundlers read (webpackIgnore, @vite-ignore) are kept.
function minify(src) {
  const comments = [];
  const tokens = [...acorn.tokenizer(src, { ecmaVersion: 'latest', sourceType: 'module',
    allowReturnOutsideFunction: true, onComment: comments })];
  let out = '', prev = null, c = 0;
  for (const t of tokens) {
    let kept = '';
    for (; c < comments.length && comments[c].start < t.start; c++)
      if (prev && /webpackIgnore|@vite-ignore/.test(comments[c].value)) kept += src.slice(comments[c].start, comments[c].end) + ' ';
    const text = src.slice(t.start, t.end);
    if (prev) {
      const gap = src.slice(prev.end, t.start);
      if (/[\n\r\u2028\u2029]/.test(gap) && !joins(src.slice(prev.start, prev.end), text)) out += '\n' + kept;
      else if (/[\n\r\u2028\u2029]/.test(gap)) out += runTogether(out[out.length - 1], text[0]) ? ' ' + kept : kept;
      else if (kept) out += ' ' + kept;
      else if (gap && runTogether(out[out.length - 1], text[0])) out += ' ';
    }
    out += text;
    prev = t;
  }
  return out;
}

// whether a line break between these two tokens can go
function joins(a, b) {
  return (a.length === 1 && ';{,([:'.includes(a)) || (b.length === 1 && ')]},;.:'.includes(b));
}

// whether two characters would join into one token (a name, a number,
// ++, --, a comment, a regular expression, an HTML-like comment)
function runTogether(a, b) {
  const word = /[\w$\\.\u0080-\uffff]/;
  return (word.test(a) && word.test(b)) || ((a === '+' || a === '-') && a === b) || a === '/' || b === '/' ||
         (a === '<' && b === '!') || (a === '-' && b === '>');
}

function describe(path) {
  const bytes = readFileSync(path);
  if (!WebAssembly.validate(bytes)) throw new Error(`${path} is not valid WebAssembly`);
  return { bytes, info: { bytes: bytes.length, sha256: createHash('sha256').update(bytes).digest('hex') } };
}

const scalar = describe(args.wasm);
const simd = args.simd ? describe(args.simd) : null;
const famc = describe(args.famc);
const build = { wasm: scalar.info, simd: simd ? simd.info : null, simdByDefault: !!simd && args['simd-default'] === 'true' };

function fill(text, values) {
  for (const [key, value] of Object.entries(values)) {
    if (text.split(key).length !== 2) throw new Error(`${key} must occur exactly once`);
    text = text.split(key).join(value);
  }
  return text;
}

const core = readFileSync(join(args.src, 'decoder.js'), 'utf8');
if ((core.match(/^\/\/ @LOADER@.*$/gm) || []).length !== 1) throw new Error('js/src/decoder.js must have one line // @LOADER@');
// The body with a loader, minified, its placeholders filled in.
function body(loader, values = {}) {
  const text = core.replace(/^\/\/ @LOADER@.*$/m, () => readFileSync(join(args.src, loader), 'utf8'));
  return fill(minify(text), {
    '@SIMD_BY_DEFAULT@': String(build.simdByDefault),
    '@VERSION@': args.version,
    '@BUILD@': JSON.stringify(build),
    ...values,
  });
}
const embedded = body('wasm_embedded.js', {
  '@WASM_BASE64@': scalar.bytes.toString('base64'),
  '@WASM_SIMD_BASE64@': simd ? simd.bytes.toString('base64') : '',
  '@WASM_FAMC_BASE64@': famc.bytes.toString('base64'),
});

const names = ['createDecoder', 'DMCError', 'STATUS', 'version', 'simdSupported', 'build'];
const banner = `// dmc-decoder ${args.version}: the WebAssembly decoder of .dmc animated meshes.\n` +
  `// Generated by wasm/pack.mjs from js/src and the wasm builds\n` +
  `// (sha256 ${build.wasm.sha256}${build.simd ? `, simd ${build.simd.sha256}` : ''}); do not edit.\n`;
const wrapped = (text) => `(function () {\n${text}\n})()`;
const esm = (text) => `${banner}const DMC = ${wrapped(text)};\n` + names.map((n) => `export const ${n} = DMC.${n};\n`).join('');

const outputs = {
  // browsers with modules, bundlers, Node's import: one wasm file beside it
  'index.mjs': esm(body('wasm_fetch.js')),
  // Node's require(): the same, read with fs
  'index.cjs': `${banner}'use strict';\nmodule.exports = ${wrapped(body('wasm_node.js'))};\n`,
  // one file, both builds inside
  'embedded.mjs': esm(embedded),
  // <script src>: the global DMC; under require() (CommonJS, embedded.cjs) the module's exports
  'dmc_decoder.js': `${banner}// Classic script: defines the global DMC; CommonJS: module.exports.\n` +
    `(function (root, api) {\n` +
    `  if (typeof module === 'object' && module && typeof module.exports === 'object') module.exports = api;\n` +
    `  else root.DMC = api;\n` +
    `})(typeof globalThis !== 'undefined' ? globalThis : typeof self !== 'undefined' ? self : this, ${wrapped(embedded)});\n`,
  'embedded.cjs': `${banner}'use strict';\nmodule.exports = require('./dmc_decoder.js');\n`,
};
const types = readFileSync(join(args.src, 'index.d.ts'), 'utf8');
outputs['index.d.mts'] = types;
outputs['index.d.cts'] = types;
// the classic script's global: reference it with /// <reference path=".../dmc_decoder.d.ts" />
outputs['dmc_decoder.d.ts'] = "// Types of dist/dmc_decoder.js, the classic script: the global DMC.\n" +
  "import * as api from './index.cjs';\ndeclare global {\n  const DMC: typeof api;\n}\nexport {};\n";

mkdirSync(args.out, { recursive: true });
function write(name, data) {
  const path = join(args.out, name);
  writeFileSync(path + '.tmp', data);
  renameSync(path + '.tmp', path);
}
for (const [name, text] of Object.entries(outputs)) {
  if (!/\.(mjs|cjs|js)$/.test(name) || name === 'embedded.cjs') {
    write(name, text);
    continue;
  }
  // the banner stays as written; the code after it goes through terser
  write(name, banner + await squeeze(text.slice(banner.length), name.endsWith('.mjs')));
}
write('dmc_decoder.wasm', scalar.bytes);
write('dmc_decoder_famc.wasm', famc.bytes);
if (simd) write('dmc_decoder_simd.wasm', simd.bytes);
else rmSync(join(args.out, 'dmc_decoder_simd.wasm'), { force: true }); // no stale build in the package
console.log(`pack.mjs: ${args.out}: wasm ${build.wasm.bytes} B${build.simd ? `, simd ${build.simd.bytes} B` : ''}` +
            `, famc ${famc.info.bytes} B` +
            `, SIMD by default: ${build.simdByDefault}`);
