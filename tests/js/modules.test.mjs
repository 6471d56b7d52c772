// The package's forms (the default ES module and CommonJS entries, which load
// one wasm file from beside them; dmc-decoder/embedded in both forms and the
// classic script, with both builds inside) have the same API and decode to
// the same bits; the classic script defines exactly one global and needs
// nothing but ECMAScript and WebAssembly (it runs in a bare vm context); a
// worker thread decodes too; createDecoder({ wasm }) takes the build from
// the caller; js/dist is what make and wasm/pack.mjs produce from the
// current sources (no drift).
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import { mkdtempSync, readFileSync, readdirSync, rmSync, writeFileSync } from 'node:fs';
import { createRequire } from 'node:module';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { pathToFileURL } from 'node:url';
import { test } from 'node:test';
import vm from 'node:vm';
import { Worker } from 'node:worker_threads';
import * as esm from '../../js/dist/index.mjs';
import * as embedded from '../../js/dist/embedded.mjs';
import { DIST, ROOT, manifest, vector, sha256 } from './helpers.mjs';

const require = createRequire(import.meta.url);
const API = ['DMCError', 'STATUS', 'build', 'createDecoder', 'simdSupported', 'version'];
const pkg = JSON.parse(readFileSync(join(ROOT, 'js', 'package.json'), 'utf8'));

async function decodesAll(api) {
  const decoder = await api.createDecoder();
  for (const v of manifest.valid) {
    const a = decoder.decode(vector(v.file));
    assert.equal(sha256(a.allPositions()), v.positions_sha256, v.file);
    a.dispose();
  }
}

test('ES module: the API', async () => {
  assert.deepEqual(Object.keys(esm).sort(), API);
  assert.equal(esm.version, pkg.version);
  await decodesAll(esm);
});

test('CommonJS: require() gives the same API', async () => {
  const cjs = require(join(DIST, 'index.cjs'));
  assert.deepEqual(Object.keys(cjs).sort(), API);
  assert.deepEqual(cjs.build, esm.build);
  await decodesAll(cjs);
});

test('dmc-decoder/embedded, ES module and CommonJS: the same API and bits', async () => {
  assert.deepEqual(Object.keys(embedded).sort(), API);
  assert.deepEqual(embedded.build, esm.build);
  await decodesAll(embedded);
  const cjs = require(join(DIST, 'embedded.cjs'));
  assert.deepEqual(Object.keys(cjs).sort(), API);
  assert.equal(cjs, require(join(DIST, 'dmc_decoder.js')), 'embedded.cjs is the classic script under require()');
  await decodesAll(cjs);
});

test('the default entries load one build each, the one they run, from the file beside them', async () => {
  for (const api of [esm, require(join(DIST, 'index.cjs'))]) {
    const auto = await api.createDecoder();
    assert.equal(auto.simd, api.simdSupported() && api.build.simdByDefault);
    assert.equal((await api.createDecoder({ simd: false })).simd, false);
  }
  // the literal URLs bundlers look for survive the packer's minifying
  const text = readFileSync(join(DIST, 'index.mjs'), 'utf8');
  for (const file of ['dmc_decoder.wasm', 'dmc_decoder_simd.wasm', 'dmc_decoder_famc.wasm'])
    assert.ok(text.includes(`new URL('./${file}',import.meta.url)`), file);
  assert.ok(!/[A-Za-z0-9+/]{1000}/.test(text), 'no base64 wasm in index.mjs');
  assert.ok(text.includes('/* webpackIgnore: true */'), "node:fs's import keeps its comment for bundlers");
});

