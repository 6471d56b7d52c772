// pc2_to_morph_glb.mjs - an animated mesh as a plain glTF 2.0 binary the way
// glTF tools carry vertex animation today: frame 0 as the base mesh, one
// morph target per frame (target f = frame f - frame 0, so target 0 is all
// zeros and target index = frame index) and one animation whose weights
// channel switches target f fully on at time f / fps (STEP interpolation).
// Float32 positions, uint32 indices, no extensions: the input of gltfpack in
// `make bench` (tests/bench/run_peers.mjs) and of the web player's
// time-to-first-frame comparison.
//
//   node tests/bench/pc2_to_morph_glb.mjs IN.pc2 MESH.obj OUT.glb [--fps 30]
//   node tests/bench/pc2_to_morph_glb.mjs IN.pc2 [--mesh MESH.obj] -o OUT.glb [--fps 30]
//
// or, from another script:
//   import { morphGlb } from './pc2_to_morph_glb.mjs';
//   const bytes = morphGlb(vertices, frames, positions, triangles, { fps: 30 });
import { writeFileSync } from 'node:fs';
import { pathToFileURL } from 'node:url';
import { readPC2, readObjTriangles } from './anim_io.mjs';

function minMax(a, off, count, stride) {
  const min = [Infinity, Infinity, Infinity], max = [-Infinity, -Infinity, -Infinity];
  for (let i = 0; i < count; i++)
    for (let c = 0; c < 3; c++) {
      const v = a[off + i * stride + c];
      if (v < min[c]) min[c] = v;
      if (v > max[c]) max[c] = v;
    }
  return { min, max };
}

// morphGlb(vertices, frames, positions (frames x vertices x 3), triangles
// (0-based, 3 per triangle), { fps }) -> Buffer holding the .glb
export function morphGlb(vertices, frames, positions, triangles, { fps = 30 } = {}) {
  const V = vertices, F = frames, tri = Uint32Array.from(triangles);
  const chunks = [], views = [], accessors = [];
  let offset = 0;
  const addView = (typed, target) => {
    const bytes = Buffer.from(typed.buffer, typed.byteOffset, typed.byteLength);
    views.push({ buffer: 0, byteOffset: offset, byteLength: bytes.length, ...(target ? { target } : {}) });
    chunks.push(bytes);
    offset += bytes.length; // every view is a multiple of 4 bytes long
    return views.length - 1;
  };
  const addAccessor = (a) => (accessors.push(a), accessors.length - 1);

  const indices = addAccessor({ bufferView: addView(tri, 34963), componentType: 5125, count: tri.length, type: 'SCALAR' });
  const base = Float32Array.from(positions.subarray(0, V * 3));
  const position = addAccessor({ bufferView: addView(base, 34962), componentType: 5126, count: V, type: 'VEC3', ...minMax(base, 0, V, 3) });
  const targets = [];
  for (let f = 0; f < F; f++) {
    const d = new Float32Array(V * 3);
    for (let i = 0; i < V * 3; i++) d[i] = positions[f * V * 3 + i] - base[i];
    targets.push({ POSITION: addAccessor({ bufferView: addView(d, 34962), componentType: 5126, count: V, type: 'VEC3', ...minMax(d, 0, V, 3) }) });
  }
  const times = new Float32Array(F), weights = new Float32Array(F * F);
  for (let f = 0; f < F; f++) {
    times[f] = f / fps;
    weights[f * F + f] = 1;
  }
  const input = addAccessor({ bufferView: addView(times), componentType: 5126, count: F, type: 'SCALAR', min: [0], max: [times[F - 1]] });
  const output = addAccessor({ bufferView: addView(weights), componentType: 5126, count: F * F, type: 'SCALAR' });

  const gltf = {
    asset: { version: '2.0', generator: 'dmc tests/bench/pc2_to_morph_glb.mjs' },
    scene: 0,
    scenes: [{ nodes: [0] }],
    nodes: [{ mesh: 0 }],
    meshes: [{ primitives: [{ attributes: { POSITION: position }, indices, mode: 4, targets }], weights: new Array(F).fill(0) }],
    animations: [{ samplers: [{ input, output, interpolation: 'STEP' }], channels: [{ sampler: 0, target: { node: 0, path: 'weights' } }] }],
    buffers: [{ byteLength: offset }],
    bufferViews: views,
    accessors,
  };
  let json = Buffer.from(JSON.stringify(gltf), 'utf8');
  json = Buffer.concat([json, Buffer.alloc((4 - (json.length % 4)) % 4, 0x20)]);
  const bin = Buffer.concat(chunks);
  const head = Buffer.alloc(12), jh = Buffer.alloc(8), bh = Buffer.alloc(8);
  head.writeUInt32LE(0x46546c67, 0); // "glTF"
  head.writeUInt32LE(2, 4);
  head.writeUInt32LE(12 + 8 + json.length + 8 + bin.length, 8);
  jh.writeUInt32LE(json.length, 0);
  jh.writeUInt32LE(0x4e4f534a, 4); // "JSON"
  bh.writeUInt32LE(bin.length, 0);
  bh.writeUInt32LE(0x004e4942, 4); // "BIN\0"
  return Buffer.concat([head, jh, json, bh, bin]);
}

if (import.meta.url === pathToFileURL(process.argv[1] || '').href) {
  // IN.pc2 MESH.obj OUT.glb, or IN.pc2 [--mesh MESH.obj] -o OUT.glb (the
  // mesh defaults to IN with .obj)
  const args = process.argv.slice(2), pos = [];
  let fps = 30, mesh = null, out = null;
  for (let i = 0; i < args.length; i++) {
    if (args[i] === '--fps') fps = Number(args[++i]);
    else if (args[i] === '--mesh') mesh = args[++i];
    else if (args[i] === '-o') out = args[++i];
    else pos.push(args[i]);
  }
  if (pos.length === 3 && !mesh && !out) [mesh, out] = [pos[1], pos[2]];
  else if (pos.length !== 1 || !out) pos.length = 0;
  if (!pos.length || !(fps > 0)) {
    console.error('usage: node tests/bench/pc2_to_morph_glb.mjs IN.pc2 MESH.obj OUT.glb [--fps 30]\n' +
                  '       node tests/bench/pc2_to_morph_glb.mjs IN.pc2 [--mesh MESH.obj] -o OUT.glb [--fps 30]');
    process.exit(2);
  }
  mesh = mesh || pos[0].replace(/\.[^.]*$/, '.obj');
  const a = readPC2(pos[0]);
  const glb = morphGlb(a.vertices, a.frames, a.positions, readObjTriangles(mesh), { fps });
  writeFileSync(out, glb);
  console.log(`${out}: ${a.vertices} vertices, ${a.frames} frames (morph targets), ${glb.length} bytes`);
}
