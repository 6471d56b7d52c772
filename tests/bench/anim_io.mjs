// anim_io.mjs - the few animation file formats the benchmark scripts read
// and write in Node: PC2 point caches (docs/FORMAT.md of the shared data:
// 32-byte header '<12siiffi', then frames x vertices x 3 float32 LE) and the
// triangles of an OBJ. No dependency; used by tests/bench/*.mjs.
import { readFileSync, writeFileSync } from 'node:fs';

// readPC2(path) -> { vertices, frames, start, rate, positions: Float32Array(frames * vertices * 3) }
export function readPC2(path) {
  const b = readFileSync(path);
  if (b.length < 32 || b.toString('latin1', 0, 11) !== 'POINTCACHE2')
    throw new Error(`${path}: not a PC2 file (no POINTCACHE2 header)`);
  const vertices = b.readInt32LE(16), frames = b.readInt32LE(28);
  const n = vertices * frames * 3;
  if (vertices <= 0 || frames <= 0 || b.length < 32 + n * 4)
    throw new Error(`${path}: PC2 header says ${vertices} vertices x ${frames} frames, file has ${b.length} bytes`);
  // copy: the file's float data need not be 4-byte aligned in the Buffer pool
  const positions = new Float32Array(n);
  new Uint8Array(positions.buffer).set(b.subarray(32, 32 + n * 4));
  return { vertices, frames, start: b.readFloatLE(20), rate: b.readFloatLE(24), positions };
}

// writePC2(path, vertices, frames, positions) (positions: frames x vertices x 3 floats)
export function writePC2(path, vertices, frames, positions) {
  const head = Buffer.alloc(32);
  head.write('POINTCACHE2\0', 0, 'latin1');
  head.writeInt32LE(1, 12);
  head.writeInt32LE(vertices, 16);
  head.writeFloatLE(0, 20);
  head.writeFloatLE(1, 24);
  head.writeInt32LE(frames, 28);
  const f32 = positions instanceof Float32Array ? positions : Float32Array.from(positions);
  writeFileSync(path, Buffer.concat([head, Buffer.from(f32.buffer, f32.byteOffset, frames * vertices * 12)]));
}

// readObjTriangles(path) -> Uint32Array of 0-based indices, 3 per triangle
// (polygons are split into fans; "f a/b/c" keeps the position index)
export function readObjTriangles(path) {
  const out = [];
  for (const line of readFileSync(path, 'utf8').split('\n')) {
    if (!line.startsWith('f ')) continue;
    const idx = line.trim().split(/\s+/).slice(1).map((t) => parseInt(t, 10) - 1);
    for (let i = 1; i + 1 < idx.length; i++) out.push(idx[0], idx[i], idx[i + 1]);
  }
  return Uint32Array.from(out);
}
