// gltf_three_error.mjs - what three.js shows of a streamed clip against the
// source glTF's own animation (docs/BENCHMARKS.md, "glTF outputs per model").
// For each DMC_vertex_animation stream of SCENE (dmcenc SOURCE -o SCENE.dmc.glb):
//   - the source: GLTFLoader + AnimationMixer playing the clip, the stream's
//     target primitives' vertices read back on the CPU (three's
//     getVertexPosition: morph targets, then the skin; then the world matrix);
//   - the plugin: dmc-decoder/three's DMCGLTFPlugin, stream.positionsAt(t);
//   - each FALLBACK (dmcdec SCENE -o out.glb, with MeshoptDecoder) as the source.
// At every frame time of the stream (startTime + i / fps, the last endTime)
// and halfway between (where the stream blends two frames linearly and the
// source interpolates its own keys), the distance of each vertex to the
// source's, max and RMS over all of them, over the diagonal of the source's
// bounding box over all the frame times.
// A benchmark, not a test: it prints figures (JSON with --json, a markdown row
// a stream with --row LABEL); tests/js/gltf_output.test.mjs asserts Fox's
// through measure(), exported.
//
//   node tests/bench/gltf_three_error.mjs SOURCE SCENE.dmc.glb [FALLBACK.glb...] [--json | --row LABEL]
//
// three.js and its GLTFLoader come from $GLTF_NODE/node_modules (default
// build/node-gltf, `make gltf-node`); dmc-decoder from js/dist (`make js`).
import { readFileSync } from 'node:fs';
import { register } from 'node:module';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';

const ROOT = resolve(dirname(fileURLToPath(import.meta.url)), '..', '..');
export const MODULES = resolve(ROOT, process.env.GLTF_NODE || 'build/node-gltf', 'node_modules');

// js/dist/three.mjs imports the bare 'three', which nothing beside js/dist
// resolves: send it to the copy GLTFLoader uses (one module, one set of classes).
let three = null;
async function loadThree(modules) {
  if (three) return three;
  const url = pathToFileURL(join(modules, 'three', 'build', 'three.module.js')).href;
  register('data:text/javascript,' + encodeURIComponent(
    `export async function resolve(s, c, next) { return s === 'three' ? { url: ${JSON.stringify(url)}, shortCircuit: true } : next(s, c); }`));
  const THREE = await import(url);
  const { GLTFLoader } = await import(pathToFileURL(join(modules, 'three', 'examples', 'jsm', 'loaders', 'GLTFLoader.js')).href);
  const { MeshoptDecoder } = await import(pathToFileURL(join(modules, 'three', 'examples', 'jsm', 'libs', 'meshopt_decoder.module.js')).href);
  const { registerDMC } = await import(pathToFileURL(join(ROOT, 'js', 'dist', 'three.mjs')).href);
  const { createDecoder } = await import(pathToFileURL(join(ROOT, 'js', 'dist', 'index.mjs')).href);
  return (three = { THREE, GLTFLoader, MeshoptDecoder, registerDMC, decoder: createDecoder() });
}

// a .glb or a .gltf (its external buffers beside it), textures left out: Node has no images
async function parse(t, file, dmc) {
  const loader = new t.GLTFLoader();
  loader.setMeshoptDecoder(t.MeshoptDecoder);
  loader.register((parser) => { parser.loadTexture = () => Promise.resolve(null); return { name: 'no_textures' }; });
  if (dmc) t.registerDMC(loader, { decoder: t.decoder, cpu: true });
  const b = readFileSync(file);
  if (b.readUInt32LE(0) === 0x46546c67) return loader.parseAsync(b.buffer.slice(b.byteOffset, b.byteOffset + b.byteLength), '');
  // Node's fetch reads no file: URLs: a .gltf's external buffers go in as data: URIs
  // (which three's FileLoader fetches, reporting progress with a ProgressEvent, not in Node 20)
  globalThis.ProgressEvent ??= class extends Event {
    constructor(type, o = {}) { super(type); Object.assign(this, { lengthComputable: false, loaded: 0, total: 0 }, o); }
  };
  const j = JSON.parse(b.toString('utf8'));
  for (const x of j.buffers || [])
    if (x.uri && !x.uri.startsWith('data:'))
      x.uri = 'data:application/octet-stream;base64,' + readFileSync(join(dirname(file), decodeURIComponent(x.uri))).toString('base64');
  return loader.parseAsync(JSON.stringify(j), '');
}

