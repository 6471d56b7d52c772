// dmc-decoder/three's GLTFLoader plugin (DMCGLTFPlugin, registerDMC) in
// Debian's headless Chromium against the pinned three.js of build/node:
//   - `dmcenc Fox.glb --clip Survey -o fox.dmc.glb` (and AnimatedMorphCube,
//     a morph-target clip): the stream in the file is byte for byte the plain
//     `--gltf-order` encode, whose `dmcdec` .pc2 is the reference;
//   - three's GLTFLoader with the plugin, on the GPU (the default) and with
//     the option `cpu`: a clip named after the stream in gltf.animations, a
//     DMCStream in gltf.scene; at frame times stream.positionsAt is the .pc2
//     frame bit for bit, between frames the linear blend, before startTime
//     frame 0, after endTime the last frame; what is drawn (the GPU's
//     positions read back through a float render target, the CPU path's
//     attribute) is the same bits at frame times, the blend within float
//     rounding between;
//     the drawn mesh has an identity world matrix, no skin, no morph
//     targets, unit normals, the glTF's material (the GPU path: a patched
//     clone with the same textures), and the glTF's mesh is hidden while the
//     stream plays;
//   - a mirrored node (the cube with its x scale negated): the triangles are
//     turned, so they face outward with the identity matrix, as the plain cube's;
//   - an AnimationMixer on gltf.scene plays the clip; stopping the action
//     gives the glTF's own mesh back;
//   - without the plugin, the same file loads as the static scene, with the
//     same materials and textures (and the plugin's as many);
//   - screenshots (Fox, the cubes, CesiumMan; build/browser/gltf-*.png): the
//     GPU path draws what the CPU path draws, within a few pixels of 1/255,
//     also with shadows (the stream meshes' patched depth materials);
//   - the per-frame cost of both paths (mixer.update, and with the render).
import assert from 'node:assert/strict';
import { after, before, test } from 'node:test';
import { execFileSync } from 'node:child_process';
import { copyFileSync, existsSync, mkdirSync, readFileSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { ARTEFACTS, NODE_MODULES, OUT, SHARED, launch, missing, pixelDiff } from './helpers.mjs';
import { startServer } from '../../examples/web/server.mjs';

const GLTF = join(SHARED, 'gltf');
const skip = missing() || (!existsSync(join(NODE_MODULES, 'three', 'examples', 'jsm', 'loaders', 'GLTFLoader.js')) && 'three is not in build/node (make web-npm)') ||
  (!existsSync(join(ARTEFACTS, '..', '..', 'js', 'dist', 'three.mjs')) && 'js/dist/three.mjs is not built (make js)') ||
  (!existsSync(join(GLTF, 'Fox.glb')) && GLTF + '/Fox.glb is missing') || false;
const DIR = join(ARTEFACTS, 'gltf_plugin');
const TIMEOUT = 120000;
let browser = null, server = null, page = null;
const log = [];
const cases = {};
const extra = {}; // only for the screenshots and the cost

const PAGE = `<!doctype html>
<html><head><meta charset="utf-8"><link rel="icon" href="data:,">
<script type="importmap">{ "imports": {
  "three": "/vendor/three/build/three.module.js",
  "three/addons/": "/vendor/three/examples/jsm/",
  "dmc-decoder": "/dist/index.mjs",
  "dmc-decoder/three": "/dist/three.mjs"
} }</script>
<script type="module">
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { DMCGLTFPlugin, registerDMC, dmcFrameAt } from 'dmc-decoder/three';
import { createDecoder } from 'dmc-decoder';
const T = window.T = {};
const loaded = {}, draws = {}; // by url + how: the glTF, a draw of its scene
const decoder = createDecoder();

function census(gltf) {
  const materials = new Set(), textures = new Set(), meshes = [];
  gltf.scene.traverse((o) => {
    if (!o.isMesh) return;
    meshes.push(o.name);
    for (const m of [o.material].flat()) {
      materials.add(m);
      for (const v of Object.values(m)) if (v && v.isTexture) textures.add(v);
    }
  });
  return { materials: materials.size, textures: textures.size, meshes: meshes.length,
           animations: gltf.animations.map((c) => c.name), streams: (gltf.userData.dmcStreams || []).length };
}

// loads url with the plugin (how: 'register' through loader.register, 'helper' registerDMC,
// 'cpu' registerDMC with cpu: true) or without ('none')
T.load = async (url, how) => {
  const loader = new GLTFLoader();
  if (how === 'register') loader.register((parser) => new DMCGLTFPlugin(parser, { decoder }));
  else if (how === 'helper') registerDMC(loader, { decoder });
  else if (how === 'cpu') registerDMC(loader, { decoder, cpu: true });
  const gltf = await loader.loadAsync(url);
  loaded[url + how] = gltf;
  const c = census(gltf);
  // the static scene draws (textures uploaded) without errors
  const renderer = T.renderer || (T.renderer = new THREE.WebGLRenderer({ antialias: false }));
  renderer.setSize(64, 64);
  const scene = new THREE.Scene();
  scene.add(new THREE.HemisphereLight(0xffffff, 0x404040, 2));
  scene.add(gltf.scene);
  const box = new THREE.Box3().setFromObject(gltf.scene), size = box.getSize(new THREE.Vector3()).length();
  const camera = new THREE.PerspectiveCamera(40, 1, size / 100, size * 10);
  camera.position.copy(box.getCenter(new THREE.Vector3())).add(new THREE.Vector3(0, 0, size));
  draws[url + how] = () => renderer.render(scene, camera);
  draws[url + how]();
  return c;
};

// what target k's stream mesh draws, read back from the GPU (mode 0 positions,
// 1 normals): one point per vertex into a float render target, through a
// ShaderMaterial the stream patched and the stream mesh's dmcSource attribute
const readers = new Map();
T.read = (s, k, mode) => {
  const target = s.targets[k], n = target.vertexCount, RW = 256, RH = Math.ceil(n / RW);
  let r = readers.get(s);
  if (!r) {
    const mat = s.patchMaterial(new THREE.ShaderMaterial({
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
    }));
    const g = new THREE.BufferGeometry(), src = target.streamMesh.geometry;
    g.setAttribute('position', src.getAttribute('position'));
    g.setAttribute('dmcSource', src.getAttribute('dmcSource'));
    const points = new THREE.Points(g, mat);
    points.frustumCulled = false;
    const scene = new THREE.Scene();
    scene.add(points);
    const rt = new THREE.WebGLRenderTarget(RW, RH, { type: THREE.FloatType, minFilter: THREE.NearestFilter,
      magFilter: THREE.NearestFilter, depthBuffer: false });
    readers.set(s, r = { mat, scene, rt });
  }
  const renderer = T.renderer;
  r.mat.uniforms.uMode.value = mode;
  renderer.setRenderTarget(r.rt);
  renderer.setClearColor(0x000000, 0);
  renderer.clear();
  renderer.render(r.scene, new THREE.Camera());
  const out = new Float32Array(RW * RH * 4);
  renderer.readRenderTargetPixels(r.rt, 0, 0, RW, RH, out);
  renderer.setRenderTarget(null);
  return Array.from({ length: n * 3 }, (_, i) => out[(i / 3 | 0) * 4 + i % 3]);
};

// the stream of a load: its fields, target k's positions at glTF time t
// (positionsAt, the CPU's; the GPU's read back, or the CPU path's attribute)
T.at = (key, t, k = 0) => {
  const gltf = loaded[key], s = gltf.userData.dmcStreams[0];
  s.time = t;
  gltf.scene.updateMatrixWorld(true);
  draws[key]();
  const target = s.targets[k], m = target.streamMesh, o = target.object;
  const all = s.positionsAt(t), cpu = Array.from(all.subarray(target.firstVertex * 3, (target.firstVertex + target.vertexCount) * 3));
  const drawn = s.cpu ? Array.from(m.geometry.getAttribute('position').array) : T.read(s, k, 0);
  const normals = s.cpu ? Array.from(m.geometry.getAttribute('normal').array) : T.read(s, k, 1);
  const mats = [m.material].flat(), sources = [o.material].flat();
  return {
    frame: s.frame, weight: s.weight, playing: s.playing, want: dmcFrameAt(s.stream, t), cpuPath: s.cpu, mode: s.animation.mode, segments: s.animation.segmentCount,
    stream: s.stream, clip: s.clip.name, clipDuration: s.clip.duration,
    positions: cpu, drawn,
    normalsUnit: Array.from({ length: target.vertexCount }, (_, v) => Math.hypot(...normals.slice(3 * v, 3 * v + 3))).every((l) => Math.abs(l - 1) < 1e-5),
    identity: m.matrixWorld.equals(new THREE.Matrix4()) && s.matrixWorld.equals(new THREE.Matrix4()),
    plain: m.isMesh && !m.isSkinnedMesh && Object.keys(m.geometry.morphAttributes).length === 0 && !m.morphTargetInfluences,
    inScene: m.parent === s && s.parent === gltf.scene,
    sourceHidden: o.layers.mask === 0,
    sourceSkinned: !!o.isSkinnedMesh,
    sourceMorphs: Object.keys(o.geometry.morphAttributes).length,
    // the CPU path draws with the glTF's material; the GPU path with a patched clone of it (same textures)
    sameMaterial: s.cpu ? mats[0] === sources[0]
      : mats.every((x, i) => x !== sources[i] && x.type === sources[i].type && x.map === sources[i].map && x.color.equals(sources[i].color)),
  };
};

// the stream mesh's triangles at glTF time t: how many face away from the mesh's
// centre (counter-clockwise in world space, three's front face with an identity
// matrix), how many corners' vertex normals (the drawn ones) agree with their face's
T.facing = (key, t) => {
  const gltf = loaded[key], s = gltf.userData.dmcStreams[0];
  s.time = t;
  const k = s.targets[0], g = k.streamMesh.geometry;
  const p = new THREE.BufferAttribute(s.positionsAt(t).slice(k.firstVertex * 3, (k.firstVertex + k.vertexCount) * 3), 3);
  const n = s.cpu ? g.getAttribute('normal') : new THREE.BufferAttribute(new Float32Array(T.read(s, 0, 1)), 3);
  const index = g.index.array, source = k.object.geometry.index.array;
  const c = new THREE.Box3().setFromBufferAttribute(p).getCenter(new THREE.Vector3());
  const a = new THREE.Vector3(), b = new THREE.Vector3(), d = new THREE.Vector3(), f = new THREE.Vector3(), m = new THREE.Vector3(), v = new THREE.Vector3();
  let outward = 0, agree = 0, turned = 0;
  for (let i = 0; i < index.length; i += 3) {
    a.fromBufferAttribute(p, index[i]); b.fromBufferAttribute(p, index[i + 1]); d.fromBufferAttribute(p, index[i + 2]);
    f.subVectors(b, a).cross(m.subVectors(d, a));
    m.copy(a).add(b).add(d).divideScalar(3).sub(c);
    if (f.dot(m) > 0) outward++;
    for (let j = 0; j < 3; j++) if (v.fromBufferAttribute(n, index[i + j]).dot(f) > 0) agree++;
    if (index[i] === source[i] && index[i + 1] === source[i + 2] && index[i + 2] === source[i + 1]) turned++;
  }
  return { triangles: index.length / 3, outward, agree, turned, mirrored: k.mirrored, cpuPath: s.cpu };
};

// Screenshots: the glTF scenes of loads "keys" at glTF time t in one lit
// scene (480x360, no antialiasing), each alone; pixel differences of each
// against the first
const W = 480, H = 360;
let big = null;
function bigRenderer() {
  if (!big) {
    const canvas = document.createElement('canvas');
    const renderer = new THREE.WebGLRenderer({ canvas, antialias: false, preserveDrawingBuffer: true });
    renderer.setPixelRatio(1);
    renderer.setSize(W, H);
    const scene = new THREE.Scene();
    scene.background = new THREE.Color(0x1c1f24);
    scene.add(new THREE.HemisphereLight(0xddeeff, 0x302520, 1.2));
    const sun = new THREE.DirectionalLight(0xffffff, 2.5);
    sun.position.set(1, 2, 1.5);
    scene.add(sun);
    const ground = new THREE.Mesh(new THREE.PlaneGeometry(1, 1).rotateX(-Math.PI / 2), new THREE.MeshStandardMaterial({ color: 0x808080 }));
    ground.receiveShadow = true;
    ground.visible = false;
    scene.add(ground, sun.target);
    big = { renderer, scene, sun, ground, camera: new THREE.PerspectiveCamera(40, W / H, 0.01, 100) };
  }
  return big;
}

// shadow: the sun casts shadows of every mesh of the glTFs onto a ground
// under the stream's box (the stream meshes' depth materials at work)
function shadows(on, box) {
  const { renderer, sun, ground } = big;
  renderer.shadowMap.enabled = sun.castShadow = ground.visible = on;
  sun.position.set(1, 2, 1.5);
  sun.target.position.set(0, 0, 0);
  if (!on) return;
  const size = box.getSize(new THREE.Vector3()).length(), c = box.getCenter(new THREE.Vector3());
  sun.position.multiplyScalar(size).add(c);
  sun.target.position.copy(c);
  const sc = sun.shadow.camera;
  sc.left = sc.bottom = -size; sc.right = sc.top = size; sc.near = size / 100; sc.far = size * 6;
  sc.updateProjectionMatrix();
  sun.shadow.mapSize.set(1024, 1024);
  ground.position.set(c.x, box.min.y, c.z);
  ground.scale.setScalar(size * 4);
}

T.shots = (keys, t, shadowed = false) => {
  const { renderer, scene, camera } = bigRenderer(), gl = renderer.getContext(), images = [], shots = [];
  let box = null;
  for (const [i, key] of keys.entries()) {
    const gltf = loaded[key], s = gltf.userData.dmcStreams[0], home = gltf.scene.parent;
    const shadow = Array.isArray(shadowed) ? shadowed[i] : shadowed;
    s.time = t;
    if (images.length === 0) { // aim at the stream's vertices at t
      const p = new THREE.BufferAttribute(s.positionsAt(t), 3);
      box = new THREE.Box3().setFromBufferAttribute(p);
      const size = box.getSize(new THREE.Vector3()).length(), c = box.getCenter(new THREE.Vector3());
      camera.position.copy(c).add(new THREE.Vector3(0.5, 0.2, 1).normalize().multiplyScalar(size * 1.1));
      camera.lookAt(c);
      camera.near = size / 100; camera.far = size * 10;
      camera.updateProjectionMatrix();
    }
    shadows(shadow, box);
    gltf.scene.traverse((o) => { if (o.isMesh) o.castShadow = shadow; });
    scene.add(gltf.scene);
    renderer.render(scene, camera);
    const d = new Uint8Array(W * H * 4);
    gl.readPixels(0, 0, W, H, gl.RGBA, gl.UNSIGNED_BYTE, d);
    images.push(d);
    shots.push(renderer.domElement.toDataURL());
    if (home) home.add(gltf.scene); else scene.remove(gltf.scene);
  }
  shadows(false);
  return { diffs: images.slice(1).map((a) => pixelDiff(a, images[0])), shots };
};
${pixelDiff}

// ms per frame of an AnimationMixer playing the stream's clip: mixer.update
// (the main thread's work) and update + render + a 1-pixel readPixels (which
// waits for the draw), 480x360, over n frames of 1/30 s: the mean of
// update, the median of the frame (the machine is shared)
T.cost = (key, n, flat = false) => {
  const { renderer, scene, camera } = bigRenderer(), gl = renderer.getContext(), px = new Uint8Array(4);
  const gltf = loaded[key], s = gltf.userData.dmcStreams[0], home = gltf.scene.parent;
  const materials = s.targets.map((k) => k.object.material).flat(), was = materials.map((m) => m.flatShading);
  for (const m of materials) { m.flatShading = flat || m.flatShading; m.needsUpdate = true; }
  s.stop();
  scene.add(gltf.scene);
  const mixer = new THREE.AnimationMixer(gltf.scene);
  mixer.clipAction(s.clip).play();
  mixer.update(s.startTime + 0.01);
  renderer.render(scene, camera);
  gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, px);
  const update = [], total = [], median = (x) => x.sort((a, b) => a - b)[x.length >> 1];
  for (let i = 0; i < n; i++) {
    const t0 = performance.now();
    mixer.update(1 / 30 + 0.001);
    const t1 = performance.now();
    renderer.render(scene, camera);
    gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, px);
    update.push(t1 - t0);
    total.push(performance.now() - t0);
  }
  mixer.stopAllAction();
  mixer.uncacheRoot(gltf.scene);
  if (home) home.add(gltf.scene);
  materials.forEach((m, i) => { m.flatShading = was[i]; m.needsUpdate = true; });
  // (performance.now() has a 0.1 ms grain here: the mean of update is finer than its median)
  return { update: update.reduce((a, b) => a + b) / n, total: median(total), vertices: s.stream.vertexCount, cpuPath: s.cpu };
};

// an AnimationMixer on gltf.scene: the stream's clip at time t, then stopped
T.mixer = (key, t) => {
  const gltf = loaded[key], s = gltf.userData.dmcStreams[0];
  s.stop();
  const mixer = new THREE.AnimationMixer(gltf.scene);
  const clip = THREE.AnimationClip.findByName(gltf.animations, s.stream.name);
  const action = mixer.clipAction(clip).play();
  mixer.update(0);
  mixer.setTime(t);
  const r = { same: clip === s.clip, time: s.time, frame: s.frame, weight: s.weight, want: dmcFrameAt(s.stream, t),
              hidden: s.targets[0].object.layers.mask === 0, drawn: s.targets[0].streamMesh.parent === s };
  action.stop();
  mixer.update(0);
  r.afterStop = { playing: s.playing, time: s.time, frame: s.frame, shown: s.targets[0].object.layers.mask !== 0,
                  drawn: s.targets[0].streamMesh.parent === s };
  mixer.uncacheRoot(gltf.scene);
  draws[key]();
  return r;
};
// a change to the glTF's material while the stream plays reaches what is drawn
T.follow = (key) => {
  const gltf = loaded[key], s = gltf.userData.dmcStreams[0], k = s.targets[0];
  s.time = s.startTime;
  const source = k.object.material, before = source.color.clone();
  source.color.setRGB(1, 0, 0);
  draws[key]();
  const r = { drawn: k.streamMesh.material.color.getHexString(), clone: k.streamMesh.material !== source, cpuPath: s.cpu };
  source.color.copy(before);
  draws[key]();
  r.back = k.streamMesh.material.color.equals(before);
  s.stop();
  return r;
};
T.ready = true;
</script></head><body style="margin:0"></body></html>`;

function pc2(path) {
  const b = readFileSync(path), V = b.readInt32LE(16), F = b.readInt32LE(28);
  const data = new Float32Array(b.buffer.slice(b.byteOffset + 32, b.byteOffset + 32 + V * F * 12));
  return { V, F, frame: (f) => data.subarray(f * V * 3, (f + 1) * V * 3) };
}

// the JSON and a buffer view's bytes of a GLB
function glb(path) {
  const b = readFileSync(path), n = b.readUInt32LE(12);
  const json = JSON.parse(b.subarray(20, 20 + n).toString('utf8'));
  const bin = b.subarray(20 + n + 8);
  return { json, view: (i) => { const v = json.bufferViews[i]; return bin.subarray(v.byteOffset || 0, (v.byteOffset || 0) + v.byteLength); } };
}

function prepare(name, src, clip, args = []) {
  const bin = join(OUT, 'bin'), base = join(DIR, name), clipArgs = [...(clip ? ['--clip', clip] : []), ...args];
  execFileSync(join(bin, 'dmcenc'), [src, ...clipArgs, '-o', base + '.dmc.glb', '-q']);
  execFileSync(join(bin, 'dmcenc'), [src, ...clipArgs, '--gltf-order', '-o', base + '.dmc', '-q']);
  execFileSync(join(bin, 'dmcdec'), [base + '.dmc', '-o', base + '.pc2', '-q']);
  const g = glb(base + '.dmc.glb'), s = g.json.extensions.DMC_vertex_animation.streams[0];
  return { name, url: '/g/' + name + '.dmc.glb', stream: s, inFile: g.view(s.bufferView), plain: readFileSync(base + '.dmc'),
           ref: pc2(base + '.pc2'), famc: args.includes('famc') };
}

before(async () => {
  if (skip) return;
  mkdirSync(DIR, { recursive: true });
  cases.fox = prepare('fox', join(GLTF, 'Fox.glb'), 'Survey');
  // FAMC (mode 2): positions, no PCA; the GPU path uploads each shown frame (two for a blend) into a texture
  cases.famc = prepare('famc', join(GLTF, 'Fox.glb'), 'Survey', ['--mode', 'famc']);
  // two segments, frames 0-52 and 53-103: the blend at frame 52 (times()) reads both
  cases.segments = prepare('segments', join(GLTF, 'Fox.glb'), 'Survey', ['--segment', '53']);
  if (existsSync(join(GLTF, 'AnimatedMorphCube.gltf'))) {
    cases.cube = prepare('cube', join(GLTF, 'AnimatedMorphCube.gltf'), null);
    // the cube mirrored (scale x negated): a target with "mirrored": true
    const j = JSON.parse(readFileSync(join(GLTF, 'AnimatedMorphCube.gltf'), 'utf8'));
    j.nodes[0].scale = [-(j.nodes[0].scale || [1])[0], ...(j.nodes[0].scale || [1, 1, 1]).slice(1)];
    for (const b of j.buffers) copyFileSync(join(GLTF, b.uri), join(DIR, b.uri));
    writeFileSync(join(DIR, 'mirrored-cube.gltf'), JSON.stringify(j));
    cases.mirrored = prepare('mirrored', join(DIR, 'mirrored-cube.gltf'), null);
  }
  if (existsSync(join(GLTF, 'CesiumMan.glb'))) extra.cesium = prepare('cesium', join(GLTF, 'CesiumMan.glb'), null);
  writeFileSync(join(DIR, 'gltf-plugin-test.html'), PAGE);
  server = await startServer({ mounts: [['/g/', DIR]] });
  browser = await launch();
  page = await browser.newPage({ viewport: { width: 64, height: 64 } });
  page.on('console', (m) => log.push(m.text()));
  page.on('pageerror', (e) => log.push('pageerror ' + e.message));
  await page.goto(server.url + 'g/gltf-plugin-test.html', { timeout: 20000 });
  await page.waitForFunction(() => window.T && window.T.ready, null, { timeout: 20000 });
});

after(async () => {
  if (browser) await browser.close();
  if (server) await server.close();
});

const noErrors = () => assert.ok(!log.some((l) => /pageerror|THREE\.WebGLProgram|ERROR|error|DMCGLTFPlugin/.test(l)), log.join(' | '));

// glTF times: the frames' own, between frames, the last (short) interval, outside the clip
function times(s) {
  const N = s.frameCount, at = (i) => (i >= N - 1 ? s.endTime : s.startTime + i / s.fps);
  return [
    ...[0, 1, N >> 1, N - 2, N - 1].map((i) => ({ t: at(i), frame: i, weight: 0 })),
    ...[[0, 0.25], [N >> 1, 0.5], [N - 3, 0.9]].map(([i, w]) => ({ t: at(i) + w * (at(i + 1) - at(i)), frame: i, weight: w })),
    { t: at(N - 2) + 0.5 * (at(N - 1) - at(N - 2)), frame: N - 2, weight: 0.5 },
    { t: s.startTime - 1, frame: 0, weight: 0 },
    { t: s.endTime + 1, frame: N - 1, weight: 0 },
  ];
}

// the largest coordinate difference of x from want, and want's bounding box diagonal
function spread(x, want) {
  const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
  let worst = 0;
  for (let i = 0; i < want.length; i++) {
    worst = Math.max(worst, Math.abs(x[i] - want[i]));
    lo[i % 3] = Math.min(lo[i % 3], want[i]); hi[i % 3] = Math.max(hi[i % 3], want[i]);
  }
  return { worst, diag: Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]) };
}

