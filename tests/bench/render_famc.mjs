#!/usr/bin/env node
// render_famc.mjs - does STED-optimised FAMC show cluster transitions at a
// low rate (the paper's figure 9)? Encodes a sequence at one rate with the
// three modes (dmcenc --bpfv R --mode famc|coddyc|laplacian --keep-order,
// so the decoded PC2 is in input order), decodes, measures (dmcmetric:
// STED; here: per-vertex distance and normal deviation on the shown frame),
// and renders one frame of the original and of each decode with three.js
// in headless Chromium (Debian's /usr/bin/chromium through playwright-core
// of build/node; nothing is downloaded). Writes into docs/bench/:
//   famc-frame-SEQ-R.png        the frame, 2x2: original, FAMC, Coddyc, Laplacian
//   famc-frame-SEQ-R-zoom.png   the same camera's crop (setViewOffset) on a
//                               region of smooth bending (--crop X,Y,S)
//   famc-frame-SEQ-R-error.png  per-vertex distance to the original, one
//                               colour scale for the three modes
// and prints a Markdown paragraph (stdout) for docs/BENCHMARKS.md.
// Builds nothing: run `make OUT=build/render` (or any build) first.
//
//   node tests/bench/render_famc.mjs [--bin build/release/bin] [--data ../shared/data/seq]
//        [--seq horse-gallop[,pcow,...]] [--bpfv 0.5] [--frame N] [--crop X,Y,S]
//        [--size 240x180] [--zoom-size 320x240] [--images full,zoom,error]
//        [--modes famc,coddyc,laplacian] [--out docs/bench] [--tmp /tmp/render-famc] [--fresh]
//
// --frame: the frame shown (default: the largest deformation speed, the
// global motion removed); --crop X,Y,S: crop centre in [0,1] image
// coordinates (y down) and its size as a fraction of the frame (default:
// CROPS below, else the window of largest mean FAMC normal deviation).
// --size WxH, --zoom-size WxH: one panel (default 240x180, of the crop
// 320x240); --images: which to write (full, zoom, error, and normal: a heat
// map of the normal deviation, -normal.png). Encodes are cached in --tmp by
// sequence, mode and rate (--fresh: encode again); OPENBLAS_NUM_THREADS=1
// so the bytes repeat. The images of docs/bench came from three runs:
//   --seq horse-gallop --bpfv 0.5; --seq horse-gallop --bpfv 1.0 --images zoom;
//   --seq chickenCrossing --bpfv 0.5 --images zoom (each with --bin build/render/bin)
import { execFile } from 'node:child_process';
import { promisify } from 'node:util';
import { deflateSync } from 'node:zlib';
import { existsSync, mkdirSync, readFileSync, rmSync, statSync, writeFileSync } from 'node:fs';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';
import { readPC2, readObjTriangles } from './anim_io.mjs';

const ROOT = resolve(dirname(fileURLToPath(import.meta.url)), '..', '..');
const args = process.argv.slice(2);
const opt = (name, dflt) => (args.indexOf(name) >= 0 ? args[args.indexOf(name) + 1] : dflt);
const bin = resolve(opt('--bin', 'build/release/bin'));
const data = resolve(opt('--data', '../shared/data/seq'));
const seqs = opt('--seq', 'horse-gallop').split(',');
const rateText = opt('--bpfv', '0.5'), rate = Number(rateText); // the text names the images
const modes = opt('--modes', 'famc,coddyc,laplacian').split(',');
const outDir = resolve(opt('--out', 'docs/bench'));
const tmp = resolve(opt('--tmp', '/tmp/render-famc'));
const frameArg = opt('--frame', null);
const cropArg = opt('--crop', null);
const NODE_MODULES = join(ROOT, 'build', 'node', 'node_modules');
const CHROMIUM = process.env.CHROMIUM || '/usr/bin/chromium';
const LABEL = { original: 'Original', famc: 'FAMC', coddyc: 'Coddyc', laplacian: 'Laplacian' };
const [W, H] = opt('--size', '240x180').split('x').map(Number); // one panel
const [ZW, ZH] = opt('--zoom-size', '320x240').split('x').map(Number); // one panel of the crop
const images = opt('--images', 'full,zoom,error').split(',');
const env = { ...process.env, OPENBLAS_NUM_THREADS: '1' };
const log = (s) => process.stderr.write(`${s}\n`);

