// FAMC files (coding mode 2) in Debian's headless Chromium (WebGL2 on
// SwiftShader): the package's default entry meets one and loads its FAMC
// module (dmc_decoder_famc.wasm, only then), and
//   - the web player (examples/web) plays it: the first frame's positions,
//     read back from the GPU by transform feedback, are the native decode's
//     (dmcdec) bit for bit, and so is a later frame;
//   - in the page, decode() and end() cannot wait for the FAMC module's
//     download: decode() says so (DMC_ERROR_UNSUPPORTED, error.famc the
//     load it started), push() keeps the bytes and end() waits for another
//     call; once compiled, every decoder of the page switches at once;
//     stream() waits by itself; a PCA file fetches no FAMC module;
//   - the module worker example passes its segments (positions) on.
// The animation: horse-gallop from ../shared/data encoded with --mode famc
// (else the project's generated sample).
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import { existsSync, mkdirSync, readFileSync, rmSync } from 'node:fs';
import { join } from 'node:path';
import { after, before, test } from 'node:test';
import { ARTEFACTS, OUT, ROOT, SHARED, encode, launch, missing, read } from './helpers.mjs';
import { startServer } from '../../examples/web/server.mjs';
import { createDecoder } from '../../js/dist/index.mjs';

const skip = missing() || false;
const DIR = join(ARTEFACTS, 'famc');
const TIMEOUT = 90000;
let browser = null, server = null, name = null, bytes = null, native = null, pca = null;

before(async () => {
  if (skip) return;
  mkdirSync(DIR, { recursive: true });
  let input = join(SHARED, 'seq', 'horse-gallop.pc2');
  if (!existsSync(input)) {
    input = join(DIR, 'sample.pc2');
    if (!existsSync(input)) execFileSync(process.execPath, [join(ROOT, 'examples', 'sample', 'make_sample.mjs'), join(DIR, 'sample')]);
  }
  name = existsSync(join(SHARED, 'seq', 'horse-gallop.pc2')) ? 'horse-gallop-famc' : 'sample-famc';
  bytes = read(encode(input, DIR, name, ['--mode', 'famc']));
  pca = read(encode(input, DIR, name.replace('famc', 'pca'), ['--segment', '20']));
  // the native decode, in the input's vertex order (dmcdec's PC2)
  execFileSync(join(OUT, 'bin', 'dmcdec'), [join(DIR, name + '.dmc'), '-o', join(DIR, name + '.pc2'), '-q']);
  native = new Float32Array(new Uint8Array(readFileSync(join(DIR, name + '.pc2')).subarray(32)).buffer);
  server = await startServer({ mounts: [['/data/', DIR]] });
  browser = await launch();
});

after(async () => {
  if (browser) await browser.close();
  if (server) await server.close();
  if (!skip) rmSync(join(DIR, name + '.pc2'), { force: true });
});

// what the page fetched from the package (/dist/), in order
function fetched(log) {
  return log.filter((p) => p.startsWith('/dist/')).map((p) => p.slice(6));
}

async function open(query) {
  const page = await browser.newPage({ viewport: { width: 800, height: 600 } });
  const errors = [], paths = [];
  page.on('pageerror', (e) => errors.push(e.message));
  const on = (e) => paths.push(e.path);
  server.events.on('served', on);
  page.once('close', () => server.events.off('served', on));
  await page.goto(server.url + query, { timeout: 20000 });
  return { page, errors, paths };
}

test('the player plays a FAMC file: the GPU\'s positions are the native decode\'s, bit for bit', { skip, timeout: TIMEOUT }, async (t) => {
  const { page, errors, paths } = await open('?src=data/' + name + '.dmc&autoplay=0');
  await page.waitForFunction(() => window.dmcPlayer && (window.dmcPlayer.state.complete || window.dmcPlayer.state.error),
                             null, { timeout: 40000 });
  const state = await page.evaluate(() => ({ error: window.dmcPlayer.state.error, frames: window.dmcPlayer.state.framesDrawn,
                                             basis: document.getElementById('s-basis').textContent }));
  assert.equal(state.error, null);
  assert.ok(state.frames > 0, 'a frame was drawn');
  assert.equal(state.basis, 'none (FAMC)');
  // the page fetched the default build and then the FAMC module
  const files = fetched(paths);
  assert.ok(files.includes('dmc_decoder_famc.wasm'), files.join(', '));
  assert.equal(files.filter((f) => f.endsWith('.wasm')).length, 2, files.join(', '));
  // decoder order on the GPU; dmcdec writes the input's order
  const cpu = (await createDecoder()).decode(bytes);
  assert.equal(cpu.mode, 2);
  const V = cpu.vertexCount, order = cpu.originalIndex;
  let checked = 0;
  for (const f of [0, cpu.frameCount - 1]) {
    const got = new Float32Array(await page.evaluate((frame) => window.dmcPlayer.readPositions(frame), f));
    assert.equal(got.length, V * 3);
    let diff = 0;
    for (let v = 0; v < V; v++) {
      const o = order ? order[v] : v;
      for (let k = 0; k < 3; k++) if (!Object.is(got[v * 3 + k], native[(f * V + o) * 3 + k])) diff++;
    }
    assert.equal(diff, 0, `frame ${f}: ${diff} coordinates differ from dmcdec's`);
    checked++;
  }
  t.diagnostic(`${name}: ${bytes.length} bytes, ${V} vertices, ${cpu.frameCount} frames in ${cpu.segmentCount} segments; ` +
               `${checked} frames read back, identical to dmcdec; fetched ${files.join(', ')}`);
  await page.screenshot({ path: join(ARTEFACTS, 'player-famc.png') });
  assert.deepEqual(errors, []);
  cpu.dispose();
  await page.close();
});