// The GPU's blend between two frames, (1 - w) p_i + w p_i+1 in float32,
// against the same in double precision: measured 4.6e-8 of the diagonal on
// Fox (PCA and FAMC), 1.7e-8 on the cubes (SwiftShader)
const GPU_BOUND = 1e-7;

function check(t, c, how) {
  return async () => {
    const s = c.stream, key = c.url + how;
    let exact = 0, worst = 0, gpu = 0, diag = 0, cpuPath = false;
    for (const x of times(s)) {
      const r = await page.evaluate(([key, t]) => window.T.at(key, t), [key, x.t]);
      cpuPath = r.cpuPath;
      assert.equal(r.mode === 2, !!c.famc, `mode ${r.mode}`);
      assert.equal(r.segments, c.name === 'segments' ? 2 : 1);
      assert.equal(r.clip, s.name);
      assert.ok(Math.abs(r.clipDuration - s.endTime) < 1e-9, 'the clip ends at endTime');
      assert.equal(r.frame, x.frame, `t = ${x.t}: frame`);
      assert.ok(Math.abs(r.weight - x.weight) < 1e-9, `t = ${x.t}: weight ${r.weight}, want ${x.weight}`);
      assert.deepEqual({ f: r.want.frame, w: r.want.weight }, { f: r.frame, w: r.weight }, 'dmcFrameAt is what is shown');
      assert.ok(r.playing && r.identity && r.plain && r.inScene && r.sourceHidden && r.sameMaterial && r.normalsUnit,
                JSON.stringify({ ...r, positions: undefined, drawn: undefined }));
      const tg = s.targets[0], a = c.ref.frame(x.frame).subarray(tg.firstVertex * 3, (tg.firstVertex + tg.vertexCount) * 3);
      assert.equal(r.positions.length, tg.vertexCount * 3);
      assert.equal(r.drawn.length, tg.vertexCount * 3);
      let want = a;
      if (x.weight === 0) {
        let diff = 0;
        for (let i = 0; i < a.length; i++) if (r.positions[i] !== a[i]) diff++;
        assert.equal(diff, 0, `t = ${x.t} (frame ${x.frame}): ${diff} coordinates of positionsAt differ from dmcdec's`);
        exact++;
      } else {
        const b = c.ref.frame(x.frame + 1).subarray(tg.firstVertex * 3, (tg.firstVertex + tg.vertexCount) * 3);
        want = a.map((v, i) => (1 - r.weight) * v + r.weight * b[i]);
        let moved = 0;
        for (let i = 0; i < a.length; i++) if (a[i] !== b[i]) moved++;
        assert.ok(moved > 0, 'the two frames differ');
        const e = spread(r.positions, want);
        worst = Math.max(worst, e.worst);
        assert.ok(e.worst <= 1e-6 * e.diag, `t = ${x.t}: ${e.worst} from the blend of frames ${x.frame} and ${x.frame + 1}`);
      }
      // what is drawn: the CPU path's attribute is positionsAt's; the GPU's within float rounding of it
      const d = spread(r.drawn, want);
      diag = d.diag;
      // at a frame's time, what is drawn is dmcdec's frame bit for bit: the CPU path's attribute; FAMC's
      // texture; the shader's PCA sum, done in the decoder's order without FMAs on SwiftShader
      if (r.cpuPath || x.weight === 0) {
        let diff = 0;
        for (let i = 0; i < a.length; i++) if (r.drawn[i] !== r.positions[i]) diff++;
        assert.equal(diff, 0, `t = ${x.t} (${r.cpuPath ? 'CPU' : 'GPU'} path): ${diff} coordinates drawn differ from positionsAt's`);
      }
      gpu = Math.max(gpu, d.worst / d.diag);
      assert.ok(d.worst <= GPU_BOUND * d.diag, `t = ${x.t}: the drawn positions are ${d.worst} (${d.worst / d.diag} of the diagonal) from dmcdec's`);
    }
    const r0 = await page.evaluate(([key, t]) => window.T.at(key, t), [key, s.startTime]);
    t.diagnostic(`${c.name} (${how}, ${cpuPath ? 'CPU' : 'GPU'} path): ${s.vertexCount} vertices, ${s.frameCount} frames at ${s.fps} fps, ${s.startTime}..${s.endTime} s; ` +
                 `positionsAt and the drawn positions bit-identical to dmcdec at ${exact} times, blends within ${worst.toExponential(2)}; drawn blends within ` +
                 `${gpu.toExponential(2)} of the diagonal (${diag.toFixed(3)}); source ${r0.sourceSkinned ? 'skinned' : 'not skinned'}, ${r0.sourceMorphs} morph attributes`);
    noErrors();
  };
}