const cache = join(tmp, 'cache');
if (args.includes('--fresh')) rmSync(cache, { recursive: true, force: true });
mkdirSync(cache, { recursive: true });
mkdirSync(outDir, { recursive: true });
for (const t of ['dmcenc', 'dmcdec', 'dmcmetric'])
  if (!existsSync(join(bin, t))) throw new Error(`${join(bin, t)} is missing: build first (make OUT=build/render)`);

// ---- encode, decode, measure (cached by sequence, mode, rate) ----
// The rate R is the file's without the stored vertex order (as with
// --reorder, the rate of every other benchmark): --keep-order stores the
// order, so the target is R plus the order's bpfv (the same bytes in every
// mode, measured once by a quick encode), and the decoded PC2 is in input order.
const run = promisify(execFile);
const fresh = (f, after) => existsSync(f) && statSync(f).size > 0 && (!after || statSync(f).mtimeMs >= statSync(after).mtimeMs);
async function orderBpfv(seq) {
  const pc2 = join(data, `${seq}.pc2`), obj = join(data, `${seq}.obj`), rep = join(cache, `${seq}-order.json`);
  if (!fresh(rep, join(bin, 'dmcenc'))) {
    const { stdout } = await run(join(bin, 'dmcenc'), [pc2, '--mesh', obj, '-o', join(cache, `${seq}-order.dmc`), '--keep-order',
      '--mode', 'coddyc', '-b', '1', '--json'], { env, maxBuffer: 1 << 24 });
    writeFileSync(rep, stdout);
  }
  const r = JSON.parse(readFileSync(rep, 'utf8'));
  return (r.permutation_bytes * 8) / (r.vertices * r.frames);
}
async function coded(seq, mode, order) {
  const pc2 = join(data, `${seq}.pc2`), obj = join(data, `${seq}.obj`);
  const base = join(cache, `${seq}-${mode}-r${rate}`);
  const dmc = `${base}.dmc`, dec = `${base}.pc2`, rep = `${base}.json`, met = `${base}.metric.json`;
  const target = +(rate + order).toFixed(6);
  if (!fresh(rep, join(bin, 'dmcenc')) || !fresh(dmc, join(bin, 'dmcenc'))) {
    const t0 = Date.now();
    const { stdout } = await run(join(bin, 'dmcenc'), [pc2, '--mesh', obj, '-o', dmc, '--keep-order', '--mode', mode,
      '--bpfv', String(target), '--no-progress', '--json'], { env, maxBuffer: 1 << 24 });
    writeFileSync(rep, stdout);
    log(`  ${seq} ${mode} --keep-order --bpfv ${target}: ${((Date.now() - t0) / 1e3).toFixed(0)} s`);
  }
  if (!fresh(dec, dmc)) await run(join(bin, 'dmcdec'), [dmc, '-o', dec, '-q'], { env });
  if (!fresh(met, dec)) writeFileSync(met, (await run(join(bin, 'dmcmetric'), [pc2, dec, '--mesh', obj, '--json'], { env })).stdout);
  const report = JSON.parse(readFileSync(rep, 'utf8')), metric = JSON.parse(readFileSync(met, 'utf8'));
  return { mode, dmc, dec, report, metric, target, bytes: statSync(dmc).size };
}

