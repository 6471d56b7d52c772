// dmc-decoder/three's GLTFLoader plugin (DMCGLTFPlugin, registerDMC) in
// Debian's headless Chromium against the pinned three.js of build/node:
//   - `dmcenc Fox.glb --clip Survey -o fox.dmc.glb` (and AnimatedMorphCube,
//     a morph-target clip): the stream in the file is byte for byte the plain
//     `--gltf-order` encode, whose `dmcdec` .pc2 is the reference;
//   - three's GLTFLoader with the plugin: a clip named after the stream in
//     gltf.animations, a DMCStream in gltf.scene; at frame times the driven
//     mesh's CPU position attribute is the .pc2 frame bit for bit, between
//     frames the linear blend, before startTime frame 0, after endTime the
//     last frame; the drawn mesh has an identity world matrix, no skin, no
//     morph targets, and the glTF's mesh is hidden while the stream plays;
//   - a mirrored node (the cube with its x scale negated): the triangles are
//     turned, so they face outward with the identity matrix, as the plain cube's;
//   - an AnimationMixer on gltf.scene plays the clip; stopping the action
//     gives the glTF's own mesh back;
//   - without the plugin, the same file loads as the static scene, with the
//     same materials and textures (and the plugin's as many).
import assert from 'node:assert/strict';
import { after, before, test } from 'node:test';
import { execFileSync } from 'node:child_process';
import { copyFileSync, existsSync, mkdirSync, readFileSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { ARTEFACTS, NODE_MODULES, OUT, SHARED, launch, missing } from './helpers.mjs';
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
const loaded = {};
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

// loads url with the plugin (how: 'register' through loader.register, 'helper' registerDMC) or without
T.load = async (url, how) => {
  const loader = new GLTFLoader();
  if (how === 'register') loader.register((parser) => new DMCGLTFPlugin(parser, { decoder }));
  else if (how === 'helper') registerDMC(loader, { decoder });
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
  T.draw = () => renderer.render(scene, camera);
  T.draw();
  return c;
};

// the stream of a load: its fields and the drawn mesh's positions at glTF time t
T.at = (key, t, k = 0) => {
  const gltf = loaded[key], s = gltf.userData.dmcStreams[0];
  s.time = t;
  gltf.scene.updateMatrixWorld(true);
  T.draw();
  const target = s.targets[k], m = target.streamMesh;
  return {
    frame: s.frame, weight: s.weight, playing: s.playing, want: dmcFrameAt(s.stream, t),
    stream: s.stream, clip: s.clip.name, clipDuration: s.clip.duration,
    positions: Array.from(m.geometry.getAttribute('position').array),
    normalsUnit: Array.from({ length: target.vertexCount }, (_, v) => Math.hypot(...m.geometry.getAttribute('normal').array.slice(3 * v, 3 * v + 3))).every((l) => Math.abs(l - 1) < 1e-5),
    identity: m.matrixWorld.equals(new THREE.Matrix4()) && s.matrixWorld.equals(new THREE.Matrix4()),
    plain: m.isMesh && !m.isSkinnedMesh && Object.keys(m.geometry.morphAttributes).length === 0 && !m.morphTargetInfluences,
    inScene: m.parent === s && s.parent === gltf.scene,
    sourceHidden: target.object.layers.mask === 0,
    sourceSkinned: !!target.object.isSkinnedMesh,
    sourceMorphs: Object.keys(target.object.geometry.morphAttributes).length,
    sameMaterial: m.material === target.object.material,
  };
};

// the stream mesh's triangles at glTF time t: how many face away from the mesh's
// centre (counter-clockwise in world space, three's front face with an identity
// matrix), how many corners' vertex normals agree with their face's
T.facing = (key, t) => {
  const gltf = loaded[key], s = gltf.userData.dmcStreams[0];
  s.time = t;
  const k = s.targets[0], g = k.streamMesh.geometry, p = g.getAttribute('position'), n = g.getAttribute('normal');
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
  return { triangles: index.length / 3, outward, agree, turned, mirrored: k.mirrored };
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
  T.draw();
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

function prepare(name, src, clip) {
  const bin = join(OUT, 'bin'), base = join(DIR, name), clipArgs = clip ? ['--clip', clip] : [];
  execFileSync(join(bin, 'dmcenc'), [src, ...clipArgs, '-o', base + '.dmc.glb', '-q']);
  execFileSync(join(bin, 'dmcenc'), [src, ...clipArgs, '--gltf-order', '-o', base + '.dmc', '-q']);
  execFileSync(join(bin, 'dmcdec'), [base + '.dmc', '-o', base + '.pc2', '-q']);
  const g = glb(base + '.dmc.glb'), s = g.json.extensions.DMC_vertex_animation.streams[0];
  return { name, url: '/g/' + name + '.dmc.glb', stream: s, inFile: g.view(s.bufferView), plain: readFileSync(base + '.dmc'),
           ref: pc2(base + '.pc2') };
}

before(async () => {
  if (skip) return;
  mkdirSync(DIR, { recursive: true });
  cases.fox = prepare('fox', join(GLTF, 'Fox.glb'), 'Survey');
  if (existsSync(join(GLTF, 'AnimatedMorphCube.gltf'))) {
    cases.cube = prepare('cube', join(GLTF, 'AnimatedMorphCube.gltf'), null);
    // the cube mirrored (scale x negated): a target with "mirrored": true
    const j = JSON.parse(readFileSync(join(GLTF, 'AnimatedMorphCube.gltf'), 'utf8'));
    j.nodes[0].scale = [-(j.nodes[0].scale || [1])[0], ...(j.nodes[0].scale || [1, 1, 1]).slice(1)];
    for (const b of j.buffers) copyFileSync(join(GLTF, b.uri), join(DIR, b.uri));
    writeFileSync(join(DIR, 'mirrored-cube.gltf'), JSON.stringify(j));
    cases.mirrored = prepare('mirrored', join(DIR, 'mirrored-cube.gltf'), null);
  }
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

function check(t, c, how) {
  return async () => {
    const s = c.stream, key = c.url + how;
    let exact = 0, worst = 0, diag = 0;
    for (const x of times(s)) {
      const r = await page.evaluate(([key, t]) => window.T.at(key, t), [key, x.t]);
      assert.equal(r.clip, s.name);
      assert.ok(Math.abs(r.clipDuration - s.endTime) < 1e-9, 'the clip ends at endTime');
      assert.equal(r.frame, x.frame, `t = ${x.t}: frame`);
      assert.ok(Math.abs(r.weight - x.weight) < 1e-9, `t = ${x.t}: weight ${r.weight}, want ${x.weight}`);
      assert.deepEqual({ f: r.want.frame, w: r.want.weight }, { f: r.frame, w: r.weight }, 'dmcFrameAt is what is shown');
      assert.ok(r.playing && r.identity && r.plain && r.inScene && r.sourceHidden && r.sameMaterial && r.normalsUnit, JSON.stringify({ ...r, positions: undefined }));
      const tg = s.targets[0], a = c.ref.frame(x.frame).subarray(tg.firstVertex * 3, (tg.firstVertex + tg.vertexCount) * 3);
      assert.equal(r.positions.length, tg.vertexCount * 3);
      if (x.weight === 0) {
        let diff = 0;
        for (let i = 0; i < a.length; i++) if (r.positions[i] !== a[i]) diff++;
        assert.equal(diff, 0, `t = ${x.t} (frame ${x.frame}): ${diff} coordinates differ from dmcdec's`);
        exact++;
      } else {
        const b = c.ref.frame(x.frame + 1).subarray(tg.firstVertex * 3, (tg.firstVertex + tg.vertexCount) * 3);
        let lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity], moved = 0;
        for (let i = 0; i < a.length; i++) {
          const want = (1 - r.weight) * a[i] + r.weight * b[i];
          worst = Math.max(worst, Math.abs(r.positions[i] - want));
          lo[i % 3] = Math.min(lo[i % 3], a[i]); hi[i % 3] = Math.max(hi[i % 3], a[i]);
          if (a[i] !== b[i]) moved++;
        }
        diag = Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]);
        assert.ok(moved > 0, 'the two frames differ');
        assert.ok(worst <= 1e-6 * diag, `t = ${x.t}: ${worst} from the blend of frames ${x.frame} and ${x.frame + 1}`);
      }
    }
    const r0 = await page.evaluate(([key, t]) => window.T.at(key, t), [key, s.startTime]);
    t.diagnostic(`${c.name} (${how}): ${s.vertexCount} vertices, ${s.frameCount} frames at ${s.fps} fps, ${s.startTime}..${s.endTime} s; ` +
                 `${exact} times bit-identical to dmcdec, blends within ${worst.toExponential(2)} (diagonal ${diag.toFixed(3)}); ` +
                 `source ${r0.sourceSkinned ? 'skinned' : 'not skinned'}, ${r0.sourceMorphs} morph attributes`);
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
    t.diagnostic(`${c.name}: without ${JSON.stringify(plain)}; with ${JSON.stringify(withIt)}`);
    assert.equal(plain.streams, 0);
    assert.ok(!plain.animations.includes(c.stream.name), 'no clip of the stream without the plugin');
    assert.ok(plain.meshes > 0);
    for (const r of [withIt, helper]) {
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

test('Fox Survey: the driven mesh\'s positions are dmcdec\'s at frame times, the blend between', { skip, timeout: TIMEOUT }, async (t) => {
  await check(t, cases.fox, 'register')();
});

test('AnimatedMorphCube: the same for a morph-target clip', { skip: skip || (!existsSync(join(GLTF, 'AnimatedMorphCube.gltf')) && 'no AnimatedMorphCube'), timeout: TIMEOUT }, async (t) => {
  await check(t, cases.cube, 'helper')();
});

test('a mirrored node: the positions are dmcdec\'s, the triangles turned to face outward as in the unmirrored cube', { skip: skip || (!existsSync(join(GLTF, 'AnimatedMorphCube.gltf')) && 'no AnimatedMorphCube'), timeout: TIMEOUT }, async (t) => {
  const m = cases.mirrored;
  assert.equal(m.stream.targets[0].mirrored, true, 'dmcenc marks the target mirrored');
  assert.equal(cases.cube.stream.targets[0].mirrored || false, false);
  await page.evaluate((url) => window.T.load(url, 'register'), m.url);
  await check(t, m, 'register')();
  for (const [c, turned] of [[m, true], [cases.cube, false]]) {
    const key = c.url + (c === m ? 'register' : 'helper');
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
  noErrors();
});