test('the stream in the .dmc.glb is the plain --gltf-order encode', { skip }, () => {
  for (const c of Object.values(cases)) {
    assert.ok(Buffer.compare(c.inFile, c.plain) === 0, c.name + ': buffer view bytes differ from the plain encode');
    assert.equal(c.ref.V, c.stream.vertexCount);
    assert.equal(c.ref.F, c.stream.frameCount);
  }
});

test('without the plugin: the static scene; with it: the same materials and textures, plus the stream\'s clip', { skip, timeout: TIMEOUT }, async (t) => {
  for (const c of Object.values(cases)) {
    const plain = await page.evaluate((url) => window.T.load(url, 'none'), c.url);
    const withIt = await page.evaluate((url) => window.T.load(url, 'register'), c.url);
    const helper = await page.evaluate((url) => window.T.load(url, 'helper'), c.url);
    const cpu = await page.evaluate((url) => window.T.load(url, 'cpu'), c.url);
    t.diagnostic(`${c.name}: without ${JSON.stringify(plain)}; with ${JSON.stringify(withIt)}`);
    assert.equal(plain.streams, 0);
    assert.ok(!plain.animations.includes(c.stream.name), 'no clip of the stream without the plugin');
    assert.ok(plain.meshes > 0);
    for (const r of [withIt, helper, cpu]) {
      assert.equal(r.materials, plain.materials);
      assert.equal(r.textures, plain.textures);
      assert.equal(r.meshes, plain.meshes, 'no mesh is added until a stream plays');
      assert.equal(r.streams, 1);
      assert.deepEqual(r.animations, Number.isInteger(c.stream.animation) ? plain.animations : [...plain.animations, c.stream.name]);
    }
  }
  if (cases.fox) assert.ok((await page.evaluate((url) => window.T.load(url, 'none'), cases.fox.url)).textures >= 1, 'Fox has its texture');
  noErrors();
});