// the three.js object of each (node, primitive) of the default scene, as the plugin finds them
function primitives(gltf) {
  const a = gltf.parser.associations, out = new Map();
  gltf.scene.traverse((o) => {
    const m = a.get(o);
    if (!o.isMesh || !m || m.primitives === undefined) return;
    let n = o;
    while (n && !(a.get(n) && a.get(n).nodes !== undefined)) n = n.parent;
    if (n) out.set(a.get(n).nodes + '/' + m.primitives, o);
  });
  return out;
}

// the glTF clip a stream came from: its name; the unnamed clip, GLTFLoader's animation_K
function clipOf(gltf, stream) {
  const json = gltf.parser.json.animations || [];
  const k = stream.name ? json.findIndex((a) => a.name === stream.name) : json.findIndex((a) => !a.name);
  return k < 0 ? null : gltf.animations[k];
}

// a player of one clip: positions(t) are the stream's vertices in world space, stream order
function player(t, gltf, clip, targets) {
  const { THREE } = t, objects = primitives(gltf);
  const mixer = new THREE.AnimationMixer(gltf.scene), action = mixer.clipAction(clip);
  action.setLoop(THREE.LoopOnce, 1); // so that endTime is the last key, not the first again
  action.clampWhenFinished = true;
  action.play();
  const meshes = targets.map((k) => {
    const o = objects.get(k.node + '/' + k.primitive);
    if (!o || o.geometry.attributes.position.count !== k.vertexCount) throw new Error(`node ${k.node} primitive ${k.primitive} is not the stream's`);
    return o;
  });
  const q = new THREE.Vector3();
  return (time, out) => {
    action.reset(); // a LoopOnce action that reached the end is paused: setTime would not move it
    mixer.setTime(time);
    gltf.scene.updateMatrixWorld(true);
    targets.forEach((k, i) => {
      const m = meshes[i];
      for (let v = 0; v < k.vertexCount; v++) {
        m.getVertexPosition(v, q).applyMatrix4(m.matrixWorld);
        out.set([q.x, q.y, q.z], (k.firstVertex + v) * 3);
      }
    });
    return out;
  };
}

// the stream's frame times (docs/GLTF_EXTENSION.md, "Time") and the midpoints between them
function times(s) {
  const at = (i) => (i === s.frameCount - 1 && i > 0 ? s.endTime : s.startTime + i / s.fps);
  const frames = [], mid = [];
  for (let i = 0; i < s.frameCount; i++) frames.push(at(i));
  for (let i = 0; i + 1 < s.frameCount; i++) mid.push((at(i) + at(i + 1)) / 2);
  return { frames, mid };
}

// max and RMS vertex distance of each player against the reference, over the times
function compare(ref, players, list, n) {
  const a = new Float64Array(n * 3), b = new Float64Array(n * 3);
  const acc = players.map(() => ({ max: 0, sum: 0 }));
  for (const time of list) {
    ref(time, a);
    players.forEach((p, k) => {
      p(time, b);
      for (let v = 0; v < n; v++) {
        const d2 = (a[3 * v] - b[3 * v]) ** 2 + (a[3 * v + 1] - b[3 * v + 1]) ** 2 + (a[3 * v + 2] - b[3 * v + 2]) ** 2;
        acc[k].max = Math.max(acc[k].max, Math.sqrt(d2));
        acc[k].sum += d2;
      }
    });
  }
  return acc.map((x) => ({ max: x.max, rms: Math.sqrt(x.sum / (list.length * n)) }));
}

