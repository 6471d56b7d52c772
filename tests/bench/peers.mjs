// peers.mjs - the codecs `make bench` compares dmc with, each as
// encode(animation, setting) -> { bytes, encodeMs } and
// decode(bytes) -> { positions (frames x vertices x 3, input vertex order), decodeMs }.
// Times are best-of-N in-process times in Node (module start-up excluded);
// decode time = compressed bytes to float positions of every frame in memory,
// the same definition as dmc's (wasm/bench/decode_time.c).
//
//   gltfpack  npm gltfpack (1.3): the morph-target GLB of pc2_to_morph_glb.mjs
//             packed with -cc -vp N; decoded with meshoptimizer's
//             MeshoptDecoder, dequantised (KHR_mesh_quantization: integer
//             attributes, the node transform gltfpack adds) as a player would:
//             frame f = node matrix x (base + target f). Bytes: the whole .glb.
//   draco     npm draco3d: every frame a Draco mesh (Edgebreaker, best
//             compression, position quantisation N bits over that frame's box).
//             Connectivity counted once: total = size(frame 0) +
//             sum over f >= 1 of (size(frame f) - size(connectivity only)),
//             "connectivity only" = the same mesh with positions that
//             quantise to zero but for one vertex (connectivityOnlyPositions;
//             their attribute still costs some bytes, so this slightly
//             favours Draco).
//   naive     positions quantised to N bits over the animation's box, frame
//             f coded as the integer difference from frame f-1 (zigzag
//             varints), triangles as uint32, all gzip -9 (Node zlib).
//
// gltfpack and Draco renumber vertices; decoded vertices are matched back to
// the input's by matchVertices (nearest trajectory), see there and at
// dracoDecode.
import { gzipSync, gunzipSync } from 'node:zlib';
import { createHash } from 'node:crypto';
import { performance } from 'node:perf_hooks';
import { createRequire } from 'node:module';
import { morphGlb } from './pc2_to_morph_glb.mjs';

const NODE_MODULES = process.env.BENCH_NODE_MODULES || 'build/bench/node/node_modules';
const require = createRequire(import.meta.url);
const abs = (p) => (p.startsWith('/') ? p : `${process.cwd()}/${p}`);

function best(runs, f) {
  let t = Infinity, r;
  for (let k = 0; k < runs; k++) {
    const t0 = performance.now();
    r = f();
    t = Math.min(t, performance.now() - t0);
  }
  return { result: r, ms: t };
}

async function bestAsync(runs, f) {
  let t = Infinity, r;
  for (let k = 0; k < runs; k++) {
    const t0 = performance.now();
    r = await f();
    t = Math.min(t, performance.now() - t0);
  }
  return { result: r, ms: t };
}

// matchVertices(anim, decoded, n) -> Int32Array: for each input vertex the
// decoded vertex (of n) whose trajectory is nearest over up to 9 evenly
// spaced frames, among those within one grid cell (1/128 of the diagonal)
// of it in frame 0. The decoders keep every vertex (or merge exact
// duplicates), so the true partner is within the quantisation error; a
// different vertex can only win where two trajectories are closer than that
// error, and then either choice gives nearly the same distortion.
export function matchVertices(anim, decoded, n) {
  const { vertices: V, frames: F, positions: P } = anim;
  const S = [...new Set(Array.from({ length: Math.min(F, 9) }, (_, i) => Math.round((i * (F - 1)) / Math.max(1, Math.min(F, 9) - 1))))];
  const min = [Infinity, Infinity, Infinity], max = [-Infinity, -Infinity, -Infinity];
  for (let i = 0; i < V * 3; i++) {
    min[i % 3] = Math.min(min[i % 3], P[i]);
    max[i % 3] = Math.max(max[i % 3], P[i]);
  }
  const h = Math.hypot(max[0] - min[0], max[1] - min[1], max[2] - min[2]) / 128 || 1;
  const key = (x, y, z) => `${Math.floor((x - min[0]) / h)},${Math.floor((y - min[1]) / h)},${Math.floor((z - min[2]) / h)}`;
  const grid = new Map();
  for (let j = 0; j < n; j++) {
    const k = key(decoded[3 * j], decoded[3 * j + 1], decoded[3 * j + 2]);
    if (!grid.has(k)) grid.set(k, []);
    grid.get(k).push(j);
  }
  const map = new Int32Array(V);
  const dist = (i, j) => {
    let d = 0;
    for (const f of S)
      for (let c = 0; c < 3; c++) {
        const e = P[(f * V + i) * 3 + c] - decoded[(f * n + j) * 3 + c];
        d += e * e;
      }
    return d;
  };
  for (let i = 0; i < V; i++) {
    const cx = Math.floor((P[3 * i] - min[0]) / h), cy = Math.floor((P[3 * i + 1] - min[1]) / h), cz = Math.floor((P[3 * i + 2] - min[2]) / h);
    let bj = -1, bd = Infinity;
    for (let dx = -1; dx <= 1; dx++)
      for (let dy = -1; dy <= 1; dy++)
        for (let dz = -1; dz <= 1; dz++)
          for (const j of grid.get(`${cx + dx},${cy + dy},${cz + dz}`) || []) {
            const d = dist(i, j);
            if (d < bd) (bd = d), (bj = j);
          }
    if (bj < 0) // nothing near in frame 0: the decoder moved it further than its quantisation step
      for (let j = 0; j < n; j++) {
        const d = dist(i, j);
        if (d < bd) (bd = d), (bj = j);
      }
    map[i] = bj;
  }
  return map;
}

