// Errors: DMCError carries the decoder's status name and sentence; misuse of
// the API is refused with a DMCError (or a TypeError for non-bytes), never
// a crash or a wrong answer.
import assert from 'node:assert/strict';
import { test } from 'node:test';
import { createDecoder, DMCError, STATUS } from '../../js/dist/index.mjs';
import { crc32, manifest, vector } from './helpers.mjs';

const isStatus = (status, pattern) => (e) =>
  e instanceof DMCError && e instanceof Error && e.name === 'DMCError' && e.status === status &&
  e.code === STATUS[status] && e.message.startsWith(status + ': ') && (!pattern || pattern.test(e.message));

test('STATUS has the numbers of include/dmc.h', () => {
  assert.deepEqual(Object.entries(STATUS), [
    ['DMC_OK', 0], ['DMC_ERROR_INVALID_ARGUMENT', 1], ['DMC_ERROR_OUT_OF_MEMORY', 2], ['DMC_ERROR_IO', 3],
    ['DMC_ERROR_FORMAT', 4], ['DMC_ERROR_TRUNCATED', 5], ['DMC_ERROR_BAD_DATA', 6], ['DMC_ERROR_MISMATCH', 7],
    ['DMC_ERROR_TOO_LARGE', 8], ['DMC_ERROR_UNSUPPORTED', 9],
  ]);
});

test('each invalid vector: its status name and what was wrong, in the message', async () => {
  const decoder = await createDecoder();
  for (const v of manifest.invalid)
    assert.throws(() => decoder.decode(vector(v.file)), isStatus(v.status, new RegExp(v.message_contains)), v.file);
});

test('a decode error leaves the decoder usable', async () => {
  const decoder = await createDecoder();
  const good = manifest.valid[0];
  for (const v of manifest.invalid) {
    assert.throws(() => decoder.decode(vector(v.file)));
    const a = decoder.decode(vector(good.file));
    assert.equal(a.frameCount, good.frame_count);
    a.dispose();
  }
});

test('bytes with 3 MB of garbage after a valid file (copied in 1 MB pieces)', async () => {
  const decoder = await createDecoder();
  const good = vector(manifest.valid[0].file);
  const big = new Uint8Array(good.length + 3 * 1024 * 1024);
  big.set(good);
  assert.throws(() => decoder.decode(big), isStatus('DMC_ERROR_FORMAT', /bytes after the last segment/));
});

test('not bytes: TypeError', async () => {
  const decoder = await createDecoder();
  for (const bad of ['abc', 42, null, undefined, {}, [1, 2, 3]])
    assert.throws(() => decoder.decode(bad), TypeError);
  // each message names the method called, not one it calls
  assert.throws(() => decoder.decode('hello'), { name: 'TypeError', message: /^decode: expected bytes \(Uint8Array, ArrayBuffer or a view\), got string$/ });
  assert.throws(() => decoder.push('abc'), { name: 'TypeError', message: /^push: expected bytes .*, got string$/ });
  await assert.rejects(async () => { for await (const e of decoder.stream(42)) void e; }, TypeError);
  await assert.rejects(async () => { for await (const e of decoder.stream((async function* () { yield 'x'; })())) void e; }, TypeError);
});

