// Shared by the JS suites (node:test, run by tests/run.sh through
// `node --test --test-reporter=tap`). Paths are relative to this file, so
// the suites run from any directory.
import { createHash } from 'node:crypto';
import { existsSync, readFileSync } from 'node:fs';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';

export const ROOT = join(dirname(fileURLToPath(import.meta.url)), '..', '..');
export const VECTORS = join(ROOT, 'tests', 'vectors');
export const DIST = join(ROOT, 'js', 'dist');
export const OUT = resolve(ROOT, process.env.OUT || 'build/release');
export const SHARED = process.env.DMC_SHARED_DATA || join(ROOT, '..', 'shared', 'data');

export const manifest = JSON.parse(readFileSync(join(VECTORS, 'manifest.json'), 'utf8'));

export function vector(name) {
  return new Uint8Array(readFileSync(join(VECTORS, name)));
}

export function haveShared(rel) {
  return existsSync(join(SHARED, rel));
}

// SHA-256 of a typed array's bytes (little-endian on every host this runs on)
export function sha256(...arrays) {
  const h = createHash('sha256');
  for (const a of arrays) h.update(new Uint8Array(a.buffer, a.byteOffset, a.byteLength));
  return h.digest('hex');
}

// A small deterministic generator (xorshift32), so failures reproduce.
export function random(seed = 0x9e3779b9) {
  let s = seed >>> 0 || 1;
  return (n) => {
    s ^= s << 13; s >>>= 0;
    s ^= s >>> 17;
    s ^= s << 5; s >>>= 0;
    return s % n;
  };
}

// Splits bytes into pieces of 1..max bytes.
export function split(bytes, max, rnd) {
  const out = [];
  for (let at = 0; at < bytes.length;) {
    const n = Math.min(bytes.length - at, 1 + rnd(max));
    out.push(bytes.subarray(at, at + n));
    at += n;
  }
  return out;
}

// The chunks of a .dmc file: [{tag, start, end}] (docs/FORMAT.md: 8-byte
// signature, then tag, u32 length, payload, u32 CRC).
export function chunks(bytes) {
  const dv = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength), out = [];
  for (let at = 8; at + 12 <= bytes.length;) {
    const tag = String.fromCharCode(...bytes.subarray(at, at + 4));
    const end = at + 12 + dv.getUint32(at + 4, true);
    out.push({ tag, start: at, end });
    at = end;
  }
  return out;
}

// Everything the manifest records about one decoded file.
export function describe(animation) {
  const segments = animation.segments.map((s) => ({
    first_frame: s.firstFrame, frame_count: s.frameCount, basis_count: s.basisCount,
    // FAMC segments: the positions (tests/vectors/vectors.h)
    sha256: s.positions ? sha256(s.positions) : sha256(s.mean, s.basis, s.features),
  }));
  return {
    vertex_count: animation.vertexCount,
    triangle_count: animation.triangleCount,
    frame_count: animation.frameCount,
    segment_count: animation.segmentCount,
    anchor_count: animation.anchorCount,
    fps: animation.fps,
    start_frame: animation.startFrame,
    sampling: animation.sampling,
    has_original_order: animation.hasOriginalOrder,
    triangles_sha256: sha256(animation.indices),
    original_index_sha256: animation.originalIndex ? sha256(animation.originalIndex) : null,
    vertex_map_sha256: animation.vertexMap ? vertexMapHash(animation.vertexMap) : null,
    segments,
  };
}

// The vmap chunk's decoded map, hashed as tests/vectors/vectors.h does.
export function vertexMapHash(m) {
  const head = new Uint32Array([m.vertexCount, m.originalOrder ? 1 : 0]);
  return m.uvs ? sha256(head, m.source, m.indices, m.uvs) : sha256(head, m.source, m.indices);
}

// The manifest entry without the fields describe() does not produce (the
// error against the source is checked natively: tests/unit/test_vectors.c).
export function expected(entry) {
  const {
    file, description, size, positions_sha256, positions_original_order_sha256,
    source, max_error, max_error_bound, ...rest
  } = entry;
  return rest;
}

// What a page may fetch from the package's default entry to decode (its JS
// and one wasm file, each gzip -9), bytes: held by tests/js/sizes.test.mjs
// and, as Chromium fetches it, tests/browser/payload.test.mjs. About 2% above
// what it measured (docs/WASM.md's size table: 39,940 B without SIMD, after
// dmc_fail's own formatter took musl's printf out; 40,619 B since FAMC mode,
// whose decoder went into a module of its own, the JS switching to it, and
// wasm-opt --converge took 0.25 KB back; 38,813 B after issue 25's item 4:
// no qsort, wasm/malloc.c, --flatten --rereloop, bulk memory in the SIMD
// build; 37,812 B after issue 25's item 5: terser renames the loader's
// internal properties, the Cholesky has one dense kernel and solves its
// diagonal blocks forward a row at a time, one more wasm-opt -Oz; 36,943 B
// with format 5.0's patches left to the whole decoder's module and the
// CRC-32 table made per call), about 2% above it, so that a growth is
// seen; raise it on purpose only.
// Issue 25's goal is 30 KB (30,720 B), which the wasm alone exceeds
// (docs/WASM.md, "What a page fetches").
export const PAYLOAD_BUDGET = 37700;
// the default entry's JS alone (index.mjs: 6,183 B with the switch to the
// FAMC module, 5,368 B minified by terser), and the single-file entries
// (136,731 B with the FAMC module inside: 136,798 B the classic script),
// each about 2% above what it measured
export const LOADER_BUDGET = 5480;
export const EMBEDDED_BUDGET = 139500;
// the FAMC module (dmc_decoder_famc.wasm, gzip -9), the whole decoder,
// which the default entry fetches only for a FAMC file or one with patches:
// 40,610 B measured, then 41,338 B with format 5.0's patches, a small
// margin above
export const FAMC_BUDGET = 42100;

// CRC-32 (ISO-HDLC) of bytes: the chunks' checksum (FORMAT.md), and PNG's
export function crc32(bytes) {
  let c = ~0;
  for (const b of bytes) {
    c ^= b;
    for (let k = 0; k < 8; k++) c = (c >>> 1) ^ (0xedb88320 & -(c & 1));
  }
  return ~c >>> 0;
}
