// pc2_to_morph_glb.mjs - writes a point-cache animation as glTF 2.0 (GLB)
// the way a glTF pipeline stores vertex animation: the base mesh (frame 0),
// one morph target per further frame (POSITION deltas to frame 0) and a
// STEP weight animation that shows frame f at time f / fps (frame 0: all
// weights 0, frame f: weight f-1 is 1). The reference the web benchmark
// (tests/bench/web_first_frame.mjs) compresses with gltfpack to compare
// with dmc; also usable by `make bench`.
//
//   node tests/bench/pc2_to_morph_glb.mjs IN.pc2 --mesh IN.obj -o OUT.glb [--fps 30] [--frames N]
//
// No dependencies. OBJ: `v` and `f` lines (polygons fanned into triangles,
// v/vt/vn and negative indices understood); its vertices are the PC2's.
import { readFileSync, writeFileSync } from 'node:fs';
import { pathToFileURL } from 'node:url';

function fail(msg) {
  console.error('pc2_to_morph_glb: ' + msg);
  process.exit(1);
}

export function readPC2(buf, name) {
  if (buf.length < 32 || buf.toString('latin1', 0, 11) !== 'POINTCACHE2') fail(name + ': not a PC2 file');
  const vertices = buf.readInt32LE(16), frames = buf.readInt32LE(28);
  if (vertices <= 0 || frames <= 0 || buf.length !== 32 + vertices * frames * 12)
    fail(name + ': header says ' + vertices + ' vertices x ' + frames + ' frames, file has ' + buf.length + ' bytes');
  const data = new Float32Array(vertices * frames * 3);
  new Uint8Array(data.buffer).set(buf.subarray(32));
  return { vertices, frames, data };
}

export function readOBJTriangles(text, vertexCount, name) {
  const tris = [];
  let v = 0;
  for (const line of text.split('\n')) {
    const w = line.trim().split(/\s+/);
    if (w[0] === 'v') v++;
    else if (w[0] === 'f') {
      const idx = w.slice(1).map((s) => {
        const i = parseInt(s.split('/')[0], 10);
        return i < 0 ? v + i : i - 1;
      });
      if (idx.some((i) => !(i >= 0 && i < vertexCount))) fail(name + ': face index out of range: ' + line);
      for (let k = 1; k + 1 < idx.length; k++) tris.push(idx[0], idx[k], idx[k + 1]);
    }
  }
  if (v !== vertexCount) fail(name + ': ' + v + ' vertices, the point cache has ' + vertexCount);
  return Uint32Array.from(tris);
}

function minmax(a) {
  const min = [Infinity, Infinity, Infinity], max = [-Infinity, -Infinity, -Infinity];
  for (let i = 0; i < a.length; i++) {
    const k = i % 3;
    if (a[i] < min[k]) min[k] = a[i];
    if (a[i] > max[k]) max[k] = a[i];
  }
  return { min, max };
}