// vertex normals (area-weighted, as three's computeVertexNormals)
function normals(pos, off, tri, V) {
  const n = new Float64Array(V * 3);
  for (let t = 0; t < tri.length; t += 3) {
    const a = tri[t] * 3, b = tri[t + 1] * 3, c = tri[t + 2] * 3;
    const ux = pos[off + b] - pos[off + a], uy = pos[off + b + 1] - pos[off + a + 1], uz = pos[off + b + 2] - pos[off + a + 2];
    const vx = pos[off + c] - pos[off + a], vy = pos[off + c + 1] - pos[off + a + 1], vz = pos[off + c + 2] - pos[off + a + 2];
    const nx = uy * vz - uz * vy, ny = uz * vx - ux * vz, nz = ux * vy - uy * vx;
    for (const i of [a, b, c]) { n[i] += nx; n[i + 1] += ny; n[i + 2] += nz; }
  }
  for (let i = 0; i < V * 3; i += 3) {
    const l = Math.hypot(n[i], n[i + 1], n[i + 2]) || 1;
    n[i] /= l; n[i + 1] /= l; n[i + 2] /= l;
  }
  return n;
}

const pct = (a, p) => { const s = Float64Array.from(a).sort(); return s[Math.min(s.length - 1, Math.floor(p * s.length))]; };

// the frame of largest deformation speed: mean |v_f - v_{f-1} - (c_f - c_{f-1})|
function strongFrame(orig) {
  const { vertices: V, frames: F, positions: P } = orig;
  let best = 1, bestSpeed = -1;
  for (let f = 1; f < F; f++) {
    const o = f * V * 3, p = (f - 1) * V * 3, c = [0, 0, 0];
    for (let i = 0; i < V * 3; i++) c[i % 3] += (P[o + i] - P[p + i]) / V;
    let s = 0;
    for (let i = 0; i < V * 3; i += 3)
      s += Math.hypot(P[o + i] - P[p + i] - c[0], P[o + i + 1] - P[p + i + 1] - c[1], P[o + i + 2] - P[p + i + 2] - c[2]);
    if (s > bestSpeed) { bestSpeed = s; best = f; }
  }
  return best;
}

