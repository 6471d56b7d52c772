// web_first_frame.mjs - `make web-bench`: time to first frame over a
// simulated link, dmc (examples/web, GPU reconstruction) against the same
// animation as glTF morph targets (tests/bench/pc2_to_morph_glb.mjs)
// compressed by gltfpack, played by three.js (examples/web/gltf.html); and
// the playback frame rate of both. Headless Chromium, WebGL2 on SwiftShader
// (no GPU): frame rates are the CPU rasteriser's, not a GPU's.
// A benchmark, not a test: it prints figures, it asserts nothing.
//
//   OUT=build/release node tests/bench/web_first_frame.mjs [--kbits 10000] [--runs 3] [--seq pdance]
//
// Only the data is throttled (the page, dmc-decoder and three.js are
// served at full speed, as from a cache); their sizes are printed apart.
import { execFileSync } from 'node:child_process';
import { existsSync, mkdirSync, statSync, writeFileSync, readFileSync } from 'node:fs';
import { gzipSync } from 'node:zlib';
import { join } from 'node:path';
import { CHROMIUM, ROOT, SHARED, NODE_MODULES, encode, launch, missing } from '../browser/helpers.mjs';
import { startServer } from '../../examples/web/server.mjs';

const args = process.argv.slice(2);
const opt = (name, def) => { const i = args.indexOf(name); return i < 0 ? def : args[i + 1]; };
const kbits = Number(opt('--kbits', 10000)), runs = Number(opt('--runs', 3)), seq = opt('--seq', 'pdance');
const why = missing();
if (why) { console.error('web-bench: ' + why); process.exit(1); }
const input = join(SHARED, 'seq', seq + '.pc2');
if (!existsSync(input)) { console.error('web-bench: ' + input + ' not found (needs ../shared/data)'); process.exit(1); }

const DIR = join(ROOT, 'build', 'bench-web');
mkdirSync(DIR, { recursive: true });
const median = (a) => { const s = [...a].sort((x, y) => x - y); return s[s.length >> 1]; };
const kib = (n) => (n / 1024).toFixed(0) + ' KiB';