test('createDecoder({ wasm }): bytes, a Module, a Response, a file URL, a path, a function of the file name', async () => {
  const v = manifest.valid.find((x) => x.segment_count > 1);
  const bytes = readFileSync(join(DIST, 'dmc_decoder.wasm'));
  const url = pathToFileURL(join(DIST, 'dmc_decoder.wasm'));
  const decodes = async (api, options) => {
    const decoder = await api.createDecoder({ simd: false, ...options });
    assert.equal(decoder.simd, false);
    const a = decoder.decode(vector(v.file));
    assert.equal(sha256(a.allPositions()), v.positions_sha256);
  };
  const cjs = require(join(DIST, 'index.cjs'));
  for (const api of [esm, cjs, embedded]) {
    await decodes(api, { wasm: bytes });
    await decodes(api, { wasm: new Uint8Array(bytes).buffer });
    await decodes(api, { wasm: new WebAssembly.Module(bytes) });
    // a server that does not say application/wasm: compiled from the bytes instead of streamed
    await decodes(api, { wasm: new Response(bytes, { headers: { 'Content-Type': 'application/octet-stream' } }) });
    await decodes(api, { wasm: new Response(bytes, { headers: { 'Content-Type': 'application/wasm' } }) });
    await decodes(api, { wasm: Promise.resolve(bytes) });
  }
  for (const api of [esm, cjs]) {
    await decodes(api, { wasm: url });
    await decodes(api, { wasm: url.href });
  }
  await decodes(cjs, { wasm: join(DIST, 'dmc_decoder.wasm') });
  // the function is told the file the automatic choice picked
  const asked = [];
  const decoder = await esm.createDecoder({ wasm: (file) => { asked.push(file); return readFileSync(join(DIST, file)); } });
  assert.deepEqual(asked, [decoder.simd ? 'dmc_decoder_simd.wasm' : 'dmc_decoder.wasm']);
  // what cannot be loaded: a DMCError naming it; what is not a source: a TypeError
  const missing = pathToFileURL(join(DIST, 'no_such.wasm')).href;
  await assert.rejects(esm.createDecoder({ wasm: missing }),
    (e) => e instanceof esm.DMCError && e.status === 'DMC_ERROR_IO' && e.message.includes(missing));
  await assert.rejects(cjs.createDecoder({ wasm: join(DIST, 'no_such.wasm') }),
    (e) => e instanceof cjs.DMCError && e.status === 'DMC_ERROR_IO' && e.message.includes('no_such.wasm'));
  await assert.rejects(esm.createDecoder({ wasm: new Response('not found', { status: 404 }) }),
    (e) => e instanceof esm.DMCError && e.status === 'DMC_ERROR_IO' && /HTTP 404/.test(e.message));
  await assert.rejects(esm.createDecoder({ wasm: 42 }), TypeError);
  await assert.rejects(esm.createDecoder({ wasm: new Uint8Array([1, 2, 3]) }), WebAssembly.CompileError);
});

test('classic script in a bare JS context: one global, DMC, and it decodes', async () => {
  const context = vm.createContext({});
  const before = Object.getOwnPropertyNames(vm.runInContext('globalThis', context));
  vm.runInContext(readFileSync(join(DIST, 'dmc_decoder.js'), 'utf8'), context, { filename: 'dmc_decoder.js' });
  const after = Object.getOwnPropertyNames(vm.runInContext('globalThis', context));
  assert.deepEqual(after.filter((n) => !before.includes(n)), ['DMC']);
  const DMC = context.DMC;
  assert.deepEqual(Object.keys(DMC).sort(), API);
  await decodesAll(DMC);
  // its errors are Errors of that realm, with the status
  const decoder = await DMC.createDecoder();
  const bad = manifest.invalid[0];
  assert.throws(() => decoder.decode(vector(bad.file)), (e) => e instanceof DMC.DMCError && e.status === bad.status);
});

test('classic script as a browser page would load it (window/self globals)', async () => {
  const context = vm.createContext({});
  vm.runInContext('var window = globalThis, self = globalThis;', context);
  vm.runInContext(readFileSync(join(DIST, 'dmc_decoder.js'), 'utf8'), context);
  assert.equal(typeof vm.runInContext('window.DMC.createDecoder', context), 'function');
  await decodesAll(context.DMC);
});

test('a worker thread imports the ES module and decodes', async () => {
  const dir = mkdtempSync(join(tmpdir(), 'dmc-worker-'));
  try {
    const file = join(dir, 'worker.mjs');
    writeFileSync(file, `
      import { parentPort, workerData } from 'node:worker_threads';
      import { createDecoder } from ${JSON.stringify(pathToFileURL(join(DIST, 'index.mjs')).href)};
      const decoder = await createDecoder();
      const a = decoder.decode(workerData);
      const positions = a.allPositions();
      parentPort.postMessage({ positions, indices: a.indices }, [positions.buffer, a.indices.buffer]);
    `);
    const v = manifest.valid.find((x) => x.segment_count > 1);
    const result = await new Promise((resolve, reject) => {
      const w = new Worker(file, { workerData: vector(v.file) });
      w.once('message', resolve);
      w.once('error', reject);
    });
    assert.equal(sha256(result.positions), v.positions_sha256);
    assert.equal(sha256(result.indices), v.triangles_sha256);
  } finally {
    rmSync(dir, { recursive: true, force: true });
  }
});