// ---- the page: three.js from build/node, served through page.route ----
const PAGE = `<!doctype html><html><body style="margin:0;background:#fff">
<script type="importmap">{"imports":{"three":"http://dmc.local/three/three.module.js"}}</script>
<script type="module">
import * as THREE from 'three';
const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(1);
renderer.outputColorSpace = THREE.SRGBColorSpace;
window.renderPanels = (job) => {
  const { W, H, index, panels, view, crop, cols } = job;
  renderer.setSize(W, H);
  const rows = Math.ceil(panels.length / cols);
  const sheet = document.createElement('canvas');
  sheet.width = W * cols; sheet.height = H * rows + (job.bar ? 22 : 0);
  const g = sheet.getContext('2d');
  g.fillStyle = '#fff'; g.fillRect(0, 0, sheet.width, sheet.height);
  const camera = new THREE.PerspectiveCamera(view.fov, W / H, view.near, view.far);
  camera.position.fromArray(view.eye); camera.up.fromArray(view.up); camera.lookAt(new THREE.Vector3().fromArray(view.target));
  if (crop) camera.setViewOffset(W, H, crop.x * W - crop.s * W / 2, crop.y * H - crop.s * H / 2, crop.s * W, crop.s * H);
  camera.updateProjectionMatrix();
  const idx = new THREE.BufferAttribute(Uint32Array.from(index), 1);
  panels.forEach((p, k) => {
    const scene = new THREE.Scene();
    scene.background = new THREE.Color(0xffffff);
    scene.add(new THREE.AmbientLight(0xffffff, 0.35));
    const sun = new THREE.DirectionalLight(0xffffff, 2.6);
    sun.position.fromArray(view.light); scene.add(sun);
    const geo = new THREE.BufferGeometry();
    geo.setAttribute('position', new THREE.BufferAttribute(Float32Array.from(p.positions), 3));
    geo.setIndex(idx);
    geo.computeVertexNormals();
    let mat;
    if (p.colors) {
      geo.setAttribute('color', new THREE.BufferAttribute(Float32Array.from(p.colors), 3));
      mat = new THREE.MeshStandardMaterial({ vertexColors: true, roughness: 0.9, metalness: 0 });
    } else mat = new THREE.MeshStandardMaterial({ color: 0xb8b8b8, roughness: 0.55, metalness: 0 });
    scene.add(new THREE.Mesh(geo, mat));
    renderer.render(scene, camera);
    const x = (k % cols) * W, y = Math.floor(k / cols) * H;
    g.drawImage(renderer.domElement, x, y);
    g.fillStyle = '#000'; g.font = 'bold 14px sans-serif'; g.fillText(p.label, x + 6, y + 18);
    if (p.note) { g.font = '12px sans-serif'; g.fillText(p.note, x + 6, y + 34); }
    g.strokeStyle = '#ccc'; g.strokeRect(x + 0.5, y + 0.5, W - 1, H - 1);
    geo.dispose(); mat.dispose();
  });
  if (job.bar) { // colour bar of the heat maps
    const y = H * rows + 4, x0 = 40, x1 = sheet.width - 150;
    for (let x = x0; x < x1; x++) {
      const c = job.ramp((x - x0) / (x1 - x0 - 1));
      g.fillStyle = 'rgb(' + c.map((v) => Math.round(255 * v)).join(',') + ')'; g.fillRect(x, y, 1, 14);
    }
    g.fillStyle = '#000'; g.font = '12px sans-serif';
    g.fillText('0', x0 - 12, y + 12); g.fillText(job.bar, x1 + 6, y + 12);
  }
  const img = g.getImageData(0, 0, sheet.width, sheet.height).data;
  let bin = '';
  for (let i = 0; i < img.length; i += 0x8000) bin += String.fromCharCode.apply(null, img.subarray(i, i + 0x8000));
  return { width: sheet.width, height: sheet.height, rgba: btoa(bin) };
};
// project points to [0,1] image coordinates with the view's camera
window.project = (view, W, H, pts) => {
  const camera = new THREE.PerspectiveCamera(view.fov, W / H, view.near, view.far);
  camera.position.fromArray(view.eye); camera.up.fromArray(view.up); camera.lookAt(new THREE.Vector3().fromArray(view.target));
  camera.updateProjectionMatrix(); camera.updateMatrixWorld();
  const v = new THREE.Vector3(), out = [];
  for (let i = 0; i < pts.length; i += 3) { v.set(pts[i], pts[i + 1], pts[i + 2]).project(camera); out.push((v.x + 1) / 2, (1 - v.y) / 2); }
  return out;
};
window.ready = true;
</script></body></html>`;

// heat ramp: white-ish blue -> yellow -> red (perceptually ordered enough)
const RAMP = `(t) => { t = Math.max(0, Math.min(1, t));
  const s = [[0.19,0.25,0.62],[0.25,0.63,0.85],[0.67,0.87,0.64],[0.99,0.85,0.35],[0.84,0.19,0.15]];
  const u = t * (s.length - 1), i = Math.min(s.length - 2, Math.floor(u)), f = u - i;
  return [0, 1, 2].map((k) => s[i][k] + f * (s[i + 1][k] - s[i][k])); }`;