test('positionsAt: frames out of range, wrong arrays, released segments, disposed animations', async () => {
  const decoder = await createDecoder();
  const v = manifest.valid.find((x) => x.segment_count > 1);
  const a = decoder.decode(vector(v.file));
  for (const frame of [-1, 0.5, a.frameCount, NaN, Infinity, '1'])
    assert.throws(() => a.positionsAt(frame), isStatus('DMC_ERROR_INVALID_ARGUMENT', /frame/), String(frame));
  assert.throws(() => a.positionsAt(0, new Float64Array(a.vertexCount * 3)), isStatus('DMC_ERROR_INVALID_ARGUMENT', /Float32Array/));
  assert.throws(() => a.positionsAt(0, new Float32Array(a.vertexCount * 3 - 1)), isStatus('DMC_ERROR_INVALID_ARGUMENT'));
  assert.equal(a.positionsAt(0, new Float32Array(a.vertexCount * 3 + 5)).length, a.vertexCount * 3 + 5);
  a.releaseSegment(0);
  assert.equal(a.segments[0].released, true);
  assert.equal(a.segments[0].mean.length, 3 * a.segments[0].frameCount); // the JS copy stays
  assert.throws(() => a.positionsAt(0), isStatus('DMC_ERROR_INVALID_ARGUMENT', /not decoded \(or released\)/));
  assert.equal(a.positionsAt(a.frameCount - 1).length, a.vertexCount * 3); // other segments still there
  a.dispose();
  a.dispose(); // idempotent
  assert.throws(() => a.positionsAt(a.frameCount - 1), isStatus('DMC_ERROR_INVALID_ARGUMENT', /disposed/));
  a.releaseSegment(1); // a no-op once disposed
});

test('push()/end()/begin() misuse, createDecoder options', async () => {
  const decoder = await createDecoder();
  const v = manifest.valid[0];
  decoder.push(vector(v.file));
  const [end] = decoder.end();
  assert.equal(end.type, 'end');
  end.animation.dispose();
  // end() with nothing pushed: an empty file
  assert.throws(() => decoder.end(), isStatus('DMC_ERROR_TRUNCATED', /ends early/));
  // begin() while a push stream is open
  decoder.push(vector(v.file).subarray(0, 10));
  assert.throws(() => decoder.begin({ originalOrder: true }), isStatus('DMC_ERROR_INVALID_ARGUMENT', /push stream is open/));
  assert.throws(() => decoder.end(), isStatus('DMC_ERROR_TRUNCATED')); // 10 bytes; the stream is closed
  // begin()'s options apply to the next push stream only
  const k = manifest.valid.find((x) => x.has_original_order);
  decoder.begin({ originalOrder: true }).push(vector(k.file));
  const [e1] = decoder.end();
  assert.equal(e1.animation.originalOrder, true);
  decoder.push(vector(k.file));
  const [e2] = decoder.end();
  assert.equal(e2.animation.originalOrder, false);
  await assert.rejects(createDecoder({ simd: 'yes' }), isStatus('DMC_ERROR_INVALID_ARGUMENT', /simd/));
});

test('frames decoded before a stream error stay available', async () => {
  const decoder = await createDecoder();
  const v = manifest.invalid.find((x) => x.status === 'DMC_ERROR_TRUNCATED' && x.segments_before_error > 0);
  let animation = null;
  await assert.rejects(async () => {
    for await (const ev of decoder.stream([vector(v.file)])) animation = ev.animation;
  }, isStatus('DMC_ERROR_TRUNCATED'));
  assert.equal(animation.segments.length, v.segments_before_error);
  assert.equal(animation.positionsAt(0).length, animation.vertexCount * 3);
  animation.dispose();
});

test('push(): events completed before an error in the same chunk come with the error', async () => {
  const decoder = await createDecoder();
  const v = manifest.invalid.find((x) => x.file === 'trailing_bytes.dmc');
  try {
    decoder.push(vector(v.file));
    decoder.end();
    assert.fail('no error');
  } catch (e) {
    assert.equal(e.status, 'DMC_ERROR_FORMAT');
    assert.deepEqual(e.events.map((x) => x.type), ['header', ...Array(v.segments_before_error).fill('segment')]);
    const a = e.events[0].animation;
    assert.equal(a.positionsAt(a.frameCount - 1).length, a.vertexCount * 3);
    a.dispose();
  }
});

test('stream() reads a Blob', async () => {
  const decoder = await createDecoder();
  const v = manifest.valid[0];
  let last = null;
  for await (const ev of decoder.stream(new Blob([vector(v.file)]))) last = ev;
  assert.equal(last.type, 'end');
  assert.equal(last.animation.frameCount, v.frame_count);
  last.animation.dispose();
});