// per stream: { name, frames, vertices, diagonal, plugin: { frames, mid }, fallbacks: [{ frames, mid }] },
// each { max, rms } relative to the diagonal
export async function measure(source, scene, fallbacks = [], modules = MODULES) {
  const t = await loadThree(modules);
  const src = await parse(t, source, false), dmc = await parse(t, scene, true);
  const outs = [];
  for (const f of fallbacks) outs.push(await parse(t, f, false));
  const result = [];
  for (const st of dmc.userData.dmcStreams || []) {
    const s = st.stream, n = s.vertexCount, clip = clipOf(src, s);
    if (!clip) throw new Error(`${source}: no clip for the stream "${s.name}"`);
    const ref = player(t, src, clip, s.targets);
    const plugin = (time, out) => { out.set(st.positionsAt(time)); return out; };
    const fb = outs.map((g) => {
      const c = g.animations.find((a) => a.name === (s.name || clip.name)) ||
        g.animations.find((a) => a.tracks.some((k) => k.name.endsWith('.morphTargetInfluences')));
      return player(t, g, c, s.targets);
    });
    const { frames, mid } = times(s);
    // the source's bounding box over the frame times
    const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity], p = new Float64Array(n * 3);
    for (const time of frames) {
      ref(time, p);
      for (let i = 0; i < p.length; i++) { lo[i % 3] = Math.min(lo[i % 3], p[i]); hi[i % 3] = Math.max(hi[i % 3], p[i]); }
    }
    const diagonal = Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]);
    const rel = (r) => ({ max: r.max / diagonal, rms: r.rms / diagonal });
    const [pf, ...ff] = compare(ref, [plugin, ...fb], frames, n).map(rel);
    const [pm, ...fm] = mid.length ? compare(ref, [plugin, ...fb], mid, n).map(rel) : [null, ...fb.map(() => null)];
    result.push({ name: s.name, frames: s.frameCount, vertices: n, diagonal, plugin: { frames: pf, mid: pm },
                  fallbacks: ff.map((x, k) => ({ frames: x, mid: fm[k] })) });
  }
  return result;
}

if (process.argv[1] && resolve(process.argv[1]) === fileURLToPath(import.meta.url)) {
  const args = process.argv.slice(2), json = args.includes('--json'), row = args.indexOf('--row');
  const label = row < 0 ? null : args[row + 1];
  const [source, scene, ...fallbacks] = args.filter((a, i) => a !== '--json' && (row < 0 || (i !== row && i !== row + 1)));
  if (!scene) {
    console.error('usage: node tests/bench/gltf_three_error.mjs SOURCE SCENE.dmc.glb [FALLBACK.glb...] [--json | --row LABEL]');
    process.exit(2);
  }
  const r = await measure(source, scene, fallbacks);
  const e = (x) => (x ? `${x.max.toExponential(2)} / ${x.rms.toExponential(2)}` : '-');
  for (const s of r) {
    const name = s.name || '(unnamed)';
    // --row: one markdown table row a stream (gltf_models.sh's second table)
    if (label !== null)
      console.log(`| ${label} | ${name} | ${s.vertices} x ${s.frames} | ${e(s.plugin.frames)} | ${e(s.plugin.mid)} | ` +
                  s.fallbacks.map((f) => `${e(f.frames)} | ${e(f.mid)} |`).join(' '));
    else if (!json)
      console.log(`${name}: ${s.vertices} vertices x ${s.frames} frames, diagonal ${s.diagonal.toPrecision(4)}; ` +
                  `plugin frames ${e(s.plugin.frames)}, between ${e(s.plugin.mid)}` +
                  s.fallbacks.map((f, k) => `; ${fallbacks[k]} frames ${e(f.frames)}, between ${e(f.mid)}`).join(''));
  }
  if (json) console.log(JSON.stringify(r));
}