// the files
const files = [
  { kind: 'dmc', label: 'dmc, defaults (one segment)', file: encode(input, DIR, seq) },
  { kind: 'dmc', label: 'dmc, --segment 50', file: encode(input, DIR, seq + '-s50', ['--segment', '50']) },
  { kind: 'dmc', label: 'dmc, --segment 25', file: encode(input, DIR, seq + '-s25', ['--segment', '25']) },
];
const glb = join(DIR, seq + '-morph.glb');
execFileSync(process.execPath, [join(ROOT, 'tests', 'bench', 'pc2_to_morph_glb.mjs'), input, '-o', glb], { stdio: 'ignore' });
for (const level of ['-c', '-cc']) {
  const out = join(DIR, seq + '-morph' + level + '.glb');
  execFileSync(process.execPath, [join(NODE_MODULES, 'gltfpack', 'cli.js'), '-i', glb, '-o', out, level], { stdio: 'ignore' });
  files.push({ kind: 'gltf', label: 'glTF morph targets, gltfpack ' + level, file: out });
}
for (const f of files) {
  f.name = f.file.replace(/^.*\//, '');
  f.bytes = statSync(f.file).size;
  f.gzip = gzipSync(readFileSync(f.file), { level: 9 }).length;
}

const server = await startServer({ mounts: [['/data/', DIR]], throttle: kbits, throttlePrefix: '/data/' });
const browser = await launch();

async function run(f) {
  const page = await browser.newPage({ viewport: { width: 960, height: 640 } });
  try {
    if (f.kind === 'dmc') {
      await page.goto(server.url + '?src=data/' + f.name);
      await page.waitForFunction(() => window.dmcPlayer.state.complete || window.dmcPlayer.state.error, null, { timeout: 120000 });
      const s = await page.evaluate(() => ({ ...window.dmcPlayer.state, animation: null }));
      if (s.error) throw new Error(s.error);
      await page.waitForTimeout(4000); // playing: the render rate over the last full second
      const fps = await page.evaluate(() => window.dmcPlayer.state.renderFps);
      return { first: s.firstFrame.ms, firstBytes: s.firstFrame.bytes, firstDecode: s.firstFrame.decodeMs, decodeMs: s.decodeMs, fps };
    }
    await page.goto(server.url + 'gltf.html?src=data/' + f.name);
    await page.waitForFunction(() => window.gltfTiming && (window.gltfTiming.firstFrame || window.gltfTiming.error), null, { timeout: 120000 });
    await page.waitForTimeout(4000);
    const t = await page.evaluate(() => window.gltfTiming);
    if (t.error) throw new Error(t.error);
    return { first: t.firstFrame, minimal: t.meshopt, downloaded: t.downloaded, meshoptMs: t.meshoptMs, parseMs: t.parseMs, fps: t.renderFps };
  } finally {
    if (f === files[1] || f === files[3]) await page.screenshot({ path: join(DIR, f.name + '.png') });
    await page.close();
  }
}

const rows = [];
for (const f of files) {
  const r = [];
  for (let i = 0; i < runs; i++) r.push(await run(f));
  const m = (k) => median(r.map((x) => x[k]));
  rows.push({ ...f, first: m('first'), fps: m('fps'), firstBytes: r[0].firstBytes, decodeMs: m('decodeMs'), firstDecode: m('firstDecode'),
              minimal: m('minimal'), meshoptMs: m('meshoptMs'), parseMs: m('parseMs'), downloaded: m('downloaded') });
}
await browser.close();
await server.close();

// the code each page fetches unthrottled: the package's default entry and
// the wasm build Chromium takes (SIMD), three.js's two modules
const dmcFiles = [join(ROOT, 'js', 'dist', 'index.mjs'), join(ROOT, 'js', 'dist', 'dmc_decoder_simd.wasm')];
const threeFiles = [join(NODE_MODULES, 'three', 'build', 'three.module.js'), join(NODE_MODULES, 'three', 'build', 'three.core.js')];
const code = {
  'dmc-decoder (js/dist/index.mjs + dmc_decoder_simd.wasm)': dmcFiles,
  'three.module.js + three.core.js': threeFiles,
};
const lines = [];
lines.push(`${seq}, link ${kbits / 1000} Mbit/s (data only), median of ${runs}, headless Chromium ${execFileSync(CHROMIUM, ['--version'], { stdio: ['ignore', 'pipe', 'ignore'] }).toString().trim().replace(/^Chromium /, '').replace(/ .*/, '')}, WebGL2 on SwiftShader, 960x640`);
lines.push('');
lines.push('| file | bytes | gzip -9 | download at link rate | first frame | all frames in | playback fps |');
lines.push('|---|---:|---:|---:|---:|---:|---:|');
for (const r of rows) {
  const dl = r.bytes * 8 / kbits;
  if (r.kind === 'dmc')
    lines.push(`| ${r.label} | ${r.bytes} | ${r.gzip} | ${dl.toFixed(0)} ms | **${r.first.toFixed(0)} ms** (after ${kib(r.firstBytes)}; decoding ${r.firstDecode.toFixed(0)} ms of it) | ${dl.toFixed(0)} ms + decode ${r.decodeMs.toFixed(0)} ms | ${r.fps.toFixed(1)} |`);
  else
    lines.push(`| ${r.label} | ${r.bytes} | ${r.gzip} | ${dl.toFixed(0)} ms | **${r.first.toFixed(0)} ms** three.js (minimal loader: download ${r.downloaded.toFixed(0)} + meshopt ${r.meshoptMs.toFixed(1)} = ${r.minimal.toFixed(0)} ms; parse ${r.parseMs.toFixed(0)} ms) | same | ${r.fps.toFixed(1)} |`);
}
lines.push('');
for (const [k, files] of Object.entries(code)) {
  const raw = files.reduce((s, f) => s + statSync(f).size, 0);
  const gz = files.reduce((s, f) => s + gzipSync(readFileSync(f), { level: 9 }).length, 0);
  lines.push(`code, not throttled: ${k} ${raw} bytes (${kib(gz)} gzip)`);
}
const text = lines.join('\n');
console.log(text);
writeFileSync(join(DIR, 'results.md'), text + '\n');