// GLB bytes of the morph-target animation
export function morphGLB({ vertices, frames, data }, indices, fps) {
  const views = [], accessors = [], parts = [];
  let offset = 0;
  function add(array, accessor, target) {
    const bytes = new Uint8Array(array.buffer, array.byteOffset, array.byteLength);
    views.push({ buffer: 0, byteOffset: offset, byteLength: bytes.length, ...(target ? { target } : {}) });
    parts.push(bytes);
    offset += bytes.length;
    const pad = (4 - (offset % 4)) % 4;
    if (pad) { parts.push(new Uint8Array(pad)); offset += pad; }
    accessors.push({ bufferView: views.length - 1, ...accessor });
    return accessors.length - 1;
  }
  const n = vertices * 3;
  const base = data.subarray(0, n);
  const position = add(base, { componentType: 5126, count: vertices, type: 'VEC3', ...minmax(base) }, 34962);
  const index = add(indices, { componentType: 5125, count: indices.length, type: 'SCALAR' }, 34963);
  const targets = [];
  for (let f = 1; f < frames; f++) {
    const d = new Float32Array(n);
    for (let i = 0; i < n; i++) d[i] = data[f * n + i] - base[i];
    targets.push({ POSITION: add(d, { componentType: 5126, count: vertices, type: 'VEC3', ...minmax(d) }, 34962) });
  }
  const times = new Float32Array(frames), weights = new Float32Array(frames * (frames - 1));
  for (let f = 0; f < frames; f++) {
    times[f] = f / fps;
    if (f > 0) weights[f * (frames - 1) + f - 1] = 1;
  }
  const input = add(times, { componentType: 5126, count: frames, type: 'SCALAR', min: [0], max: [times[frames - 1]] });
  const output = add(weights, { componentType: 5126, count: weights.length, type: 'SCALAR' });
  const json = {
    asset: { version: '2.0', generator: 'dmc tests/bench/pc2_to_morph_glb.mjs' },
    scene: 0,
    scenes: [{ nodes: [0] }],
    nodes: [{ mesh: 0, name: 'animation' }],
    meshes: [{ primitives: [{ attributes: { POSITION: position }, indices: index, targets, mode: 4 }],
               weights: new Array(frames - 1).fill(0) }],
    animations: frames > 1 ? [{ samplers: [{ input, output, interpolation: 'STEP' }],
                                channels: [{ sampler: 0, target: { node: 0, path: 'weights' } }] }] : [],
    buffers: [{ byteLength: offset }],
    bufferViews: views,
    accessors,
  };
  if (frames === 1) { delete json.meshes[0].primitives[0].targets; delete json.meshes[0].weights; }
  let js = Buffer.from(JSON.stringify(json));
  js = Buffer.concat([js, Buffer.alloc((4 - (js.length % 4)) % 4, 0x20)]);
  const bin = Buffer.concat(parts.map((p) => Buffer.from(p.buffer, p.byteOffset, p.byteLength)));
  const header = Buffer.alloc(12), jh = Buffer.alloc(8), bh = Buffer.alloc(8);
  header.write('glTF', 0, 'latin1');
  header.writeUInt32LE(2, 4);
  header.writeUInt32LE(12 + 8 + js.length + 8 + bin.length, 8);
  jh.writeUInt32LE(js.length, 0);
  jh.write('JSON', 4, 'latin1');
  bh.writeUInt32LE(bin.length, 0);
  bh.write('BIN\0', 4, 'latin1');
  return Buffer.concat([header, jh, js, bh, bin]);
}

function main(argv) {
  let input = null, mesh = null, out = null, fps = 30, limit = 0;
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    if (a === '--mesh') mesh = argv[++i];
    else if (a === '-o') out = argv[++i];
    else if (a === '--fps') fps = Number(argv[++i]);
    else if (a === '--frames') limit = Number(argv[++i]);
    else if (!input) input = a;
    else fail('unexpected argument ' + a);
  }
  if (!input || !out) {
    console.error('usage: node tests/bench/pc2_to_morph_glb.mjs IN.pc2 [--mesh IN.obj] -o OUT.glb [--fps 30] [--frames N]');
    process.exit(2);
  }
  if (!(fps > 0)) fail('--fps must be > 0');
  mesh = mesh || input.replace(/\.[^.]*$/, '.obj');
  const pc2 = readPC2(readFileSync(input), input);
  if (limit > 0 && limit < pc2.frames) {
    pc2.frames = limit;
    pc2.data = pc2.data.subarray(0, limit * pc2.vertices * 3);
  }
  const glb = morphGLB(pc2, readOBJTriangles(readFileSync(mesh, 'utf8'), pc2.vertices, mesh), fps);
  writeFileSync(out, glb);
  console.log(out + ': ' + pc2.vertices + ' vertices, ' + (pc2.frames - 1) + ' morph targets, ' + glb.length + ' bytes');
}

if (import.meta.url === pathToFileURL(process.argv[1] || '').href) main(process.argv.slice(2));