const ramp = eval(RAMP); // the same function in Node and in the page
// default crops (centre x, y in [0,1], y down; size), with the default view:
// horse-gallop's front knees, chickenCrossing's neck and body
const CROPS = { 'horse-gallop': '0.3,0.7,0.24', chickenCrossing: '0.4,0.5,0.4' };
// what the renders show, judged by eye (the script measures, it does not judge)
const OBSERVED = {
  'horse-gallop@0.5': 'By eye, at 0.5 bpfv FAMC shows cluster transitions where the original bends smoothly (the crop): ' +
    'a shelf-like step across the far foreleg at the knee and a kink above it, where two pieces of the leg meet at an ' +
    'angle instead of bending; the near knee is slightly more angular than the original\'s. (The cluster map is not exposed, so the ' +
    'boundaries are inferred from the shape: steps across a limb at a joint.) The per-vertex numbers do not single FAMC ' +
    'out: on this frame its distances and normal deviations are the lowest of the three modes, and its STED is about Coddyc\'s (Laplacian\'s is 40% lower). ' +
    'The steps are few and local, but they are lines across the surface, and the eye picks them up where Coddyc\'s ' +
    'error is bumpy noise spread over the body and legs and Laplacian\'s is a smooth rounding of the knees; ' +
    'neither of those shows steps at cluster-like boundaries.',
  'horse-gallop@1.0': 'By eye, at 1.0 bpfv the FAMC steps are gone from the same crop (smooth knees, as in Laplacian); ' +
    'Coddyc is smooth too but its far foreleg is displaced and thinner. On horse-gallop the effect of the paper\'s figure 9 ' +
    'appears at 0.5 bpfv and not at 1.0.',
  'chickenCrossing@0.5': 'By eye, at 0.5 bpfv FAMC is the worst of the three on chickenCrossing (STED 4.4 times ' +
    'Laplacian\'s): a crease runs along the underside of the neck, the body is swollen and the wing is out of place, ' +
    'i.e. whole parts move with a wrong transform as well as meeting at creases; Coddyc and Laplacian at the same rate ' +
    'keep the smooth neck and body.',
};

// a side view: looking along the box's thinnest horizontal axis (y is up in the shared data)
function sideView(P, off, V) {
  const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
  for (let i = 0; i < V; i++) for (let k = 0; k < 3; k++) { lo[k] = Math.min(lo[k], P[off + i * 3 + k]); hi[k] = Math.max(hi[k], P[off + i * 3 + k]); }
  const c = lo.map((l, k) => (l + hi[k]) / 2), ext = hi.map((h, k) => h - lo[k]);
  const thin = ext[0] < ext[2] ? 0 : 2, wide = 2 - thin;
  const fov = 30, aspect = W / H;
  const half = Math.max(ext[1] / 2, ext[wide] / 2 / aspect) * 1.1;
  const dist = half / Math.tan((fov / 2) * Math.PI / 180) + ext[thin] / 2;
  // slightly from the front-above, rotated 25 degrees about the vertical
  const a = 25 * Math.PI / 180, dir = [0, 0.25, 0];
  dir[thin] = Math.cos(a); dir[wide] = Math.sin(a);
  const l = Math.hypot(...dir);
  const eye = c.map((v, k) => v + (dir[k] / l) * dist);
  const light = [0, 0, 0]; light[thin] = 1; light[wide] = -0.6; light[1] = 1.4;
  return { fov, near: dist / 20, far: dist * 4, eye, target: c, up: [0, 1, 0], light: light.map((v, k) => c[k] + v * dist), diag: Math.hypot(...ext) };
}

