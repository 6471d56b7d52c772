// The demo server (examples/web/server.mjs): MIME types, mounts, 404s,
// no way out of a served directory, Content-Length, the throttle as a
// lower bound on the time a body takes (a slow machine only adds to it),
// and the 'served' event after the last byte. No browser needed.
import assert from 'node:assert/strict';
import { after, before, test } from 'node:test';
import { mkdirSync, writeFileSync } from 'node:fs';
import { request } from 'node:http';
import { join } from 'node:path';
import { performance } from 'node:perf_hooks';
import { ARTEFACTS } from './helpers.mjs';
import { startServer } from '../../examples/web/server.mjs';

const DIR = join(ARTEFACTS, 'server');
let server = null;

before(async () => {
  mkdirSync(join(DIR, 'sub'), { recursive: true });
  writeFileSync(join(DIR, 'x.dmc'), Buffer.alloc(25000, 7));
  writeFileSync(join(DIR, 'm.wasm'), Buffer.from([0, 97, 115, 109, 1, 0, 0, 0]));
  writeFileSync(join(DIR, 'sub', 'index.html'), '<p>sub</p>');
  server = await startServer({ mounts: [['/data/', DIR]], throttle: 100, throttlePrefix: '/data/x' });
});

after(async () => { if (server) await server.close(); });

// GET with the raw path (no client-side normalisation of ../)
function get(path) {
  return new Promise((resolve, reject) => {
    const req = request({ host: '127.0.0.1', port: server.port, path, method: 'GET' }, (res) => {
      const parts = [];
      res.on('data', (c) => parts.push(c));
      res.on('end', () => resolve({ status: res.statusCode, headers: res.headers, body: Buffer.concat(parts) }));
    });
    req.on('error', reject);
    req.end();
  });
}

test('MIME types of the page, the package and the data', async () => {
  const cases = [['/', 'text/html'], ['/player.mjs', 'text/javascript'], ['/style.css', 'text/css'],
                 ['/data/m.wasm', 'application/wasm'], ['/data/sub/', 'text/html']];
  for (const [path, type] of cases) {
    const r = await get(path);
    assert.equal(r.status, 200, path);
    assert.ok(r.headers['content-type'].startsWith(type), `${path}: ${r.headers['content-type']}`);
    assert.equal(Number(r.headers['content-length']), r.body.length, path);
  }
  const dist = await get('/dist/index.mjs');
  assert.ok(dist.status === 200 || dist.status === 404); // 200 once `make js` has run
  if (dist.status === 200) assert.ok(dist.headers['content-type'].startsWith('text/javascript'));
});

test('missing files are 404, directories redirect, nothing outside a mount is served', async () => {
  assert.equal((await get('/nothing.html')).status, 404);
  const r = await get('/data/sub');
  assert.equal(r.status, 301);
  assert.equal(r.headers.location, '/data/sub/');
  for (const path of ['/../Makefile', '/data/../../Makefile', '/data/%2e%2e/%2e%2e/Makefile', '/%2e%2e/%2e%2e/Makefile',
                      '/data/..%2f..%2fMakefile', '/data/%00'])
    assert.equal((await get(path)).status, 404, path);
});

test('the throttle paces a body, and "served" follows its last byte', async () => {
  let served = null;
  server.events.once('served', (e) => { served = { ...e, seen: performance.now() }; });
  const t0 = performance.now();
  const r = await get('/data/x.dmc');
  const ms = performance.now() - t0;
  assert.equal(r.body.length, 25000);
  assert.ok(r.body.every((b) => b === 7));
  // 25000 bytes at 100 kbit/s take 2 s; allow the first 10 ms slice
  assert.ok(ms >= 1900, `25000 bytes at 100 kbit/s arrived in ${ms.toFixed(0)} ms`);
  assert.ok(served && served.path === '/data/x.dmc' && served.bytes === 25000, 'served event');
  assert.ok(served.endMs - served.startMs >= 1900);
  const fast = performance.now();
  assert.equal((await get('/data/m.wasm')).status, 200); // outside the throttled prefix
  assert.ok(performance.now() - fast < 1900);
});
