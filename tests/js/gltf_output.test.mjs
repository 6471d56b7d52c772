// The GLBs that dmcdec writes (--plain, and the default compressed one),
// checked by others' code: Khronos' glTF-Validator (no errors, no warnings)
// and three.js's GLTFLoader + AnimationMixer (the frame three.js shows at
// time f / fps is the frame dmcdec decodes; within the grid's half step for
// the compressed GLB). And Fox's Survey streamed (dmcenc --clip Survey -o
// x.dmc.glb) as three.js shows it against the source's own skinned
// animation (tests/bench/gltf_three_error.mjs): through dmc-decoder/three's
// plugin and through dmcdec's GLB of the scene. The npm
// packages come from build/node-gltf (`make gltf-node`); without them, or
// without ../shared/data/gltf, the tests are skipped.
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import { existsSync, mkdtempSync, readFileSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { pathToFileURL } from 'node:url';
import { test } from 'node:test';
import { ROOT, OUT, SHARED, haveShared } from './helpers.mjs';
import { measure } from '../bench/gltf_three_error.mjs';

const NODE = join(ROOT, process.env.GLTF_NODE || 'build/node-gltf', 'node_modules');
const haveModules = existsSync(join(NODE, 'three', 'package.json')) && existsSync(join(NODE, 'gltf-validator'));
const skip = !haveModules ? 'no build/node-gltf (make gltf-node)' : !haveShared('gltf/Fox.glb') ? 'no ../shared/data/gltf' : false;

function pc2(path) {
  const b = readFileSync(path);
  const V = b.readInt32LE(16), F = b.readInt32LE(28);
  return { V, F, p: new Float32Array(b.buffer.slice(b.byteOffset + 32, b.byteOffset + 32 + V * F * 12)) };
}

const cases = [
  ['Fox.glb', ['--clip', 'Walk', '-b', '16']],
  ['CesiumMan.glb', ['-b', '24']],
  ['AnimatedMorphCube.gltf', []],
  ['SimpleSkin.gltf', ['--gltf-order']],
];

test('dmcdec --plain GLB: glTF-Validator finds nothing, three.js plays the decoded frames', { skip }, async () => {
  const validator = (await import(pathToFileURL(join(NODE, 'gltf-validator', 'index.js')).href)).default;
  const THREE = await import(pathToFileURL(join(NODE, 'three', 'build', 'three.module.js')).href);
  const { GLTFLoader } = await import(pathToFileURL(join(NODE, 'three', 'examples', 'jsm', 'loaders', 'GLTFLoader.js')).href);
  const dir = mkdtempSync(join(tmpdir(), 'dmc-gltf-'));
  try {
    for (const [file, opts] of cases) {
      const dmc = join(dir, 'x.dmc'), glb = join(dir, 'x.glb'), ref = join(dir, 'x.pc2');
      execFileSync(join(OUT, 'bin', 'dmcenc'), [join(SHARED, 'gltf', file), '-o', dmc, '-q', ...opts]);
      execFileSync(join(OUT, 'bin', 'dmcdec'), [dmc, '-o', glb, '--plain', '-q']);
      execFileSync(join(OUT, 'bin', 'dmcdec'), [dmc, '-o', ref, '-q']);
      const bytes = new Uint8Array(readFileSync(glb));
      const report = await validator.validateBytes(bytes);
      assert.equal(report.issues.numErrors, 0, file + ': ' + JSON.stringify(report.issues.messages.slice(0, 3)));
      assert.equal(report.issues.numWarnings, 0, file + ': ' + JSON.stringify(report.issues.messages.slice(0, 3)));
      const gltf = await new GLTFLoader().parseAsync(bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength), '');
      const mesh = gltf.scene.getObjectByProperty('type', 'Mesh');
      const clip = gltf.animations[0];
      const mixer = new THREE.AnimationMixer(gltf.scene);
      const action = mixer.clipAction(clip);
      action.setLoop(THREE.LoopOnce, 1); /* so that the last frame is not the first one again */
      action.clampWhenFinished = true;
      action.play();
      const { V, F, p } = pc2(ref);
      const pos = mesh.geometry.attributes.position, morph = mesh.geometry.morphAttributes.position;
      assert.equal(pos.count, V, file);
      assert.equal(clip.tracks[0].times.length, F, file);
      const times = clip.tracks[0].times, t0 = times[0];
      const fps = (F - 1) / (times[F - 1] - t0);
      for (const f of [0, 1, Math.floor(F / 2), F - 1]) {
        mixer.setTime(Math.min(t0 + f / fps + 1e-4, clip.duration));
        const w = mesh.morphTargetInfluences;
        let worst = 0;
        for (let v = 0; v < V; v++) {
          const q = [pos.getX(v), pos.getY(v), pos.getZ(v)];
          for (let i = 0; i < w.length; i++)
            if (w[i]) { q[0] += w[i] * morph[i].getX(v); q[1] += w[i] * morph[i].getY(v); q[2] += w[i] * morph[i].getZ(v); }
          for (let k = 0; k < 3; k++) worst = Math.max(worst, Math.abs(q[k] - p[(f * V + v) * 3 + k]));
        }
        assert.ok(worst < 1e-4, `${file} frame ${f}: three.js shows ${worst} away from the decoded frame`);
      }
      if (file.endsWith('.glb')) assert.ok(mesh.geometry.attributes.uv, file + ' has UVs');
    }
  } finally {
    rmSync(dir, { recursive: true, force: true });
  }
});