test('Fox Survey: the drawn positions are dmcdec\'s at frame times, the blend between (GPU and CPU paths)', { skip, timeout: TIMEOUT }, async (t) => {
  await check(t, cases.fox, 'register')();
  await check(t, cases.fox, 'cpu')();
});

test('Fox Survey coded with FAMC: the same, the GPU\'s positions bit for bit at frame times', { skip, timeout: TIMEOUT }, async (t) => {
  await page.evaluate((url) => Promise.all([window.T.load(url, 'register'), window.T.load(url, 'cpu')]), cases.famc.url);
  await check(t, cases.famc, 'register')();
  await check(t, cases.famc, 'cpu')();
});

test('Fox Survey in two segments: the same, a blend across the segments\' boundary', { skip, timeout: TIMEOUT }, async (t) => {
  await page.evaluate((url) => Promise.all([window.T.load(url, 'register'), window.T.load(url, 'cpu')]), cases.segments.url);
  await check(t, cases.segments, 'register')();
  await check(t, cases.segments, 'cpu')();
});

test('AnimatedMorphCube: the same for a morph-target clip', { skip: skip || (!existsSync(join(GLTF, 'AnimatedMorphCube.gltf')) && 'no AnimatedMorphCube'), timeout: TIMEOUT }, async (t) => {
  await check(t, cases.cube, 'helper')();
  await check(t, cases.cube, 'cpu')();
});

