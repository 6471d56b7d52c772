// tools.test.mjs - the benchmark's own tools (tests/bench/*.mjs): the file
// readers and writers, the morph-target GLB, the naive codec, the vertex
// matching, reading rates off RD curves, the SVG plot; and, when `make bench`
// has installed them into build/bench/node, gltfpack and Draco round trips.
// Run by tests/run.sh (node --test).
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { existsSync, mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { readPC2, writePC2 } from './anim_io.mjs';
import { morphGlb } from './pc2_to_morph_glb.mjs';
import { matchVertices, naiveEncode, naiveDecode } from './peers.mjs';
import { rateAt } from './rd.mjs';
import { svgPlot } from './svgplot.mjs';

// a small animated grid: V = n * n vertices, F frames of a travelling wave
function wave(n = 12, F = 7) {
  const V = n * n, positions = new Float32Array(F * V * 3), tri = [];
  for (let f = 0; f < F; f++)
    for (let y = 0; y < n; y++)
      for (let x = 0; x < n; x++) {
        const o = (f * V + y * n + x) * 3;
        positions[o] = x / (n - 1) + 0.01 * f;
        positions[o + 1] = y / (n - 1);
        positions[o + 2] = 0.2 * Math.sin(x * 0.7 + f * 0.5) * Math.cos(y * 0.3);
      }
  for (let y = 0; y + 1 < n; y++)
    for (let x = 0; x + 1 < n; x++) {
      const i = y * n + x;
      tri.push(i, i + 1, i + n, i + 1, i + n + 1, i + n);
    }
  return { vertices: V, frames: F, positions, triangles: Uint32Array.from(tri) };
}

const maxErr = (a, b) => a.reduce((m, v, i) => Math.max(m, Math.abs(v - b[i])), 0);

test('PC2 written and read back unchanged', () => {
  const dir = mkdtempSync(join(tmpdir(), 'dmc-bench-'));
  try {
    const a = wave();
    writePC2(join(dir, 'a.pc2'), a.vertices, a.frames, a.positions);
    const b = readPC2(join(dir, 'a.pc2'));
    assert.equal(b.vertices, a.vertices);
    assert.equal(b.frames, a.frames);
    assert.deepEqual(b.positions, a.positions);
  } finally {
    rmSync(dir, { recursive: true });
  }
});

test('morph GLB: base + target f is frame f, one STEP weight per frame', () => {
  const a = wave();
  const glb = morphGlb(a.vertices, a.frames, a.positions, a.triangles, { fps: 25 });
  assert.equal(glb.readUInt32LE(0), 0x46546c67);
  assert.equal(glb.readUInt32LE(8), glb.length);
  const jl = glb.readUInt32LE(12);
  const json = JSON.parse(glb.toString('utf8', 20, 20 + jl));
  const bin = glb.subarray(28 + jl);
  const acc = (i, T) => {
    const a2 = json.accessors[i], v = json.bufferViews[a2.bufferView];
    return new T(bin.buffer.slice(bin.byteOffset + v.byteOffset, bin.byteOffset + v.byteOffset + v.byteLength));
  };
  const prim = json.meshes[0].primitives[0];
  assert.equal(prim.targets.length, a.frames);
  assert.deepEqual(acc(prim.indices, Uint32Array), a.triangles);
  const base = acc(prim.attributes.POSITION, Float32Array);
  for (let f = 0; f < a.frames; f++) {
    const d = acc(prim.targets[f].POSITION, Float32Array);
    const frame = a.positions.subarray(f * a.vertices * 3, (f + 1) * a.vertices * 3);
    assert.ok(maxErr(base.map((b, i) => b + d[i]), frame) < 1e-6, `frame ${f}`);
  }
  const s = json.animations[0].samplers[0];
  assert.equal(s.interpolation, 'STEP');
  const times = acc(s.input, Float32Array), w = acc(s.output, Float32Array);
  assert.ok(Math.abs(times[3] - 3 / 25) < 1e-7);
  for (let f = 0; f < a.frames; f++)
    for (let t = 0; t < a.frames; t++) assert.equal(w[f * a.frames + t], f === t ? 1 : 0);
});

test('naive codec: every coordinate within half a quantisation step', () => {
  const a = wave();
  for (const bits of [8, 12, 16]) {
    const { bytes } = naiveEncode(a, a.triangles, bits);
    const { positions } = naiveDecode(a, bytes);
    let err = 0;
    for (let c = 0; c < 3; c++) {
      let lo = Infinity, hi = -Infinity;
      for (let i = c; i < a.positions.length; i += 3) (lo = Math.min(lo, a.positions[i])), (hi = Math.max(hi, a.positions[i]));
      const step = (hi - lo) / (2 ** bits - 1);
      for (let i = c; i < a.positions.length; i += 3) err = Math.max(err, Math.abs(positions[i] - a.positions[i]) / step);
    }
    assert.ok(err <= 0.51, `${bits} bits: ${err} steps`); // + float32 rounding of the output
  }
});

test('matchVertices undoes a renumbering of slightly perturbed vertices', () => {
  const a = wave(), V = a.vertices, F = a.frames;
  const perm = Array.from({ length: V }, (_, i) => i);
  for (let i = V - 1; i > 0; i--) {
    const j = (i * 7919 + 13) % (i + 1);
    [perm[i], perm[j]] = [perm[j], perm[i]];
  }
  const dec = new Float32Array(F * V * 3);
  for (let f = 0; f < F; f++)
    for (let i = 0; i < V; i++)
      for (let c = 0; c < 3; c++) dec[(f * V + perm[i]) * 3 + c] = a.positions[(f * V + i) * 3 + c] + 1e-4 * Math.sin(i + c + f);
  assert.deepEqual(Array.from(matchVertices(a, dec, V)), perm);
});

test('rateAt interpolates in log-rate and does not extrapolate far', () => {
  const pts = [{ bpfv: 1, sted: 0.04 }, { bpfv: 4, sted: 0.01 }, { bpfv: 3, sted: 0.05 }];
  assert.ok(Math.abs(rateAt(pts, 0.02) - 2) < 1e-12); // halfway in log-STED -> halfway in log-rate
  assert.equal(rateAt(pts, 0.04), 1);
  assert.equal(rateAt(pts, 0.005), null);
  assert.equal(rateAt(pts, 0.08), null);
  assert.ok(rateAt(pts, 0.0098) > 4); // within 5% beyond the end: the last segment extended
});

test('svgPlot draws one line and legend entry per series', () => {
  const svg = svgPlot({ title: 'a < b', xLabel: 'x', yLabel: 'y', series: [{ name: 'one', points: [[1, 0.1], [2, 0.05]] }, { name: 'two', points: [[10, 0.2], [20, 0.02]] }] });
  assert.match(svg, /^<svg /);
  assert.equal((svg.match(/<polyline /g) || []).length, 2);
  assert.match(svg, /a &lt; b/);
  assert.match(svg, />two</);
});

const NODE_MODULES = 'build/bench/node/node_modules';
const havePeers = existsSync(`${NODE_MODULES}/gltfpack/library.js`) && existsSync(`${NODE_MODULES}/draco3d/draco3d.js`);

test('gltfpack round trip: -vp 16 positions within its quantisation step', { skip: !havePeers && 'peers not installed (make bench installs them)' }, async () => {
  const { gltfpackEncode, gltfpackDecode } = await import('./peers.mjs');
  const a = wave();
  const e = await gltfpackEncode(a, a.triangles, 16);
  const d = await gltfpackDecode(a, e.bytes);
  // 16 bits over the extent (about 1.1) of the whole animation
  assert.ok(maxErr(d.positions, a.positions) < 2e-4, `max error ${maxErr(d.positions, a.positions)}`);
  const e10 = await gltfpackEncode(a, a.triangles, 10);
  assert.ok(e10.bytes.length < e.bytes.length);
});

test('Draco round trip: 14 bits within the quantisation step, connectivity counted once', { skip: !havePeers && 'peers not installed (make bench installs them)' }, async () => {
  const { dracoEncode, dracoDecode } = await import('./peers.mjs');
  const a = wave();
  const e = await dracoEncode(a, a.triangles, 14);
  assert.equal(e.bytes, e.frameBytes.reduce((s, b) => s + b.length, 0) - (a.frames - 1) * e.connBytes);
  assert.ok(e.connBytes > 0 && e.connBytes < e.frameBytes[0].length);
  const d = await dracoDecode(a, e.frameBytes);
  assert.ok(maxErr(d.positions, a.positions) < 1e-4, `max error ${maxErr(d.positions, a.positions)}`);
});