function reorder(anim, decoded, n) {
  const { vertices: V, frames: F } = anim;
  const map = matchVertices(anim, decoded, n);
  const out = new Float32Array(F * V * 3);
  for (let f = 0; f < F; f++)
    for (let i = 0; i < V; i++)
      for (let c = 0; c < 3; c++) out[(f * V + i) * 3 + c] = decoded[(f * n + map[i]) * 3 + c];
  return out;
}

// ---- gltfpack -------------------------------------------------------------

let gltfpackLib = null, meshopt = null;
async function gltfpackModules() {
  if (!gltfpackLib) {
    gltfpackLib = await import(abs(`${NODE_MODULES}/gltfpack/library.js`));
    meshopt = (await import(abs(`${NODE_MODULES}/meshoptimizer/meshopt_decoder.mjs`))).MeshoptDecoder;
    await meshopt.ready;
  }
  return { pack: gltfpackLib.pack, MeshoptDecoder: meshopt };
}

export function gltfpackVersion() {
  return require(abs(`${NODE_MODULES}/gltfpack/package.json`)).version;
}

function parseGlb(b) {
  if (b.readUInt32LE(0) !== 0x46546c67) throw new Error('gltfpack output is not a GLB');
  const jl = b.readUInt32LE(12);
  const json = JSON.parse(b.toString('utf8', 20, 20 + jl));
  const bin = b.subarray(28 + jl, 28 + jl + b.readUInt32LE(20 + jl));
  return { json, bin };
}

function mat4TRS(n) {
  if (n.matrix) return n.matrix.slice();
  const [tx, ty, tz] = n.translation || [0, 0, 0];
  const [qx, qy, qz, qw] = n.rotation || [0, 0, 0, 1];
  const [sx, sy, sz] = n.scale || [1, 1, 1];
  // column-major, as glTF
  return [
    (1 - 2 * (qy * qy + qz * qz)) * sx, 2 * (qx * qy + qz * qw) * sx, 2 * (qx * qz - qy * qw) * sx, 0,
    2 * (qx * qy - qz * qw) * sy, (1 - 2 * (qx * qx + qz * qz)) * sy, 2 * (qy * qz + qx * qw) * sy, 0,
    2 * (qx * qz + qy * qw) * sz, 2 * (qy * qz - qx * qw) * sz, (1 - 2 * (qx * qx + qy * qy)) * sz, 0,
    tx, ty, tz, 1,
  ];
}

function mul4(a, b) {
  const r = new Array(16).fill(0);
  for (let c = 0; c < 4; c++)
    for (let rr = 0; rr < 4; rr++)
      for (let k = 0; k < 4; k++) r[c * 4 + rr] += a[k * 4 + rr] * b[c * 4 + k];
  return r;
}

// world matrix of the (single) node that holds mesh 0
function meshMatrix(json) {
  const parent = new Map();
  json.nodes.forEach((n, i) => (n.children || []).forEach((c) => parent.set(c, i)));
  let i = json.nodes.findIndex((n) => n.mesh === 0);
  if (i < 0) throw new Error('gltfpack output has no node with the mesh');
  let m = mat4TRS(json.nodes[i]);
  while (parent.has(i)) {
    i = parent.get(i);
    m = mul4(mat4TRS(json.nodes[i]), m);
  }
  return m;
}