// The file with its CONN chunk padded by `padding` bytes of `fill` (zero
// bytes are legal and decode as degenerate triangles, about 110 bytes of
// decoder state each; 0xFF bytes make the stream fail soon after the real
// triangles) and HEAD claiming the most triangles FORMAT.md's rule 1 lets
// them pay for, 64 (n + 16). CRCs recomputed.
function paddedConnectivity(file, padding, fill = 0) {
  const u32 = (b, o) => new DataView(b.buffer, b.byteOffset).getUint32(o, true);
  const parts = [file.subarray(0, 8)];
  for (let off = 8; off + 12 <= file.length;) {
    const len = u32(file, off + 4), tag = String.fromCharCode(...file.subarray(off, off + 4));
    const grow = tag === 'CONN' ? padding : 0;
    const chunk = new Uint8Array(12 + len + grow);
    chunk.set(file.subarray(off, off + 8 + len));
    chunk.fill(fill, 8 + len, 8 + len + grow);
    const view = new DataView(chunk.buffer);
    view.setUint32(4, len + grow, true);
    if (tag === 'HEAD') {
      const conn = off + 12 + len; // CONN follows HEAD
      view.setUint32(8 + 4, Math.min(64 * (u32(file, conn + 4) + padding + 16), 2 ** 27), true);
    }
    view.setUint32(8 + len + grow, crc32(chunk.subarray(0, 8 + len + grow)), true);
    parts.push(chunk);
    off += 12 + len;
  }
  return Buffer.concat(parts);
}

test('maxMemory: a file that needs more is refused before the memory is taken', async () => {
  assert.equal((await createDecoder()).maxMemory, 512 * 1024 * 1024);
  assert.equal((await createDecoder({ maxMemory: Infinity })).maxMemory, Infinity);
  for (const bad of [0, -1, 1.5, '1e6', NaN, 2 ** 33])
    await assert.rejects(createDecoder({ maxMemory: bad }), isStatus('DMC_ERROR_INVALID_ARGUMENT', /maxMemory/), String(bad));
  // 64 KB of zero padding pays for 4.2 million claimed triangles, which
  // really decode (about 470 MB of state and triangle list); under a 16 MB
  // cap the instance stays small: the cap counts live blocks, and the
  // blocks that doubling frees are too small to reuse, so the heap ends
  // about 19 MB above its start
  const bomb = paddedConnectivity(vector(manifest.valid[0].file), 65536);
  const capped = await createDecoder({ maxMemory: 16 * 1024 * 1024 });
  const before = capped.memoryBytes;
  assert.throws(() => capped.decode(bomb),
    isStatus('DMC_ERROR_TOO_LARGE', /the file needs more than the memory limit of 16777216 bytes \(out of memory for the connectivity coder after \d+ triangles\)/));
  assert.ok(capped.memoryBytes <= before + 20 * 1024 * 1024, `${before} -> ${capped.memoryBytes}`);
  // a lying count costs what the bytes decode: 4.2 million triangles
  // claimed, 102 decoded before the 0xFF bytes fail, and the wasm memory
  // does not grow past its first 4 MB (it used to grow by the 50 MB
  // triangle list for the claim before a triangle decoded)
  const liar = paddedConnectivity(vector(manifest.valid[0].file), 65536, 0xff);
  const fresh = await createDecoder();
  const start = fresh.memoryBytes;
  assert.throws(() => fresh.decode(liar), isStatus('DMC_ERROR_FORMAT', /connectivity chunk is corrupt \(after 102 of 4196928 triangles\)/));
  assert.equal(fresh.memoryBytes, start);
  // and the decoder still decodes what fits
  const good = manifest.valid[0];
  const a = capped.decode(vector(good.file));
  assert.equal(a.frameCount, good.frame_count);
  a.dispose();
});