test('a mirrored node: the positions are dmcdec\'s, the triangles turned to face outward as in the unmirrored cube', { skip: skip || (!existsSync(join(GLTF, 'AnimatedMorphCube.gltf')) && 'no AnimatedMorphCube'), timeout: TIMEOUT }, async (t) => {
  const m = cases.mirrored;
  assert.equal(m.stream.targets[0].mirrored, true, 'dmcenc marks the target mirrored');
  assert.equal(cases.cube.stream.targets[0].mirrored || false, false);
  await page.evaluate((url) => window.T.load(url, 'register'), m.url);
  await page.evaluate((url) => window.T.load(url, 'cpu'), m.url);
  await check(t, m, 'register')();
  await check(t, m, 'cpu')();
  for (const [c, turned, how] of [[m, true, 'register'], [m, true, 'cpu'], [cases.cube, false, 'helper'], [cases.cube, false, 'cpu']]) {
    const key = c.url + how;
    for (const time of [0, c.stream.endTime / 2, c.stream.endTime]) {
      const r = await page.evaluate(([key, t]) => window.T.facing(key, t), [key, time]);
      t.diagnostic(`${c.name} at ${time.toFixed(3)} s: ${JSON.stringify(r)}`);
      assert.equal(r.outward, r.triangles, 'every triangle is counter-clockwise seen from outside');
      // (the normals are the welded vertices': a corner of the deformed cube can lean past one of its faces)
      assert.ok(r.agree >= 0.9 * 3 * r.triangles, 'the vertex normals are on the front side');
      assert.equal(r.turned, turned ? r.triangles : 0);
    }
  }
  noErrors();
});