const COMPONENT = { 5120: [Int8Array, 127], 5121: [Uint8Array, 255], 5122: [Int16Array, 32767], 5123: [Uint16Array, 65535], 5125: [Uint32Array, 0], 5126: [Float32Array, 0] };

// the 3 components of every element of a VEC3 accessor as floats (normalized
// integers scaled as glTF says; un-normalized integers as they are)
function readVec3(json, views, ai) {
  const a = json.accessors[ai];
  const [T, norm] = COMPONENT[a.componentType];
  const view = views[a.bufferView];
  const stride = json.bufferViews[a.bufferView].byteStride || 3 * T.BYTES_PER_ELEMENT;
  const out = new Float32Array(a.count * 3);
  const dv = new DataView(view.buffer, view.byteOffset, view.byteLength);
  for (let i = 0; i < a.count; i++)
    for (let c = 0; c < 3; c++) {
      const o = (a.byteOffset || 0) + i * stride + c * T.BYTES_PER_ELEMENT;
      let v;
      switch (a.componentType) {
        case 5120: v = dv.getInt8(o); break;
        case 5121: v = dv.getUint8(o); break;
        case 5122: v = dv.getInt16(o, true); break;
        case 5123: v = dv.getUint16(o, true); break;
        case 5125: v = dv.getUint32(o, true); break;
        default: v = dv.getFloat32(o, true);
      }
      out[i * 3 + c] = a.normalized && norm ? Math.max(v / norm, -1) : v;
    }
  return out;
}

export async function gltfpackEncode(anim, triangles, vp, runs = 1) {
  const { pack } = await gltfpackModules();
  const input = morphGlb(anim.vertices, anim.frames, anim.positions, triangles);
  let output = null;
  const iface = { read: () => input, write: (_p, data) => (output = Buffer.from(data)) };
  const r = await bestAsync(runs, () => pack(['-i', 'in.glb', '-o', 'out.glb', '-cc', '-vp', String(vp)], iface));
  return { bytes: output, encodeMs: r.ms, inputBytes: input.length };
}

export async function gltfpackDecode(anim, bytes, runs = 1) {
  const { MeshoptDecoder } = await gltfpackModules();
  const frames = anim.frames;
  const decodeAll = () => {
    const { json, bin } = parseGlb(bytes);
    const views = json.bufferViews.map((v) => {
      const ext = (v.extensions || {}).EXT_meshopt_compression || (v.extensions || {}).KHR_meshopt_compression;
      if (!ext) return bin.subarray(v.byteOffset || 0, (v.byteOffset || 0) + v.byteLength);
      const target = new Uint8Array(ext.count * ext.byteStride);
      const src = bin.subarray(ext.byteOffset || 0, (ext.byteOffset || 0) + ext.byteLength);
      MeshoptDecoder.decodeGltfBuffer(target, ext.count, ext.byteStride, src, ext.mode, ext.filter || 'NONE');
      return target;
    });
    const prim = json.meshes[0].primitives[0];
    if (!prim.targets || prim.targets.length !== frames)
      throw new Error(`gltfpack output has ${prim.targets ? prim.targets.length : 0} morph targets, expected ${frames}`);
    const m = meshMatrix(json);
    const base = readVec3(json, views, prim.attributes.POSITION);
    const n = base.length / 3;
    const out = new Float32Array(frames * n * 3);
    for (let f = 0; f < frames; f++) {
      const d = readVec3(json, views, prim.targets[f].POSITION);
      for (let i = 0; i < n; i++) {
        const x = base[3 * i] + d[3 * i], y = base[3 * i + 1] + d[3 * i + 1], z = base[3 * i + 2] + d[3 * i + 2];
        const o = (f * n + i) * 3;
        out[o] = m[0] * x + m[4] * y + m[8] * z + m[12];
        out[o + 1] = m[1] * x + m[5] * y + m[9] * z + m[13];
        out[o + 2] = m[2] * x + m[6] * y + m[10] * z + m[14];
      }
    }
    return { out, n };
  };
  const r = best(runs, decodeAll);
  return { positions: reorder(anim, r.result.out, r.result.n), decodeMs: r.ms, decodedVertices: r.result.n };
}

// ---- Draco ----------------------------------------------------------------

let draco = null;
async function dracoModules() {
  if (!draco) {
    const d3 = require(abs(`${NODE_MODULES}/draco3d/draco3d.js`));
    draco = { enc: await d3.createEncoderModule({}), dec: await d3.createDecoderModule({}) };
  }
  return draco;
}

export function dracoVersion() {
  return require(abs(`${NODE_MODULES}/draco3d/package.json`)).version;
}

