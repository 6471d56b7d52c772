// web_big.mjs - a big mesh in the web player (issue 23): the first frame,
// the decode and the playback rate of one .dmc file in headless Chromium
// (examples/web, WebGL2 on SwiftShader), its data over a simulated link.
// A file with patches (dmcenc's default from 32,768 vertices) makes the
// package fetch its whole decoder's module (docs/WASM.md). A benchmark,
// not a test: it prints figures and asserts nothing.
//
//   node tests/bench/web_big.mjs FILE.dmc [--kbits 10000] [--runs 3]
import { statSync } from 'node:fs';
import { basename, dirname } from 'node:path';
import { launch, missing } from '../browser/helpers.mjs';
import { startServer } from '../../examples/web/server.mjs';

const args = process.argv.slice(2);
const opt = (name, def) => { const i = args.indexOf(name); return i < 0 ? def : args[i + 1]; };
const file = args[0], kbits = Number(opt('--kbits', 10000)), runs = Number(opt('--runs', 3));
const why = missing();
if (why || !file) { console.error('web-big: ' + (why || 'usage: web_big.mjs FILE.dmc [--kbits K] [--runs N]')); process.exit(1); }
const median = (a) => { const s = [...a].sort((x, y) => x - y); return s[s.length >> 1]; };

const server = await startServer({ mounts: [['/data/', dirname(file)]], throttle: kbits, throttlePrefix: '/data/' });
const browser = await launch();
const rows = [];
for (let i = 0; i < runs; i++) {
  const page = await browser.newPage({ viewport: { width: 960, height: 640 } });
  const fetched = [];
  page.on('response', (r) => { if (r.url().endsWith('.wasm')) fetched.push(basename(r.url())); });
  await page.goto(server.url + '?src=data/' + basename(file));
  await page.waitForFunction(() => window.dmcPlayer.state.complete || window.dmcPlayer.state.error, null, { timeout: 600000 });
  const s = await page.evaluate(() => ({ ...window.dmcPlayer.state, animation: null }));
  if (s.error) throw new Error(s.error);
  await page.waitForTimeout(4000);
  const fps = await page.evaluate(() => window.dmcPlayer.state.renderFps);
  const heap = await page.evaluate(() => (performance.memory ? performance.memory.usedJSHeapSize : 0));
  rows.push({ first: s.firstFrame.ms, firstBytes: s.firstFrame.bytes, decodeMs: s.decodeMs, fps, heap, fetched: fetched.join(' + ') });
  await page.close();
}
await browser.close();
await server.close();
const m = (k) => median(rows.map((r) => r[k]));
const bytes = statSync(file).size;
console.log(`${basename(file)}: ${bytes} B, link ${kbits / 1000} Mbit/s (download ${(bytes * 8 / kbits).toFixed(0)} ms), median of ${runs}`);
console.log(`first frame ${m('first').toFixed(0)} ms (after ${(rows[0].firstBytes / 1024).toFixed(0)} KiB), decode ${m('decodeMs').toFixed(0)} ms in all, ` +
            `playback ${m('fps').toFixed(1)} fps, JS heap ${(m('heap') / 1048576).toFixed(0)} MB; wasm fetched: ${rows[0].fetched}`);