test('an AnimationMixer on gltf.scene plays the clip; stopping it gives the glTF\'s mesh back', { skip, timeout: TIMEOUT }, async (t) => {
  const c = cases.fox, s = c.stream, tt = s.startTime + 40.5 / s.fps;
  const r = await page.evaluate(([key, t]) => window.T.mixer(key, t), [c.url + 'register', tt]);
  t.diagnostic(JSON.stringify(r));
  assert.equal(r.same, true);
  assert.ok(Math.abs(r.time - tt) < 1e-9);
  assert.equal(r.frame, 40);
  assert.ok(Math.abs(r.weight - 0.5) < 1e-6);
  assert.deepEqual([r.hidden, r.drawn], [true, true]);
  assert.deepEqual(r.afterStop, { playing: false, time: NaN, frame: -1, shown: true, drawn: false }); // the mixer restored NaN
  for (const how of ['register', 'cpu'])
    assert.deepEqual(await page.evaluate((k) => window.T.follow(k), c.url + how), { drawn: 'ff0000', clone: how === 'register', cpuPath: how === 'cpu', back: true },
                     'the stream mesh draws the glTF material\'s colour');
  noErrors();
});

// The GPU path's screenshot against the CPU path's (the same glTF material,
// textures and lights; the same positions at frame times, within 5e-8 of the
// diagonal between; normals the same area-weighted welded ones, in float32
// on the GPU), SwiftShader, 480x360, measured on this machine (the same
// from run to run): Fox (flat-shaded: its glTF has no NORMAL) identical in
// PCA and in FAMC; the cubes and CesiumMan (smooth normals) at most 1/255,
// in at most 0.0017 % of the pixels, mean at most 0.00002/255.
const SHOT_BOUNDS = {
  fox: { max: 1, over2: 0, mean: 0.0001 },
  famc: { max: 1, over2: 0, mean: 0.0001 },
  segments: { max: 1, over2: 0, mean: 0.0001 },
  cube: { max: 2, over2: 0, mean: 0.0001 },
  mirrored: { max: 2, over2: 0, mean: 0.0001 },
  cesium: { max: 2, over2: 0, mean: 0.0001 },
};