test('the package\'s wasm is build/wasm/*.wasm, and js/dist is a fresh pack of the current sources', () => {
  const wasm = readFileSync(join(ROOT, 'build', 'wasm', 'dmc_decoder.wasm'));
  assert.equal(esm.build.wasm.sha256, sha256(wasm));
  assert.ok(readFileSync(join(DIST, 'dmc_decoder.wasm')).equals(wasm));
  if (esm.build.simd) {
    const simd = readFileSync(join(ROOT, 'build', 'wasm', 'dmc_decoder_simd.wasm'));
    assert.equal(esm.build.simd.sha256, sha256(simd));
    assert.ok(readFileSync(join(DIST, 'dmc_decoder_simd.wasm')).equals(simd));
  }
  assert.ok(readFileSync(join(DIST, 'dmc_decoder_famc.wasm')).equals(readFileSync(join(ROOT, 'build', 'wasm', 'dmc_decoder_famc.wasm'))));
  // make's view: nothing in c/, include/, wasm/ or js/src is newer than js/dist
  execFileSync('make', ['-q', '--no-print-directory', 'js'], { cwd: ROOT, stdio: 'ignore' });
  // the packer is a pure function of its inputs: packing again gives the same bytes
  const out = mkdtempSync(join(tmpdir(), 'dmc-pack-'));
  try {
    const args = [join(ROOT, 'wasm', 'pack.mjs'), '--wasm', join(ROOT, 'build', 'wasm', 'dmc_decoder.wasm'),
      '--famc', join(ROOT, 'build', 'wasm', 'dmc_decoder_famc.wasm'), '--version', esm.version, '--src', join(ROOT, 'js', 'src'), '--out', out];
    if (esm.build.simd)
      args.push('--simd', join(ROOT, 'build', 'wasm', 'dmc_decoder_simd.wasm'), '--simd-default', String(esm.build.simdByDefault));
    execFileSync(process.execPath, args, { stdio: 'ignore' });
    // dist/three.mjs and three.d.mts are js/src/three.js and three.d.ts as they are (make js copies them)
    const three = ['three.mjs', 'three.d.mts'];
    assert.deepEqual(readdirSync(out).sort(), readdirSync(DIST).filter((f) => !three.includes(f)).sort());
    for (const [name, src] of [['three.mjs', 'three.js'], ['three.d.mts', 'three.d.ts']])
      assert.ok(readFileSync(join(DIST, name)).equals(readFileSync(join(ROOT, 'js', 'src', src))), `js/dist/${name} is stale: run make js`);
    for (const name of readdirSync(out))
      assert.ok(readFileSync(join(out, name)).equals(readFileSync(join(DIST, name))), `js/dist/${name} is stale: run make js`);
  } finally {
    rmSync(out, { recursive: true, force: true });
  }
});

test('the wasm modules (default and FAMC) import one function and export the decoder API one by one', () => {
  for (const file of ['dmc_decoder.wasm', 'dmc_decoder_famc.wasm']) {
    const module = new WebAssembly.Module(readFileSync(join(ROOT, 'build', 'wasm', file)));
    assert.deepEqual(WebAssembly.Module.imports(module), [{ module: 'env', name: 'emscripten_notify_memory_growth', kind: 'function' }]);
    const exports = WebAssembly.Module.exports(module).map((e) => e.name);
    for (const name of ['memory', 'malloc', 'free', '_initialize', 'dmc_status_string', 'dmc_decoder_create',
      'dmc_decoder_destroy', 'dmc_decoder_push', 'dmc_decoder_finish', 'dmc_decoder_next', 'dmc_decoder_info',
      'dmc_decoder_triangles', 'dmc_decoder_original_index', 'dmc_decoder_segment',
      'dmc_decoder_release_segment', 'dmc_decoder_frame_positions'])
      assert.ok(exports.includes(name), `${file}: ${name}`);
    assert.ok(!exports.some((n) => /encode|metric|animation/.test(n)), `${file}: no encoder in the decoder wasm`);
  }
});
