// The demo server (examples/web/server.mjs): MIME types, mounts, 404s,
// no way out of a served directory, Content-Length, the throttle's schedule
// (on a fake clock) and the 'served' event after the last byte. No browser
// needed, and no wall-clock timing.
import assert from 'node:assert/strict';
import { after, before, test } from 'node:test';
import { existsSync, mkdirSync, mkdtempSync, rmSync, writeFileSync } from 'node:fs';
import { spawnSync } from 'node:child_process';
import { request, ServerResponse } from 'node:http';
import { join } from 'node:path';
import { performance } from 'node:perf_hooks';
import { ARTEFACTS, ROOT } from './helpers.mjs';
import { startServer } from '../../examples/web/server.mjs';

let DIR = null; // a directory of this run's own: another run may be rewriting its files
// the throttled file: no two neighbouring bytes alike, so a lost, repeated or
// reordered slice shows
const X_DMC = Buffer.from(Array.from({ length: 25000 }, (_, i) => (i * 7 + (i >> 8)) & 255));
let server = null;

before(async () => {
  mkdirSync(ARTEFACTS, { recursive: true });
  DIR = mkdtempSync(join(ARTEFACTS, 'server-'));
  mkdirSync(join(DIR, 'sub'));
  writeFileSync(join(DIR, 'x.dmc'), X_DMC);
  writeFileSync(join(DIR, 'm.wasm'), Buffer.from([0, 97, 115, 109, 1, 0, 0, 0]));
  writeFileSync(join(DIR, 'sub', 'index.html'), '<p>sub</p>');
  server = await startServer({ mounts: [['/data/', DIR]], throttle: 100, throttlePrefix: '/data/x' });
});

after(async () => {
  if (server) await server.close();
  if (DIR) rmSync(DIR, { recursive: true, force: true });
});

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
  // 200 once `make js` has run (make test runs it), else 404
  assert.equal(dist.status, existsSync(join(ROOT, 'js', 'dist', 'index.mjs')) ? 200 : 404);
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

test('a busy port: one line saying what to do, exit 1 (no stack trace)', () => {
  // the port this file's server holds
  const r = spawnSync(process.execPath, [join(ROOT, 'examples', 'web', 'server.mjs'), '--port', String(server.port)],
                      { encoding: 'utf8', timeout: 20000 });
  assert.equal(r.status, 1, r.stderr);
  assert.equal(r.stderr, `dmc demo: port ${server.port} is in use: run with PORT=another (e.g. make demo PORT=${server.port + 1})\n`);
});

// The throttle runs on the test's clock: performance.now() and setInterval
// are replaced, so each tick is exactly 10 ms and the schedule the server
// keeps is visible in the bytes it writes, with no wall-clock timing.
// (the timeout only stops a hang, through t.signal: the test takes milliseconds)
test('the throttle sends 125 bytes per 10 ms at 100 kbit/s, and "served" follows its last byte', { timeout: 30000 }, async (t) => {
  let now = 1000;
  t.mock.method(performance, 'now', () => now);
  const timers = [];
  t.mock.method(globalThis, 'setInterval', (fn, ms) => { const h = { fn, ms, live: true }; timers.push(h); return h; });
  const realClear = globalThis.clearInterval;
  t.mock.method(globalThis, 'clearInterval', (h) => { if (timers.includes(h)) h.live = false; else realClear(h); });
  let written = 0; // body bytes the server handed to the socket
  for (const m of ['write', 'end']) {
    const original = ServerResponse.prototype[m];
    t.mock.method(ServerResponse.prototype, m, function (chunk, ...rest) {
      if (this.req?.url === '/data/x.dmc' && chunk && typeof chunk !== 'function') written += chunk.length;
      return original.call(this, chunk, ...rest);
    });
  }
  // waits end when the timeout aborts the test (a broken server must fail it, not hang it)
  const stopped = new Promise((_, reject) => t.signal.addEventListener('abort', () => reject(new Error('timed out'))));
  stopped.catch(() => {});
  const waitFor = (p) => Promise.race([p, stopped]);
  const pause = () => waitFor(new Promise((r) => setImmediate(r)));
  const served = new Promise((resolve) => { // the event of this body (an earlier test's may still come)
    const on = (e) => { if (e.path === '/data/x.dmc') { server.events.off('served', on); resolve(e); } };
    server.events.on('served', on);
  });
  let finished = false;
  const got = new Promise((resolve, reject) => {
    const req = request({ host: '127.0.0.1', port: server.port, path: '/data/x.dmc' }, (res) => {
      const parts = [];
      res.on('data', (c) => parts.push(c));
      res.on('end', () => { finished = true; resolve({ headers: res.headers, body: Buffer.concat(parts) }); });
    });
    req.on('error', (err) => { finished = true; reject(err); });
    req.end();
  });
  while (!timers.some((h) => h.ms === 10) && !finished) await pause();
  const pacer = timers.find((h) => h.ms === 10);
  assert.ok(pacer && !finished, 'the body waits for a 10 ms pacing timer');
  const PER_TICK = 125, SIZE = 25000; // 100 kbit/s = 12500 B/s
  // the first 10 ms: the file may still be on its way from the disk, so call
  // the pacer at this instant until it sends (then the whole file is pending)
  now += 10;
  while (written === 0 && pacer.live) { pacer.fn(); if (written === 0) await pause(); }
  const sent = [written]; // after each tick
  while (written < SIZE && sent.length < 2 * SIZE / PER_TICK) {
    now += 10;
    pacer.fn();
    sent.push(written);
  }
  const link = sent.map((_, i) => Math.min(PER_TICK * (i + 1), SIZE));
  assert.deepEqual(sent, link, 'bytes sent after each 10 ms: what a 100 kbit/s link carries');
  assert.equal(sent.length, SIZE / PER_TICK, 'the last byte leaves after 2 s of link time');
  while (pacer.live) { pacer.fn(); await pause(); } // the end of the file, then the end of the response
  const r = await waitFor(got);
  const e = await waitFor(served);
  assert.equal(Number(r.headers['content-length']), SIZE);
  assert.ok(r.body.equals(X_DMC), 'every byte arrives, unchanged and in order');
  assert.deepEqual({ bytes: e.bytes, size: e.size }, { bytes: SIZE, size: SIZE });
  assert.equal(e.endMs - e.startMs, 2000, "'served' comes at the instant of the last byte");
  // outside the throttled prefix: no pacing timer, the body arrives with the clock stopped
  const before = timers.length;
  let done = false;
  const wasm = get('/data/m.wasm').finally(() => { done = true; });
  wasm.catch(() => {});
  while (!done && timers.length === before) await pause();
  assert.equal(timers.length, before, 'no pacing timer for an unthrottled path');
  const w = await waitFor(wasm);
  assert.equal(w.status, 200);
  assert.equal(w.body.length, 8);
});