// GPU path against CPU path with a shadow-casting sun and a ground, measured
// on this machine: at most 1/255 in 0.0006 % (CesiumMan) and 0.0017 % (the
// mirrored cube) of the pixels, mean at most 0.00002/255; with the stream
// meshes' depth material left unpatched (the shadow of the placeholder
// attributes) it was 53/255, 3 % of the pixels on CesiumMan
const SHADOW_BOUNDS = { cesium: { max: 2, over2: 0, mean: 0.0001 }, mirrored: { max: 2, over2: 0, mean: 0.0001 } };

test('screenshots: the GPU path draws what the CPU path draws (glTF materials, textures, lights)', { skip, timeout: 4 * TIMEOUT }, async (t) => {
  const all = { ...cases, ...extra };
  for (const c of Object.values(all)) {
    const s = c.stream, key = c.url + 'register', ref = c.url + 'cpu';
    await page.evaluate(([a, b]) => Promise.all([window.T.load(a, 'register'), window.T.load(b, 'cpu')]), [c.url, c.url]);
    const N = s.frameCount, at = (i) => (i >= N - 1 ? s.endTime : s.startTime + i / s.fps);
    for (const time of [at(N >> 2), at(N >> 1) + 0.5 / s.fps, s.endTime]) {
      const r = await page.evaluate(([a, b, t]) => window.T.shots([b, a], t), [key, ref, time]);
      const d = r.diffs[0];
      for (const [i, k] of [[0, 'cpu'], [1, 'gpu']])
        writeFileSync(join(ARTEFACTS, `gltf-${c.name}-${k}-${time.toFixed(3)}.png`), Buffer.from(r.shots[i].split(',')[1], 'base64'));
      t.diagnostic(`${c.name} at ${time.toFixed(3)} s: ${(100 * d.lit).toFixed(1)} % lit in ${d.shades} shades; largest channel difference ` +
                   `${d.max}/255, mean ${d.mean.toFixed(5)}; ${(100 * d.over0).toFixed(4)} % of pixels differ, ${(100 * d.over2).toFixed(4)} % by more than 2`);
      assert.ok(d.lit > 0.02 && d.shades > 8, 'the frame is drawn and shaded');
      const b = SHOT_BOUNDS[c.name];
      assert.ok(d.max <= b.max && d.over2 <= b.over2 && d.mean <= b.mean, `${c.name} at ${time} s: ${JSON.stringify(d)}, bounds ${JSON.stringify(b)}`);
    }
  }
  noErrors();
});

