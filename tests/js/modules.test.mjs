// The package's three forms (ES module, CommonJS, classic script) have the
// same API and decode to the same bits; the classic script defines exactly
// one global and needs nothing but ECMAScript and WebAssembly (it runs in a
// bare vm context); a worker thread decodes too; js/dist is what make and
// wasm/pack.mjs produce from the current sources (no drift).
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

test('the embedded wasm is build/wasm/*.wasm, and js/dist is a fresh pack of the current sources', () => {
  const wasm = readFileSync(join(ROOT, 'build', 'wasm', 'dmc_decoder.wasm'));
  assert.equal(esm.build.wasm.sha256, sha256(wasm));
  if (esm.build.simd) assert.equal(esm.build.simd.sha256, sha256(readFileSync(join(ROOT, 'build', 'wasm', 'dmc_decoder_simd.wasm'))));
  // make's view: nothing in c/, include/, wasm/ or js/src is newer than js/dist
  execFileSync('make', ['-q', '--no-print-directory', 'js'], { cwd: ROOT, stdio: 'ignore' });
  // the packer is a pure function of its inputs: packing again gives the same bytes
  const out = mkdtempSync(join(tmpdir(), 'dmc-pack-'));
  try {
    const args = [join(ROOT, 'wasm', 'pack.mjs'), '--wasm', join(ROOT, 'build', 'wasm', 'dmc_decoder.wasm'),
      '--version', esm.version, '--src', join(ROOT, 'js', 'src'), '--out', out];
    if (esm.build.simd)
      args.push('--simd', join(ROOT, 'build', 'wasm', 'dmc_decoder_simd.wasm'), '--simd-default', String(esm.build.simdByDefault));
    execFileSync(process.execPath, args, { stdio: 'ignore' });
    for (const name of readdirSync(out))
      assert.ok(readFileSync(join(out, name)).equals(readFileSync(join(DIST, name))), `js/dist/${name} is stale: run make js`);
  } finally {
    rmSync(out, { recursive: true, force: true });
  }
});

test('the wasm imports one function and exports the decoder API one by one', () => {
  const module = new WebAssembly.Module(readFileSync(join(ROOT, 'build', 'wasm', 'dmc_decoder.wasm')));
  assert.deepEqual(WebAssembly.Module.imports(module), [{ module: 'env', name: 'emscripten_notify_memory_growth', kind: 'function' }]);
  const exports = WebAssembly.Module.exports(module).map((e) => e.name);
  for (const name of ['memory', 'malloc', 'free', '_initialize', 'dmc_status_string', 'dmc_decoder_create',
    'dmc_decoder_destroy', 'dmc_decoder_push', 'dmc_decoder_finish', 'dmc_decoder_next', 'dmc_decoder_info',
    'dmc_decoder_triangles', 'dmc_decoder_original_index', 'dmc_decoder_segment',
    'dmc_decoder_release_segment', 'dmc_decoder_frame_positions'])
    assert.ok(exports.includes(name), name);
  assert.ok(!exports.some((n) => /encode|metric|animation/.test(n)), 'no encoder in the decoder wasm');
});