// PNG of RGBA pixels: 8-bit grey when every pixel is grey, else RGB (no
// alpha: the sheets are opaque); each row's filter the one of least
// absolute sum (the usual heuristic); small files for docs/bench
const CRC = Array.from({ length: 256 }, (_, n) => { let c = n; for (let k = 0; k < 8; k++) c = c & 1 ? 0xedb88320 ^ (c >>> 1) : c >>> 1; return c >>> 0; });
function png(width, height, rgba) {
  let grey = true;
  for (let i = 0; i < rgba.length && grey; i += 4) grey = rgba[i] === rgba[i + 1] && rgba[i] === rgba[i + 2];
  const ch = grey ? 1 : 3, stride = width * ch, raw = Buffer.alloc((stride + 1) * height);
  let prev = Buffer.alloc(stride), row = Buffer.alloc(stride);
  const cand = [0, 1, 2, 3, 4].map(() => Buffer.alloc(stride));
  for (let y = 0; y < height; y++) {
    for (let x = 0; x < width; x++) for (let c = 0; c < ch; c++) row[x * ch + c] = rgba[(y * width + x) * 4 + c];
    let best = 0, bestSum = Infinity;
    for (let f = 0; f < 5; f++) {
      let sum = 0;
      for (let i = 0; i < stride; i++) {
        const a = i >= ch ? row[i - ch] : 0, b = prev[i], c = i >= ch ? prev[i - ch] : 0;
        const p = a + b - c, pa = Math.abs(p - a), pb = Math.abs(p - b), pc = Math.abs(p - c);
        const pred = [0, a, b, (a + b) >> 1, pa <= pb && pa <= pc ? a : pb <= pc ? b : c][f];
        const v = (row[i] - pred) & 255;
        cand[f][i] = v; sum += v < 128 ? v : 256 - v;
      }
      if (sum < bestSum) { bestSum = sum; best = f; }
    }
    raw[y * (stride + 1)] = best; cand[best].copy(raw, y * (stride + 1) + 1);
    [prev, row] = [row, prev];
  }
  const chunk = (type, body) => {
    const head = Buffer.alloc(8); head.writeUInt32BE(body.length, 0); head.write(type, 4, 'latin1');
    let c = 0xffffffff;
    for (const byte of Buffer.concat([head.subarray(4), body])) c = CRC[(c ^ byte) & 255] ^ (c >>> 8);
    const tail = Buffer.alloc(4); tail.writeUInt32BE((c ^ 0xffffffff) >>> 0, 0);
    return Buffer.concat([head, body, tail]);
  };
  const ihdr = Buffer.alloc(13);
  ihdr.writeUInt32BE(width, 0); ihdr.writeUInt32BE(height, 4); ihdr[8] = 8; ihdr[9] = grey ? 0 : 2;
  return Buffer.concat([Buffer.from([137, 80, 78, 71, 13, 10, 26, 10]), chunk('IHDR', ihdr),
    chunk('IDAT', deflateSync(raw, { level: 9 })), chunk('IEND', Buffer.alloc(0))]);
}