test('dmcdec default GLB (quantised, meshopt): glTF-Validator finds nothing, three.js plays the frames within half a grid step', { skip }, async () => {
  const validator = (await import(pathToFileURL(join(NODE, 'gltf-validator', 'index.js')).href)).default;
  const THREE = await import(pathToFileURL(join(NODE, 'three', 'build', 'three.module.js')).href);
  const { GLTFLoader } = await import(pathToFileURL(join(NODE, 'three', 'examples', 'jsm', 'loaders', 'GLTFLoader.js')).href);
  const { MeshoptDecoder } = await import(pathToFileURL(join(NODE, 'three', 'examples', 'jsm', 'libs', 'meshopt_decoder.module.js')).href);
  const dir = mkdtempSync(join(tmpdir(), 'dmc-gltf-'));
  try {
    for (const [file, opts] of cases) {
      const dmc = join(dir, 'x.dmc'), glb = join(dir, 'x.glb'), ref = join(dir, 'x.pc2');
      execFileSync(join(OUT, 'bin', 'dmcenc'), [join(SHARED, 'gltf', file), '-o', dmc, '-q', ...opts]);
      execFileSync(join(OUT, 'bin', 'dmcdec'), [dmc, '-o', glb, '-q']);
      execFileSync(join(OUT, 'bin', 'dmcdec'), [dmc, '-o', ref, '-q']);
      const bytes = new Uint8Array(readFileSync(glb));
      const report = await validator.validateBytes(bytes);
      assert.equal(report.issues.numErrors, 0, file + ': ' + JSON.stringify(report.issues.messages.slice(0, 3)));
      assert.equal(report.issues.numWarnings, 0, file + ': ' + JSON.stringify(report.issues.messages.slice(0, 3)));
      const loader = new GLTFLoader();
      loader.setMeshoptDecoder(MeshoptDecoder);
      const gltf = await loader.parseAsync(bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength), '');
      const mesh = gltf.scene.getObjectByProperty('type', 'Mesh');
      const clip = gltf.animations[0];
      const mixer = new THREE.AnimationMixer(gltf.scene);
      const action = mixer.clipAction(clip);
      action.setLoop(THREE.LoopOnce, 1);
      action.clampWhenFinished = true;
      action.play();
      gltf.scene.updateMatrixWorld(true);
      const { V, F, p } = pc2(ref);
      const pos = mesh.geometry.attributes.position, morph = mesh.geometry.morphAttributes.position;
      assert.equal(pos.count, V, file);
      assert.ok(mesh.geometry.morphAttributes.normal, file + ' has normal targets');
      let ext = 0;
      for (let k = 0; k < 3; k++) {
        let lo = Infinity, hi = -Infinity;
        for (let i = k; i < p.length; i += 3) { lo = Math.min(lo, p[i]); hi = Math.max(hi, p[i]); }
        ext = Math.max(ext, hi - lo);
      }
      const bound = (ext / 16383 / 2) * 1.01, q = new THREE.Vector3(), times = clip.tracks[0].times;
      for (const f of [0, 1, Math.floor(F / 2), F - 1]) {
        mixer.setTime(times[f]);
        const w = mesh.morphTargetInfluences;
        let worst = 0;
        for (let v = 0; v < V; v++) {
          q.set(pos.getX(v), pos.getY(v), pos.getZ(v));
          for (let i = 0; i < w.length; i++)
            if (w[i]) { q.x += w[i] * morph[i].getX(v); q.y += w[i] * morph[i].getY(v); q.z += w[i] * morph[i].getZ(v); }
          q.applyMatrix4(mesh.matrixWorld);
          worst = Math.max(worst, Math.abs(q.x - p[(f * V + v) * 3]), Math.abs(q.y - p[(f * V + v) * 3 + 1]),
                           Math.abs(q.z - p[(f * V + v) * 3 + 2]));
        }
        assert.ok(worst <= bound, `${file} frame ${f}: three.js shows ${worst} away from the decoded frame (bound ${bound})`);
      }
    }
  } finally {
    rmSync(dir, { recursive: true, force: true });
  }
});