function dracoEncodeMesh(enc, triangles, pos, V, bits) {
  const mesh = new enc.Mesh(), mb = new enc.MeshBuilder(), encoder = new enc.Encoder(), out = new enc.DracoInt8Array();
  mb.AddFacesToMesh(mesh, triangles.length / 3, triangles);
  mb.AddFloatAttributeToMesh(mesh, enc.POSITION, V, 3, pos);
  encoder.SetAttributeQuantization(enc.POSITION, bits);
  encoder.SetSpeedOptions(0, 0); // best compression
  encoder.SetEncodingMethod(enc.MESH_EDGEBREAKER_ENCODING);
  const len = encoder.EncodeMeshToDracoBuffer(mesh, out);
  if (!(len > 0)) throw new Error(`draco: encoding failed (${V} vertices, ${bits} bits, ${pos.length} values, returned ${len})`);
  const bytes = new Uint8Array(len);
  for (let i = 0; i < len; i++) bytes[i] = out.GetValue(i);
  enc.destroy(out);
  enc.destroy(encoder);
  enc.destroy(mb);
  enc.destroy(mesh);
  return bytes;
}

// positions that cost Draco next to nothing: all within 1e-7 * V of the
// origin and one vertex at (1, 1, 1), so that quantisation maps all but one
// to zero. (All-equal positions fail: Draco merges equal values and then
// every triangle is degenerate.)
function connectivityOnlyPositions(V) {
  const pos = new Float32Array(V * 3);
  for (let i = 0; i < V; i++) pos[3 * i] = i * 1e-7;
  pos[0] = pos[1] = pos[2] = 1;
  return pos;
}

// -> { bytes (total as counted above), frameBytes: [Uint8Array per frame], connBytes, encodeMs }
export async function dracoEncode(anim, triangles, bits, runs = 1) {
  const { enc } = await dracoModules();
  const { vertices: V, frames: F, positions: P } = anim;
  const tri = Uint32Array.from(triangles);
  const r = best(runs, () => {
    const frames = [];
    for (let f = 0; f < F; f++) frames.push(dracoEncodeMesh(enc, tri, P.subarray(f * V * 3, (f + 1) * V * 3), V, bits));
    return frames;
  });
  const conn = dracoEncodeMesh(enc, tri, connectivityOnlyPositions(V), V, bits).length;
  const total = r.result.reduce((s, b, f) => s + (f === 0 ? b.length : b.length - conn), 0);
  return { bytes: total, frameBytes: r.result, connBytes: conn, encodeMs: r.ms };
}

// Draco renumbers vertices, and the order can differ between frames (it
// merges vertices whose positions are equal in that frame): frames are
// grouped by their decoded triangle list, and each group matched back on its
// own frames' trajectories
export async function dracoDecode(anim, frameBytes, runs = 1) {
  const { dec } = await dracoModules();
  const { vertices: V, frames: F } = anim;
  const decodeFrame = (decoder, f, withFaces) => {
    const b = frameBytes[f], buf = new dec.DecoderBuffer();
    buf.Init(new Int8Array(b.buffer, b.byteOffset, b.length), b.length);
    const mesh = new dec.Mesh();
    const st = decoder.DecodeBufferToMesh(buf, mesh);
    if (!st.ok()) throw new Error(`draco: frame ${f}: ${st.error_msg()}`);
    const np = mesh.num_points();
    const attr = decoder.GetAttribute(mesh, decoder.GetAttributeId(mesh, dec.POSITION));
    const ptr = dec._malloc(np * 12);
    decoder.GetAttributeDataArrayForAllPoints(mesh, attr, dec.DT_FLOAT32, np * 12, ptr);
    const pos = Float32Array.from(new Float32Array(dec.HEAPF32.buffer, ptr, np * 3));
    dec._free(ptr);
    let faces = null;
    if (withFaces) {
      const fp = dec._malloc(mesh.num_faces() * 12);
      decoder.GetTrianglesUInt32Array(mesh, mesh.num_faces() * 12, fp);
      faces = Uint32Array.from(new Uint32Array(dec.HEAPU32.buffer, fp, mesh.num_faces() * 3));
      dec._free(fp);
    }
    dec.destroy(mesh);
    dec.destroy(buf);
    return { pos, np, faces };
  };
  // timed: bytes to every frame's float positions (and frame 0's triangles, which a player needs once)
  const r = best(runs, () => {
    const decoder = new dec.Decoder();
    const frames = [];
    for (let f = 0; f < F; f++) frames.push(decodeFrame(decoder, f, f === 0).pos);
    dec.destroy(decoder);
    return frames;
  });
  // untimed: group the frames by vertex order and match each group back
  const decoder = new dec.Decoder(), groups = new Map();
  for (let f = 0; f < F; f++) {
    const { np, faces } = decodeFrame(decoder, f, true);
    const key = `${np}:${createHash('sha1').update(faces).digest('hex')}`;
    if (!groups.has(key)) groups.set(key, { np, frames: [] });
    groups.get(key).frames.push(f);
  }
  dec.destroy(decoder);
  const out = new Float32Array(F * V * 3);
  for (const { np, frames } of groups.values()) {
    const sub = { vertices: V, frames: frames.length, positions: new Float32Array(frames.length * V * 3) };
    const dsub = new Float32Array(frames.length * np * 3);
    frames.forEach((f, k) => {
      sub.positions.set(anim.positions.subarray(f * V * 3, (f + 1) * V * 3), k * V * 3);
      dsub.set(r.result[f], k * np * 3);
    });
    const map = matchVertices(sub, dsub, np);
    frames.forEach((f, k) => {
      for (let i = 0; i < V; i++)
        for (let c = 0; c < 3; c++) out[(f * V + i) * 3 + c] = dsub[(k * np + map[i]) * 3 + c];
    });
  }
  return { positions: out, decodeMs: r.ms, decodedVertices: r.result[0].length / 3, vertexOrders: groups.size };
}

