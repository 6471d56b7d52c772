// What a browser fetches to decode with the package's default entry, as
// issue 25 says to measure it: headless Chromium loads a page that imports
// dist/index.mjs and decodes a test vector; every response of the package
// is summed, raw and gzip -9 (node's zlib, each body on its own). The
// total must be within the budget and the same as docs/WASM.md's table
// (wasm/bench/sizes.mjs); the page fetches the JS and exactly one wasm file,
// compiled while it downloads (compileStreaming); with a wrong MIME type it
// still decodes, from the bytes.
import assert from 'node:assert/strict';
import { after, before, test } from 'node:test';
import { mkdirSync, mkdtempSync, rmSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { gzipSync } from 'node:zlib';
import { ARTEFACTS, launch, missing } from './helpers.mjs';
import { DIST, PAYLOAD_BUDGET, manifest, vector } from '../js/helpers.mjs';
import { sizes } from '../../wasm/bench/sizes.mjs';
import { startServer } from '../../examples/web/server.mjs';

const skip = missing() || false;
const TIMEOUT = 60000;
const V = manifest.valid.find((x) => x.segment_count > 1);
let browser = null, server = null, dir = null;

// the page: decode the vector with the default entry, report the positions' SHA-256
const PAGE = `<!doctype html><meta charset="utf-8"><title>payload</title>
<script type="module">
const simd = new URLSearchParams(location.search).get('simd');
try {
  const { createDecoder } = await import('/dist/index.mjs');
  const decoder = await createDecoder(simd === null ? undefined : { simd: simd === 'true' });
  const bytes = new Uint8Array(await (await fetch('/payload/v.dmc')).arrayBuffer());
  const positions = decoder.decode(bytes).allPositions();
  const hash = new Uint8Array(await crypto.subtle.digest('SHA-256', positions));
  window.result = { simd: decoder.simd, sha256: Array.from(hash, (b) => b.toString(16).padStart(2, '0')).join('') };
} catch (e) {
  window.result = { error: String(e && e.stack || e) };
}
</script>`;

before(async () => {
  if (skip) return;
  mkdirSync(ARTEFACTS, { recursive: true });
  dir = mkdtempSync(join(ARTEFACTS, 'payload-'));
  writeFileSync(join(dir, 'index.html'), PAGE);
  writeFileSync(join(dir, 'v.dmc'), vector(V.file));
  server = await startServer({ mounts: [['/payload/', dir]] });
  browser = await launch();
});

after(async () => {
  if (browser) await browser.close();
  if (server) await server.close();
  if (dir) rmSync(dir, { recursive: true, force: true });
});

// Loads the page; returns what it decoded and every response under /dist/
// (path, content type, raw and gzipped size), and how often compileStreaming ran.
async function load(query, route) {
  const context = await browser.newContext();
  const page = await context.newPage();
  await page.addInitScript(() => {
    window.streamed = 0;
    const compileStreaming = WebAssembly.compileStreaming;
    WebAssembly.compileStreaming = function (...a) { window.streamed++; return compileStreaming.apply(this, a); };
  });
  if (route) await page.route(route.url, route.handler);
  const fetched = [];
  page.on('response', (r) => {
    const path = new URL(r.url()).pathname;
    if (path.startsWith('/dist/'))
      fetched.push(r.body().then((b) => ({ path, type: r.headers()['content-type'], raw: b.length, gzip: gzipSync(b, { level: 9 }).length })));
  });
  try {
    await page.goto(server.url + 'payload/' + query, { timeout: 20000 });
    await page.waitForFunction(() => window.result, null, { timeout: 20000 });
    const result = await page.evaluate(() => ({ ...window.result, streamed: window.streamed }));
    assert.equal(result.error, undefined, result.error);
    return { result, fetched: (await Promise.all(fetched)).sort((a, b) => a.path.localeCompare(b.path)) };
  } finally {
    await context.close();
  }
}

test('the default entry in Chromium: the JS and one wasm file, within the budget, as the size table says', { skip, timeout: TIMEOUT }, async (t) => {
  const table = sizes(DIST);
  for (const [query, row] of [['', table[0]], ['?simd=false', table[1]]]) {
    const { result, fetched } = await load(query);
    assert.equal(result.sha256, V.positions_sha256, 'decodes to the manifest\'s bits');
    assert.deepEqual(fetched.map((f) => f.path.slice('/dist/'.length)), row.files.slice().sort(), 'fetches the JS and one wasm build');
    assert.equal(result.simd, row.files.includes('dmc_decoder_simd.wasm'));
    assert.equal(result.streamed, 1, 'the wasm is compiled while it downloads');
    assert.ok(fetched.find((f) => f.path.endsWith('.wasm')).type.startsWith('application/wasm'));
    const raw = fetched.reduce((s, f) => s + f.raw, 0), gzip = fetched.reduce((s, f) => s + f.gzip, 0);
    t.diagnostic(`${query || '(default)'}: fetched ${fetched.map((f) => `${f.path} ${f.raw} B (gzip ${f.gzip})`).join(', ')}; ` +
                 `total ${raw} B, gzip ${gzip} B; budget ${PAYLOAD_BUDGET}, issue 25's goal 30720`);
    assert.deepEqual({ raw, gzip }, { raw: row.raw, gzip: row.gzip }, 'what Chromium fetched is what the size table says');
    assert.ok(gzip <= PAYLOAD_BUDGET, `${gzip} B gzipped, over the budget of ${PAYLOAD_BUDGET} B`);
  }
});

test('a server that sends the wasm with another MIME type: still decodes, from the bytes', { skip, timeout: TIMEOUT }, async () => {
  const route = { url: '**/dist/*.wasm', handler: async (r) => {
    const res = await r.fetch();
    await r.fulfill({ response: res, headers: { ...res.headers(), 'content-type': 'application/octet-stream' } });
  } };
  const { result } = await load('', route);
  assert.equal(result.sha256, V.positions_sha256);
  assert.equal(result.streamed, 0, 'not streamed: compileStreaming would refuse the type');
});