async function main() {
  const { chromium } = await import(pathToFileURL(join(NODE_MODULES, 'playwright-core', 'index.mjs')).href);
  const browser = await chromium.launch({ executablePath: CHROMIUM, timeout: 30000,
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking',
           '--use-angle=swiftshader', '--enable-unsafe-swiftshader'] });
  const page = await browser.newPage({ viewport: { width: 400, height: 300 } });
  page.on('pageerror', (e) => log(`page: ${e.message}`));
  await page.route('http://dmc.local/**', (route) => {
    const path = new URL(route.request().url()).pathname;
    if (path === '/') return route.fulfill({ contentType: 'text/html', body: PAGE });
    const m = path.match(/^\/three\/([\w.]+\.js)$/);
    if (!m) return route.fulfill({ status: 404, body: '' });
    return route.fulfill({ contentType: 'text/javascript', body: readFileSync(join(NODE_MODULES, 'three', 'build', m[1])) });
  });
  await page.goto('http://dmc.local/');
  await page.waitForFunction(() => window.ready === true, null, { timeout: 60000 });
  await page.evaluate(`window.rampFn = ${RAMP}`);

  // every encode at once (they wait on the optimiser; the machine's cores share them)
  const coding = Object.fromEntries(seqs.map((seq) => [seq, orderBpfv(seq).then((order) =>
    Promise.all(modes.map((m) => coded(seq, m, order))))]));
  const sections = [], files = [];
  for (const seq of seqs) {
    log(`${seq}:`);
    const orig = readPC2(join(data, `${seq}.pc2`)), tri = readObjTriangles(join(data, `${seq}.obj`));
    const V = orig.vertices, F = orig.frames;
    const frame = frameArg !== null ? Number(frameArg) : strongFrame(orig);
    const off = frame * V * 3, slice = (P) => Array.from(P.subarray(off, off + V * 3));
    const runs = await coding[seq];
    const view = sideView(orig.positions, off, V);
    const n0 = normals(orig.positions, off, tri, V);
    for (const r of runs) {
      const P = readPC2(r.dec).positions;
      r.positions = P.subarray(off, off + V * 3);
      r.dist = new Float64Array(V); r.angle = new Float64Array(V);
      const n = normals(P, off, tri, V);
      for (let i = 0; i < V; i++) {
        r.dist[i] = Math.hypot(P[off + 3 * i] - orig.positions[off + 3 * i], P[off + 3 * i + 1] - orig.positions[off + 3 * i + 1],
                               P[off + 3 * i + 2] - orig.positions[off + 3 * i + 2]) / view.diag;
        const d = n[3 * i] * n0[3 * i] + n[3 * i + 1] * n0[3 * i + 1] + n[3 * i + 2] * n0[3 * i + 2];
        r.angle[i] = Math.acos(Math.max(-1, Math.min(1, d))) * 180 / Math.PI;
      }
      r.bpfvFile = (r.bytes * 8) / (V * F);
      r.bpfv = ((r.bytes - r.report.permutation_bytes) * 8) / (V * F);
      r.sted = r.metric.sted ?? r.metric.STED;
      log(`  ${LABEL[r.mode]}: ${r.bytes} B, ${r.bpfv.toFixed(3)} bpfv, STED ${r.sted}, frame ${frame}: ` +
          `normal deviation median ${pct(r.angle, 0.5).toFixed(2)} p95 ${pct(r.angle, 0.95).toFixed(2)} deg, ` +
          `distance p95 ${(100 * pct(r.dist, 0.95)).toFixed(3)}% of the diagonal` + (r.report.clusters ? `, ${r.report.clusters} clusters` : ''));
    }

    // the crop: --crop, else the sequence's (chosen by eye: joints that bend
    // smoothly in the original), else the window of the image where FAMC's
    // (else the first mode's) mean normal deviation is largest
    let crop;
    const cropText = cropArg ?? CROPS[seq];
    if (cropText) { const [x, y, s] = cropText.split(',').map(Number); crop = { x, y, s }; }
    else {
      const focus = runs.find((r) => r.mode === 'famc') || runs[0];
      const uv = await page.evaluate(([v, w, h, p]) => window.project(v, w, h, p), [view, W, H, slice(orig.positions)]);
      const s = 0.3, grid = 40;
      let best = -1;
      for (let gy = 0; gy <= grid; gy++) for (let gx = 0; gx <= grid; gx++) {
        const cx = s / 2 + (1 - s) * gx / grid, cy = s / 2 + (1 - s) * gy / grid;
        let sum = 0, count = 0;
        for (let i = 0; i < V; i++)
          if (Math.abs(uv[2 * i] - cx) < s / 2 && Math.abs(uv[2 * i + 1] - cy) < s / 2) { sum += focus.angle[i]; count++; }
        if (count >= 0.02 * V && sum / count > best) { best = sum / count; crop = { x: cx, y: cy, s }; }
      }
    }
    log(`  frame ${frame}, crop ${crop.x.toFixed(3)},${crop.y.toFixed(3)},${crop.s}`);

    const note = (r) => `${r.bpfv.toFixed(2)} bpfv, STED ${r.sted.toFixed(4)}`;
    const panels = [{ label: `${LABEL.original}, frame ${frame}`, positions: slice(orig.positions) },
      ...runs.map((r) => ({ label: LABEL[r.mode], note: note(r), positions: Array.from(r.positions) }))];
    const write = async (name, job) => {
      const img = await page.evaluate((j) => { j.ramp = window.rampFn; return window.renderPanels(j); }, job);
      const file = join(outDir, name);
      writeFileSync(file, png(img.width, img.height, Buffer.from(img.rgba, 'base64')));
      files.push(file);
      log(`  ${file}: ${statSync(file).size} B`);
    };
    const index = Array.from(tri);
    const name = `famc-frame-${seq}-${rateText}`;
    if (images.includes('full')) await write(`${name}.png`, { W, H, index, panels, view, cols: 2 });
    if (images.includes('zoom')) await write(`${name}-zoom.png`, { W: ZW, H: ZH, index, panels, view, crop, cols: 2 });
    // heat maps: one scale, the largest 99th percentile of the modes; distance
    // (-error) and normal deviation (-normal, the shading's error)
    const heatMap = async (file, key, unit, label) => {
      const top = Math.max(...runs.map((r) => pct(r[key], 0.99)));
      const heat = runs.map((r) => ({ label: `${LABEL[r.mode]} ${label}`, note: `95th percentile ${unit(pct(r[key], 0.95))}`,
        positions: Array.from(r.positions), colors: Array.from(r[key]).flatMap((d) => ramp(d / top).map((c) => c ** 2.2)) }));
      await write(file, { W, H, index, panels: heat, view, cols: heat.length, bar: unit(top) });
      return top;
    };
    let top = 0, topAngle = 0;
    if (images.includes('error')) top = await heatMap(`${name}-error.png`, 'dist', (d) => `${(100 * d).toFixed(2)}% of the diagonal`, 'distance');
    if (images.includes('normal')) topAngle = await heatMap(`${name}-normal.png`, 'angle', (a) => `${a.toFixed(1)}°`, 'normals');
    sections.push({ seq, frame, V, F, runs, crop, top, topAngle });
  }
  await browser.close();

  // ---- the Markdown paragraph ----
  const rel = (f) => f.startsWith(join(ROOT, 'docs') + '/') ? f.slice(join(ROOT, 'docs').length + 1) : f;
  const cmd = `node tests/bench/render_famc.mjs ${args.join(' ')}`.trim();
  const lines = [];
  for (const s of sections) {
    const name = `famc-frame-${s.seq}-${rateText}`;
    const rows = s.runs.map((r) => `${LABEL[r.mode]} ${r.bpfv.toFixed(3)} bpfv, STED ${r.sted.toFixed(4)}, ` +
      `normal deviation median ${pct(r.angle, 0.5).toFixed(1)}° / 95th percentile ${pct(r.angle, 0.95).toFixed(1)}°` +
      (r.report.clusters ? ` (${r.report.clusters} clusters)` : ''));
    lines.push(`**${s.seq}** (${s.V} vertices, ${s.F} frames), frame ${s.frame} (the fastest deformation), ` +
      `${rateText} bpfv: ${rows.join('; ')}. Rates are the files' without the stored vertex order ` +
      `(encoded with \`--keep-order --bpfv ${s.runs[0].target}\`, so the decodes are in input order; ` +
      `the order is ${(s.runs[0].bpfvFile - s.runs[0].bpfv).toFixed(3)} bpfv in every mode), connectivity included; ` +
      `normal deviation: the angle between each vertex's smooth-shading normal on the decoded and the original frame.`, '');
    if (images.includes('full')) lines.push(`![${s.seq} frame ${s.frame} at ${rateText} bpfv: original, FAMC, Coddyc, Laplacian](${rel(join(outDir, `${name}.png`))})`);
    if (images.includes('zoom')) lines.push(`![${s.seq} frame ${s.frame} at ${rateText} bpfv, crop (${s.crop.x.toFixed(2)}, ${s.crop.y.toFixed(2)}, ${s.crop.s})](${rel(join(outDir, `${name}-zoom.png`))})`);
    if (images.includes('error')) lines.push(`![${s.seq} frame ${s.frame} at ${rateText} bpfv, distance to the original, 0 to ${(100 * s.top).toFixed(2)}% of the diagonal](${rel(join(outDir, `${name}-error.png`))})`);
    if (images.includes('normal')) lines.push(`![${s.seq} frame ${s.frame} at ${rateText} bpfv, normal deviation, 0 to ${s.topAngle.toFixed(1)}°](${rel(join(outDir, `${name}-normal.png`))})`);
    lines.push('');
    if (OBSERVED[`${s.seq}@${rateText}`]) lines.push(OBSERVED[`${s.seq}@${rateText}`], '');
  }
  lines.push(`Reproduce: \`${cmd}\` (after \`make OUT=build/render\`; encodes cached in ${tmp}/cache).`);
  process.stdout.write(lines.join('\n') + '\n');
}

main().catch((e) => { console.error(e); process.exit(1); });