// runs fn(bytes, pcaBytes) in a fresh page (no FAMC module compiled yet) with the package's createDecoder
async function inPage(fn) {
  const { page, errors, paths } = await open('?autoplay=0');
  const r = await page.evaluate(async ([src, url, pcaUrl]) => {
    const { createDecoder } = await import('/dist/index.mjs');
    const bytes = new Uint8Array(await (await fetch(url)).arrayBuffer());
    const pca = new Uint8Array(await (await fetch(pcaUrl)).arrayBuffer());
    window.hash = async (a) => Array.from(new Uint8Array(await crypto.subtle.digest('SHA-256', a.allPositions())),
                                          (b) => b.toString(16).padStart(2, '0')).join('');
    return (0, eval)(src)(createDecoder, bytes, pca);
  }, [fn.toString(), '/data/' + name + '.dmc', '/data/' + name.replace('famc', 'pca') + '.dmc']);
  assert.deepEqual(errors, []);
  await page.close();
  return { r, wasm: fetched(paths).filter((f) => f.endsWith('.wasm')) };
}

async function want() {
  const cpu = (await createDecoder()).decode(bytes);
  const h = (await import('node:crypto')).createHash('sha256').update(new Uint8Array(cpu.allPositions().buffer)).digest('hex');
  const segments = cpu.segmentCount;
  cpu.dispose();
  return { h, segments };
}

test('in a page, decode() cannot wait for the FAMC module: it says so and starts loading it; then every decoder switches at once', { skip, timeout: TIMEOUT }, async () => {
  const { r, wasm } = await inPage(async (createDecoder, bytes, pca) => {
    const out = {};
    let d = await createDecoder();
    d.decode(pca).dispose(); // a PCA file first: no FAMC module is fetched for it
    out.afterPca = performance.getEntriesByType('resource').filter((e) => e.name.includes('dmc_decoder_famc')).length;
    try { d.decode(bytes); out.decode = 'no error'; } catch (e) {
      out.decode = e.status + ': ' + e.detail;
      out.promise = !!(e.famc && e.famc.then);
      await e.famc;
    }
    out.after = await window.hash(d.decode(bytes)); // this decoder has its FAMC instance now
    d = await createDecoder(); // and a new one compiles nothing: the module is the page's
    out.next = await window.hash(d.decode(bytes));
    return out;
  });
  const { h } = await want();
  assert.equal(r.afterPca, 0, 'a PCA file fetches no FAMC module');
  assert.match(r.decode, /^DMC_ERROR_UNSUPPORTED: .*loadFamc/);
  assert.equal(r.promise, true);
  assert.equal(r.after, h);
  assert.equal(r.next, h);
  assert.equal(wasm.filter((f) => f === 'dmc_decoder_famc.wasm').length, 1, wasm.join(', '));
});

test('in a page, push() keeps a FAMC file\'s bytes while its module loads, end() before that throws and keeps the stream; stream() waits by itself', { skip, timeout: TIMEOUT }, async () => {
  const { r, wasm } = await inPage(async (createDecoder, bytes) => {
    const out = {};
    let d = await createDecoder();
    out.first = d.push(bytes.subarray(0, 1000)).length;
    let events = [];
    try { events = d.end(); } catch (e) { out.end = e.status; await e.famc; }
    events = d.push(bytes.subarray(1000)).concat(d.end());
    out.pushed = events.map((e) => e.type);
    out.push = await window.hash(events[0].animation);
    // stream() on a fresh decoder
    d = await createDecoder();
    let a = null;
    for await (const e of d.stream(new Response(bytes))) a = e.animation;
    out.stream = await window.hash(a);
    out.positions = a.segments[0].positions.length === a.segments[0].frameCount * a.vertexCount * 3;
    return out;
  });
  const { h, segments } = await want();
  assert.equal(r.first, 0);
  assert.equal(r.end, 'DMC_ERROR_UNSUPPORTED');
  assert.deepEqual(r.pushed, ['header', ...Array(segments).fill('segment'), 'end']);
  assert.equal(r.push, h);
  assert.equal(r.stream, h);
  assert.equal(r.positions, true);
  assert.equal(wasm.filter((f) => f === 'dmc_decoder_famc.wasm').length, 1, wasm.join(', '));
});

test('the module worker example (examples/web/worker.mjs) passes a FAMC file\'s segments on', { skip, timeout: TIMEOUT }, async () => {
  const { page, errors } = await open('worker.html?src=data/' + name + '.dmc');
  await page.waitForFunction(() => window.dmcWorker.done || window.dmcWorker.error, null, { timeout: 40000 });
  const state = await page.evaluate(() => window.dmcWorker);
  assert.equal(state.error, null);
  const a = (await createDecoder()).decode(bytes);
  assert.equal(state.triangles, a.triangleCount);
  assert.deepEqual(state.segments.map((s) => [s.index, s.frames, s.basis]), a.segments.map((s) => [s.index, s.frameCount, 0]));
  assert.deepEqual(errors, []);
  a.dispose();
  await page.close();
});