test('shadows: the stream meshes cast the animated shadow (their patched depth materials)', { skip, timeout: 2 * TIMEOUT }, async (t) => {
  for (const c of [extra.cesium, cases.mirrored].filter(Boolean)) {
    const s = c.stream, key = c.url + 'register', ref = c.url + 'cpu';
    await page.evaluate(([a]) => Promise.all([window.T.load(a, 'register'), window.T.load(a, 'cpu')]), [c.url]);
    for (const time of [s.startTime + (s.endTime - s.startTime) / 3, s.endTime]) {
      const r = await page.evaluate(([a, b, t]) => window.T.shots([b, a], t, true), [key, ref, time]);
      // the shadow is there: the GPU path's image with shadows against without (the ground is lit then too)
      const dark = await page.evaluate(([a, t]) => window.T.shots([a, a], t, [false, true]), [key, time]);
      const d = r.diffs[0];
      writeFileSync(join(ARTEFACTS, `gltf-${c.name}-shadow-gpu-${time.toFixed(3)}.png`), Buffer.from(r.shots[1].split(',')[1], 'base64'));
      writeFileSync(join(ARTEFACTS, `gltf-${c.name}-shadow-cpu-${time.toFixed(3)}.png`), Buffer.from(r.shots[0].split(',')[1], 'base64'));
      t.diagnostic(`${c.name} at ${time.toFixed(3)} s with shadows (${(100 * dark.diffs[0].over8).toFixed(1)} % of the image changed by them): ` +
                   `largest channel difference ${d.max}/255, mean ${d.mean.toFixed(5)}; ${(100 * d.over0).toFixed(4)} % of pixels differ, ${(100 * d.over2).toFixed(4)} % by more than 2`);
      assert.ok(dark.diffs[0].over8 > 0.05, 'the shadows and the ground show');
      const b = SHADOW_BOUNDS[c.name];
      assert.ok(d.max <= b.max && d.over2 <= b.over2 && d.mean <= b.mean, `${c.name} at ${time} s: ${JSON.stringify(d)}, bounds ${JSON.stringify(b)}`);
    }
  }
  noErrors();
});

// a measurement, not a check (times are not asserted in make test, and it is
// not registered there): DMC_COST=1 runs it (docs/BENCHMARKS.md)
if (process.env.DMC_COST) test('per-frame cost: mixer.update + render, GPU path against CPU path', { skip, timeout: 4 * TIMEOUT }, async (t) => {
  // (Fox's glTF has no NORMAL: three shades it flat, the shader computes no normals; CesiumMan also flat-shaded
  // for comparison, where the GPU path reconstructs only the vertex's own position)
  for (const [c, flat] of [[cases.fox, false], [extra.cesium, false], [extra.cesium, true]].filter(([c]) => c)) {
    for (const how of ['register', 'cpu']) {
      await page.evaluate(([url, how]) => window.T.load(url, how), [c.url, how]);
      await page.evaluate(([k]) => window.T.shots([k], 0), [c.url + how]); // aims the camera
      const r = await page.evaluate(([k, flat]) => window.T.cost(k, 60, flat), [c.url + how, flat]);
      t.diagnostic(`${c.name}${flat ? ' (flat-shaded)' : ''}, ${r.cpuPath ? 'CPU' : 'GPU'} path, ${r.vertices} vertices: mixer.update ${r.update.toFixed(3)} ms (mean), ` +
                   `update + render + readPixels ${r.total.toFixed(1)} ms a frame (median)`);
      assert.equal(r.cpuPath, how === 'cpu');
    }
  }
  noErrors();
});
