// dmc-decoder/three (js/src/three.js) in Debian's headless Chromium (WebGL2
// on SwiftShader) against the pinned three.js of build/node (make web-npm):
//   - DMCLoader streams the file from the throttled server: onLoad gets the
//     mesh before the last segment is in, every segment arrives, progress is reported;
//   - the GPU's positions and vertex normals (read back through a float
//     render target by a ShaderMaterial the mesh patched) equal the CPU
//     decoder's positionsAt and three's computeVertexNormals of them;
//   - a frame drawn by the DMCMesh with a MeshStandardMaterial and three's
//     lights matches the same frame drawn from CPU-decoded positions in a
//     plain BufferGeometry with the same material (screenshots in build/browser/);
//   - an AnimationMixer plays mesh.animations[0]: time advances, LoopRepeat
//     wraps, LoopOnce with clampWhenFinished holds the last frame, paused holds;
//   - examples/web/three.html plays the file through the new entry;
//   - a FAMC file (mode 2, decoded by the package's FAMC module): the GPU's
//     positions are the decoder's bit for bit (uploaded a frame at a time),
//     its normals those of computeVertexNormals.
import assert from 'node:assert/strict';
import { after, before, test } from 'node:test';
import { existsSync, mkdirSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { ARTEFACTS, NODE_MODULES, SHARED, encode, launch, missing, pixelDiff, read, testAnimation } from './helpers.mjs';
import { startServer } from '../../examples/web/server.mjs';

const skip = missing() || (!existsSync(join(NODE_MODULES, 'three', 'package.json')) && 'three is not in build/node (make web-npm)') ||
  (!existsSync(join(ARTEFACTS, '..', '..', 'js', 'dist', 'three.mjs')) && 'js/dist/three.mjs is not built (make js)') || false;
const DIR = join(ARTEFACTS, 'three');
const TIMEOUT = 120000;
let browser = null, server = null, anim = null, bytes = null, page = null, famc = null;
const log = [];

// The test page: a 480x360 canvas (no antialiasing, pixel ratio 1), three's
// lights, a DMCMesh and a reference Mesh with the same material.
const PAGE = `<!doctype html>
<html><head><meta charset="utf-8"><link rel="icon" href="data:,">
<script type="importmap">{ "imports": {
  "three": "/vendor/three/build/three.module.js",
  "dmc-decoder": "/dist/index.mjs",
  "dmc-decoder/three": "/dist/three.mjs"
} }</script>
<script type="module">
import * as THREE from 'three';
import { DMCLoader } from 'dmc-decoder/three';
import { createDecoder } from 'dmc-decoder';
const W = 480, H = 360;
const renderer = new THREE.WebGLRenderer({ antialias: false, preserveDrawingBuffer: true });
renderer.setPixelRatio(1);
renderer.setSize(W, H);
document.body.appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0x1c1f24);
scene.add(new THREE.HemisphereLight(0xddeeff, 0x302520, 1.2));
const sun = new THREE.DirectionalLight(0xffffff, 2.5);
sun.position.set(1, 2, 1.5);
scene.add(sun);
const camera = new THREE.PerspectiveCamera(40, W / H, 0.01, 100);
const material = new THREE.MeshStandardMaterial({ color: 0xc07040, roughness: 0.5, metalness: 0.1 });
const T = window.T = { events: [], progress: [], error: null };
let mesh = null, ref = null, cpu = null;

T.load = (url) => new Promise((resolve) => {
  const t0 = performance.now();
  new DMCLoader().setMaterial(material).load(url, (m) => {
    mesh = m;
    T.onLoad = { ms: performance.now() - t0, framesDecoded: m.framesDecoded, frameCount: m.frameCount, complete: m.complete };
    m.addEventListener('segment', (e) => T.events.push({ type: 'segment', index: e.index, framesDecoded: m.framesDecoded }));
    m.addEventListener('complete', () => { T.events.push({ type: 'complete' }); T.completeMs = performance.now() - t0; });
    scene.add(m);
    m.loaded.then(() => resolve(T.onLoad), (e) => { T.error = e.message; resolve(T.onLoad); });
  }, (e) => T.progress.push([e.loaded, e.total]), (e) => { T.error = String(e && e.message || e); resolve(null); });
});

// the CPU reference: the same file decoded whole, drawn as a plain BufferGeometry
T.reference = async (url) => {
  if (cpu) return { vertexCount: cpu.vertexCount, frameCount: cpu.frameCount, fps: cpu.fps, segmentCount: cpu.segmentCount };
  const bytes = new Uint8Array(await (await fetch(url)).arrayBuffer());
  cpu = (await createDecoder()).decode(bytes);
  const g = new THREE.BufferGeometry();
  g.setIndex(new THREE.BufferAttribute(cpu.indices, 1));
  g.setAttribute('position', new THREE.BufferAttribute(new Float32Array(cpu.vertexCount * 3), 3));
  ref = new THREE.Mesh(g, material.clone());
  scene.add(ref);
  return { vertexCount: cpu.vertexCount, frameCount: cpu.frameCount, fps: cpu.fps, segmentCount: cpu.segmentCount };
};

function cpuFrame(f) {
  const p = ref.geometry.getAttribute('position');
  cpu.positionsAt(f, p.array);
  p.needsUpdate = true;
  ref.geometry.computeVertexNormals();
  ref.geometry.computeBoundingSphere();
}

T.aim = (f) => {
  cpuFrame(f);
  const box = new THREE.Box3().setFromBufferAttribute(ref.geometry.getAttribute('position'));
  const size = box.getSize(new THREE.Vector3()).length(), c = box.getCenter(new THREE.Vector3());
  camera.position.copy(c).add(new THREE.Vector3(0.5, 0.2, 1).normalize().multiplyScalar(size * 1.1));
  camera.lookAt(c);
  camera.near = size / 100;
  camera.far = size * 10;
  camera.updateProjectionMatrix();
};

function pixels() {
  const gl = renderer.getContext(), d = new Uint8Array(W * H * 4);
  gl.readPixels(0, 0, W, H, gl.RGBA, gl.UNSIGNED_BYTE, d);
  return d;
}

// frame f drawn by the GPU mesh and by the CPU reference: pixel differences
T.compare = (f) => {
  const shots = {};
  mesh.setFrame(f);
  mesh.visible = true; ref.visible = false;
  renderer.render(scene, camera);
  const a = pixels();
  shots.gpu = renderer.domElement.toDataURL();
  cpuFrame(f);
  mesh.visible = false; ref.visible = true;
  renderer.render(scene, camera);
  const b = pixels();
  shots.cpu = renderer.domElement.toDataURL();
  mesh.visible = true; ref.visible = false;
  return { frame: mesh.frame, ...pixelDiff(a, b), shots };
};
${pixelDiff}

// the GPU's positions (mode 0) or vertex normals (mode 1) of frame f, read
// back: one point per vertex into a float render target
let readback = null;
T.read = (f, mode, indexed) => {
  const V = mesh.animation.vertexCount, RW = 256, RH = Math.ceil(V / RW);
  if (!readback) {
    const mat = new THREE.ShaderMaterial({
      uniforms: { uMode: { value: 0 } },
      vertexShader: \`uniform int uMode;
varying vec3 vOut;
void main() {
  #include <beginnormal_vertex>
  #include <begin_vertex>
  vOut = uMode == 0 ? transformed : objectNormal;
  gl_PointSize = 1.0;
  gl_Position = vec4((float(gl_VertexID % \${RW}) + 0.5) / \${RW}.0 * 2.0 - 1.0, (float(gl_VertexID / \${RW}) + 0.5) / \${RH}.0 * 2.0 - 1.0, 0.0, 1.0);
}\`,
      fragmentShader: 'varying vec3 vOut;\\nvoid main() { gl_FragColor = vec4(vOut, 1.0); }',
    });
    mesh.patchMaterial(mat);
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.BufferAttribute(new Float32Array(V * 3), 3));
    const points = new THREE.Points(g, mat);
    points.frustumCulled = false;
    const s = new THREE.Scene();
    s.add(points);
    const target = new THREE.WebGLRenderTarget(RW, RH, { type: THREE.FloatType, minFilter: THREE.NearestFilter,
      magFilter: THREE.NearestFilter, depthBuffer: false });
    readback = { mat, s, target, g };
  }
  readback.g.setIndex(indexed ? mesh.geometry.index : null);
  mesh.setFrame(f);
  readback.mat.uniforms.uMode.value = mode;
  renderer.setRenderTarget(readback.target);
  renderer.setClearColor(0x000000, 0);
  renderer.clear();
  renderer.render(readback.s, camera);
  const out = new Float32Array(RW * RH * 4);
  renderer.readRenderTargetPixels(readback.target, 0, 0, RW, RH, out);
  renderer.setRenderTarget(null);
  const gpu = new Float32Array(V * 3);
  for (let v = 0; v < V; v++) for (let k = 0; k < 3; k++) gpu[v * 3 + k] = out[v * 4 + k];
  cpuFrame(f);
  const want = ref.geometry.getAttribute(mode === 0 ? 'position' : 'normal').array;
  let max = 0, diag = 0;
  const box = new THREE.Box3().setFromBufferAttribute(ref.geometry.getAttribute('position'));
  diag = box.getSize(new THREE.Vector3()).length();
  for (let i = 0; i < want.length; i++) max = Math.max(max, Math.abs(gpu[i] - want[i]));
  return { frame: mesh.frame, max, diag };
};

// ms a frame (each waited for by a readPixels) with the GPU's vertex normals and with flatShading
// (the vertex shader then reconstructs only the vertex's own position)
T.timing = (f) => {
  const gl = renderer.getContext(), out = {};
  mesh.setFrame(f);
  ref.visible = false;
  for (const flat of [false, true]) {
    mesh.material.flatShading = flat;
    mesh.material.needsUpdate = true;
    const px = new Uint8Array(4);
    renderer.render(scene, camera);
    gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, px);
    const t0 = performance.now();
    for (let i = 0; i < 10; i++) { renderer.render(scene, camera); gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, px); }
    out[flat ? 'flat' : 'smooth'] = (performance.now() - t0) / 10;
  }
  mesh.material.flatShading = false;
  mesh.material.needsUpdate = true;
  return out;
};

// mesh.positionsAt of a released segment (its arrays) against the decoder's
T.exact = (f) => {
  const a = mesh.positionsAt(f), b = cpu.positionsAt(f);
  let diff = 0;
  for (let i = 0; i < a.length; i++) if (a[i] !== b[i]) diff++;
  return { released: mesh.animation.segmentAt(f).released, diff };
};

// the AnimationMixer habits
T.mixer = () => {
  const r = {}, fps = mesh.fps, D = mesh.duration, N = mesh.frameCount;
  const mixer = new THREE.AnimationMixer(mesh);
  const action = mixer.clipAction(mesh.animations[0]);
  action.play();
  mixer.update(0);
  r.start = mesh.frame;
  mixer.update(1.0);
  r.after1 = mesh.frame; r.want1 = Math.floor(fps);
  mixer.update(D - 1.0 + 0.5); // past the end: LoopRepeat wraps to 0.5 s
  r.wrapped = mesh.frame; r.wantWrapped = Math.floor(0.5 * fps);
  action.paused = true;
  mixer.update(0.7);
  r.paused = mesh.frame;
  action.paused = false;
  action.timeScale = 2;
  mixer.update(0.25); // 0.5 s of animation
  r.scaled = mesh.frame; r.wantScaled = Math.floor(1.0 * fps);
  action.timeScale = 1;
  action.reset();
  action.setLoop(THREE.LoopOnce, 1);
  action.clampWhenFinished = true;
  mixer.update(D + 3);
  r.once = mesh.frame; r.last = N - 1; r.running = action.isRunning();
  action.stop();
  mixer.uncacheRoot(mesh);
  mesh.time = 2.0;
  r.set = mesh.frame; r.wantSet = Math.floor(2.0 * fps);
  return r;
};

// real time: a render loop with an AnimationMixer for ms milliseconds
// real time: renders until 3 distinct frames have been shown (however slow
// the renderer), and returns the mixer's time against the clock it was fed
T.play = () => new Promise((resolve) => {
  const mixer = new THREE.AnimationMixer(mesh);
  mixer.clipAction(mesh.animations[0]).play();
  const frames = new Set();
  let time = 0, first = null, last = null;
  renderer.setAnimationLoop((now) => {
    mixer.update(last === null ? 0 : (now - last) / 1000);
    if (first === null) first = now;
    last = now;
    renderer.render(scene, camera);
    frames.add(mesh.frame);
    time = Math.max(time, mesh.time);
    if (frames.size >= 3 || now - first > 20000) {
      renderer.setAnimationLoop(null);
      mixer.stopAllAction();
      resolve({ frames: frames.size, time, elapsed: (last - first) / 1000, duration: mesh.duration });
    }
  });
});
// a new mesh and reference for the next file
T.reset = () => {
  if (mesh) { scene.remove(mesh); mesh.dispose(); }
  if (ref) scene.remove(ref);
  if (cpu) cpu.dispose();
  mesh = ref = cpu = readback = null;
};
T.ready = true;
</script></head><body style="margin:0"></body></html>`;

before(async () => {
  if (skip) return;
  mkdirSync(join(DIR, 'data'), { recursive: true });
  anim = testAnimation(join(DIR, 'data'));
  bytes = read(anim.file);
  // a FAMC file: horse-gallop when ../shared/data has it, else the test animation's input
  const horse = join(SHARED, 'seq', 'horse-gallop.pc2');
  famc = existsSync(horse) ? encode(horse, join(DIR, 'data'), 'horse-famc', ['--mode', 'famc'])
    : encode(join(DIR, 'data', 'sample.pc2'), join(DIR, 'data'), 'famc', ['--mode', 'famc']); // testAnimation made it
  writeFileSync(join(DIR, 'three-test.html'), PAGE);
  // the file arrives in about 3 s under /t/data/; /u/ serves it at once (the reference)
  const kbits = Math.ceil(bytes.length * 8 / 3000);
  server = await startServer({ mounts: [['/t/', DIR], ['/u/', join(DIR, 'data')]], throttle: kbits, throttlePrefix: '/t/data/' });
  browser = await launch();
  page = await browser.newPage({ viewport: { width: 480, height: 360 } });
  page.on('console', (m) => log.push(m.text()));
  page.on('pageerror', (e) => log.push('pageerror ' + e.message));
  await page.goto(server.url + 't/three-test.html', { timeout: 20000 });
  await page.waitForFunction(() => window.T && window.T.ready, null, { timeout: 20000 });
});

after(async () => {
  if (browser) await browser.close();
  if (server) await server.close();
});

const noErrors = () => assert.ok(!log.some((l) => /pageerror|THREE\.WebGLProgram|ERROR|error/.test(l)), log.join(' | '));

test('DMCLoader streams: onLoad before the file is complete, then every segment, progress', { skip, timeout: TIMEOUT }, async (t) => {
  const onLoad = await page.evaluate((url) => window.T.load(url), 'data/' + anim.name + '.dmc');
  const T = await page.evaluate(() => ({ events: window.T.events, progress: window.T.progress, error: window.T.error,
                                        completeMs: window.T.completeMs }));
  assert.equal(T.error, null);
  noErrors();
  t.diagnostic(`${anim.name}: ${bytes.length} bytes; onLoad after ${onLoad.ms.toFixed(0)} ms with ${onLoad.framesDecoded} of ` +
               `${onLoad.frameCount} frames, complete after ${T.completeMs.toFixed(0)} ms`);
  assert.ok(onLoad.framesDecoded > 0 && onLoad.framesDecoded < onLoad.frameCount, 'onLoad came with part of the frames');
  assert.equal(onLoad.complete, false);
  const segs = T.events.filter((e) => e.type === 'segment');
  assert.ok(segs.length >= 2, 'segment events after onLoad');
  assert.deepEqual(T.events.at(-1), { type: 'complete' });
  for (let i = 1; i < segs.length; i++) assert.ok(segs[i].framesDecoded > segs[i - 1].framesDecoded);
  assert.ok(T.progress.length > 1);
  assert.deepEqual(T.progress.at(-1), [bytes.length, bytes.length]);
});

test('the GPU positions and vertex normals equal the CPU decode\'s', { skip, timeout: TIMEOUT }, async (t) => {
  const info = await page.evaluate((url) => window.T.reference(url), '/u/' + anim.name + '.dmc');
  const frames = [0, info.frameCount >> 1, info.frameCount - 1];
  let pos = 0, nrm = 0, diag = 0;
  for (const f of frames) {
    const p = await page.evaluate((f) => window.T.read(f, 0), f);
    const n = await page.evaluate((f) => window.T.read(f, 1), f);
    // the same through the mesh's index (an indexed draw's gl_VertexID)
    const pi = await page.evaluate((f) => window.T.read(f, 0, true), f);
    const ni = await page.evaluate((f) => window.T.read(f, 1, true), f);
    assert.equal(p.frame, f);
    pos = Math.max(pos, p.max / p.diag, pi.max / p.diag);
    diag = p.diag;
    nrm = Math.max(nrm, n.max, ni.max);
  }
  for (const f of frames) assert.deepEqual(await page.evaluate((f) => window.T.exact(f), f), { released: true, diff: 0 },
                                           'mesh.positionsAt of a released segment has the decoder\'s bits');
  noErrors();
  t.diagnostic(`${info.vertexCount} vertices, frames ${frames.join(', ')}: positions within ${pos.toExponential(2)} of the ` +
               `diagonal (${(pos * diag).toExponential(2)}), unit normals within ${nrm.toExponential(2)}`);
  // SwiftShader: the shader sums the PCA terms in the decoder's order, so the
  // positions are the decoder's bits (a GPU that fuses multiply-adds would
  // differ within rounding); normals measured within 2.1e-7 of three's
  assert.equal(pos, 0, `positions differ by ${pos} of the diagonal`);
  assert.ok(nrm <= 1e-6, `normals differ by ${nrm}`);
});

test('a DMCMesh frame with MeshStandardMaterial and lights matches the CPU-decoded BufferGeometry', { skip, timeout: TIMEOUT }, async (t) => {
  const info = await page.evaluate((url) => window.T.reference(url), '/u/' + anim.name + '.dmc');
  const worst = { max: 0, over2: 0, mean: 0 };
  for (const f of [info.frameCount >> 2, info.frameCount - 1]) {
    await page.evaluate((f) => window.T.aim(f), f);
    const r = await page.evaluate((f) => window.T.compare(f), f);
    assert.equal(r.frame, f);
    for (const k of ['gpu', 'cpu'])
      writeFileSync(join(ARTEFACTS, `three-${k}-${f}.png`), Buffer.from(r.shots[k].split(',')[1], 'base64'));
    t.diagnostic(`frame ${f}: ${(100 * r.lit).toFixed(1)} % of the canvas lit in ${r.shades} shades; largest channel difference ` +
                 `${r.max}/255, mean ${r.mean.toFixed(4)}; ${(100 * r.over0).toFixed(3)} % of pixels differ, ${(100 * r.over2).toFixed(3)} % by more than 2, ${(100 * r.over8).toFixed(3)} % over 8`);
    assert.ok(r.lit > 0.05 && r.shades > 20, 'the frame is drawn and shaded');
    worst.max = Math.max(worst.max, r.max);
    worst.over2 = Math.max(worst.over2, r.over2);
    worst.mean = Math.max(worst.mean, r.mean);
  }
  const ms = await page.evaluate((f) => window.T.timing(f), info.frameCount >> 1);
  t.diagnostic(`SwiftShader, 480x360: ${ms.smooth.toFixed(1)} ms a frame with the GPU's vertex normals, ${ms.flat.toFixed(1)} ms flat-shaded`);
  noErrors();
  // measured on pdance (SwiftShader, positions exact): identical images; a
  // normal's last bits may move a pixel by 1/255
  assert.ok(worst.max <= 1, `a pixel differs by ${worst.max}/255`);
  assert.equal(worst.over2, 0, `${worst.over2} of the pixels differ by more than 2/255`);
  assert.ok(worst.mean <= 1e-4, `mean difference ${worst.mean}/255`);
});

test('an AnimationMixer plays it: time advances, LoopRepeat wraps, LoopOnce holds the last frame, paused holds', { skip, timeout: TIMEOUT }, async (t) => {
  const r = await page.evaluate(() => window.T.mixer());
  t.diagnostic(JSON.stringify(r));
  assert.equal(r.start, 0);
  assert.equal(r.after1, r.want1);
  assert.equal(r.wrapped, r.wantWrapped);
  assert.equal(r.paused, r.wrapped);
  assert.equal(r.scaled, r.wantScaled);
  assert.equal(r.once, r.last);
  assert.equal(r.running, false);
  assert.equal(r.set, r.wantSet);
  const p = await page.evaluate(() => window.T.play());
  t.diagnostic(`real time: ${p.frames} distinct frames shown in ${p.elapsed.toFixed(2)} s of clock, time ${p.time.toFixed(3)} s`);
  assert.ok(p.frames >= 3, 'frames change as it plays');
  // the mixer's time is the clock's (no wrap within the clip's duration)
  assert.ok(p.elapsed < p.duration, 'within the first loop');
  assert.ok(Math.abs(p.time - p.elapsed) < 1e-6, 'time advances with the clock');
  noErrors();
});

test('examples/web/three.html plays the file through dmc-decoder/three', { skip, timeout: TIMEOUT }, async () => {
  const p = await browser.newPage({ viewport: { width: 640, height: 480 } });
  const plog = [];
  p.on('console', (m) => plog.push(m.text()));
  p.on('pageerror', (e) => plog.push('pageerror ' + e.message));
  await p.goto(server.url + 'three.html?src=/t/data/' + anim.name + '.dmc', { timeout: 20000 });
  await p.waitForFunction(() => window.dmcThree && (window.dmcThree.error || (window.dmcThree.complete && window.dmcThree.framesDrawn > 2)),
                          null, { timeout: 60000 });
  assert.equal(await p.evaluate(() => window.dmcThree.error), null);
  assert.ok(!plog.some((l) => /pageerror|THREE\.WebGLProgram|ERROR/.test(l)), plog.join(' | '));
  assert.equal(await p.evaluate(() => !!window.dmcThree.mesh && window.dmcThree.mesh.isDMCMesh), true);
  const f0 = await p.evaluate(() => window.dmcThree.frame);
  await p.waitForFunction((f) => window.dmcThree.frame !== f, f0, { timeout: 10000 });
  await p.screenshot({ path: join(ARTEFACTS, 'three-example.png') });
  await p.close();
});

test('a FAMC file: the GPU positions are the decoder\'s bit for bit, the normals computeVertexNormals\'', { skip, timeout: TIMEOUT }, async (t) => {
  await page.evaluate(() => window.T.reset());
  const file = '/u/' + famc.split('/').at(-1);
  const onLoad = await page.evaluate((url) => window.T.load(url), file);
  assert.ok(onLoad && onLoad.framesDecoded > 0, 'onLoad: ' + await page.evaluate(() => window.T.error));
  assert.equal(await page.evaluate(() => window.T.error), null);
  const info = await page.evaluate((url) => window.T.reference(url), file);
  let nrm = 0;
  const frames = [0, info.frameCount >> 1, info.frameCount - 1];
  for (const f of frames) {
    const p = await page.evaluate((f) => window.T.read(f, 0), f);
    const pi = await page.evaluate((f) => window.T.read(f, 0, true), f);
    const n = await page.evaluate((f) => window.T.read(f, 1), f);
    assert.equal(p.frame, f);
    assert.equal(p.max, 0, `frame ${f}: the GPU's positions differ by ${p.max}`);
    assert.equal(pi.max, 0, `frame ${f} (indexed): the GPU's positions differ by ${pi.max}`);
    nrm = Math.max(nrm, n.max);
  }
  for (const f of frames) assert.deepEqual(await page.evaluate((f) => window.T.exact(f), f), { released: true, diff: 0 },
                                           'mesh.positionsAt of a released FAMC segment has the decoder\'s bits');
  noErrors();
  t.diagnostic(`${famc.split('/').at(-1)}: ${info.vertexCount} vertices, ${info.frameCount} frames, frames ${frames.join(', ')}: ` +
               `positions identical, unit normals within ${nrm.toExponential(2)}`);
  assert.ok(nrm <= 1e-6, `normals differ by ${nrm}`); // measured 2.7e-7
  const shot = await page.evaluate(() => { window.T.aim(0); return window.T.compare(0); });
  writeFileSync(join(ARTEFACTS, 'three-famc.png'), Buffer.from(shot.shots.gpu.split(',')[1], 'base64'));
  assert.ok(shot.lit > 0.01, 'the mesh is drawn');
});