// ---- naive ----------------------------------------------------------------

function putVarint(arr, v) {
  while (v >= 128) {
    arr.push((v & 127) | 128);
    v = Math.floor(v / 128);
  }
  arr.push(v);
}

export function naiveEncode(anim, triangles, bits, runs = 1) {
  const { vertices: V, frames: F, positions: P } = anim;
  const r = best(runs, () => {
    const min = [Infinity, Infinity, Infinity], max = [-Infinity, -Infinity, -Infinity];
    for (let i = 0; i < P.length; i++) {
      min[i % 3] = Math.min(min[i % 3], P[i]);
      max[i % 3] = Math.max(max[i % 3], P[i]);
    }
    const L = 2 ** bits - 1;
    const head = Buffer.alloc(40);
    [V, F, bits, triangles.length / 3].forEach((v, i) => head.writeUInt32LE(v, 4 * i));
    for (let c = 0; c < 3; c++) head.writeFloatLE(min[c], 16 + 4 * c), head.writeFloatLE(max[c], 28 + 4 * c);
    const q = new Int32Array(V * 3), prev = new Int32Array(V * 3), body = [];
    for (let f = 0; f < F; f++) {
      for (let i = 0; i < V * 3; i++) {
        const c = i % 3, e = max[c] - min[c];
        q[i] = e > 0 ? Math.round(((P[f * V * 3 + i] - min[c]) / e) * L) : 0;
        const d = q[i] - prev[i];
        putVarint(body, d >= 0 ? 2 * d : -2 * d - 1);
      }
      prev.set(q);
    }
    const tri = Buffer.from(Uint32Array.from(triangles).buffer);
    return gzipSync(Buffer.concat([head, tri, Buffer.from(body)]), { level: 9 });
  });
  return { bytes: r.result, encodeMs: r.ms };
}

export function naiveDecode(anim, bytes, runs = 1) {
  const r = best(runs, () => {
    const b = gunzipSync(bytes);
    const V = b.readUInt32LE(0), F = b.readUInt32LE(4), bits = b.readUInt32LE(8), T = b.readUInt32LE(12);
    const min = [0, 1, 2].map((c) => b.readFloatLE(16 + 4 * c)), max = [0, 1, 2].map((c) => b.readFloatLE(28 + 4 * c));
    const scale = min.map((m, c) => (max[c] - m) / (2 ** bits - 1));
    const out = new Float32Array(F * V * 3), q = new Int32Array(V * 3);
    let o = 40 + T * 12;
    for (let f = 0; f < F; f++)
      for (let i = 0; i < V * 3; i++) {
        let v = 0, s = 1, byte;
        do {
          byte = b[o++];
          v += (byte & 127) * s;
          s *= 128;
        } while (byte & 128);
        q[i] += v & 1 ? -(v + 1) / 2 : v / 2;
        out[f * V * 3 + i] = min[i % 3] + q[i] * scale[i % 3];
      }
    return out;
  });
  return { positions: r.result, decodeMs: r.ms };
}