// measured (dmcenc defaults, three@0.160.1 of build/node-gltf): the plugin at
// the frame times 4.83e-3 of the diagonal at most, RMS 1.13e-3, halfway
// between frames 4.75e-3 and 1.10e-3 (the codec's error: the stream's
// linear blend adds nothing visible); the scene's dmcdec GLB the same up to
// its grid (sqrt(3) half-steps of 1/16383 of an extent, at most the diagonal)
test('Fox Survey in three.js against the source: the plugin and the scene\'s dmcdec GLB within the measured error', {
  skip: skip || (!existsSync(join(ROOT, 'js', 'dist', 'three.mjs')) && 'js/dist is not built (make js)'),
}, async () => {
  const dir = mkdtempSync(join(tmpdir(), 'dmc-gltf-'));
  try {
    const src = join(SHARED, 'gltf', 'Fox.glb'), scene = join(dir, 'fox.dmc.glb'), glb = join(dir, 'fox.glb');
    execFileSync(join(OUT, 'bin', 'dmcenc'), [src, '--clip', 'Survey', '-o', scene, '-q']);
    execFileSync(join(OUT, 'bin', 'dmcdec'), [scene, '-o', glb, '-q']);
    const r = await measure(src, scene, [glb], NODE);
    assert.equal(r.length, 1);
    const [s] = r, grid = Math.sqrt(3) / 2 / 16383;
    assert.deepEqual([s.name, s.vertices, s.frames], ['Survey', 1728, 104]);
    for (const [what, e, max, rms] of [['frames', s.plugin.frames, 4.9e-3, 1.15e-3], ['between', s.plugin.mid, 4.8e-3, 1.12e-3]]) {
      assert.ok(e.max <= max && e.rms <= rms, `the plugin ${what}: ${e.max} / ${e.rms} of the diagonal (bounds ${max} / ${rms})`);
      // and not below the codec's error: a measurement comparing the plugin with itself would pass the bound above
      assert.ok(e.max > 1e-3, `the plugin ${what}: ${e.max}, less than the codec's error`);
    }
    for (const k of ['frames', 'mid']) {
      const f = s.fallbacks[0][k], p = s.plugin[k];
      assert.ok(f.max <= p.max + grid && f.rms <= p.rms + grid,
                `dmcdec's GLB (${k}): ${f.max} / ${f.rms}, the plugin's ${p.max} / ${p.rms}, the grid ${grid}`);
    }
  } finally {
    rmSync(dir, { recursive: true, force: true });
  }
});
