// The committed test vectors through the wasm decoder (scalar and SIMD
// builds): the same hashes as the native decoder (tests/unit/test_vectors.c
// checks the native side against the same manifest), the same errors.
import assert from 'node:assert/strict';
import { test } from 'node:test';
import { createDecoder, build, simdSupported, DMCError, STATUS } from '../../js/dist/index.mjs';
import { manifest, vector, sha256, describe, expected } from './helpers.mjs';

const builds = [false];
if (build.simd && simdSupported()) builds.push(true);

test('the manifest covers multi-segment, PERM, B = 0, one frame, and errors', () => {
  assert.equal(manifest.hash, 'sha256');
  assert.ok(manifest.valid.some((v) => v.segment_count > 1));
  assert.ok(manifest.valid.some((v) => v.has_original_order));
  assert.ok(manifest.valid.some((v) => v.segments[0].basis_count === 0));
  assert.ok(manifest.valid.some((v) => v.frame_count === 1));
  assert.ok(manifest.invalid.length >= 6);
});

for (const simd of builds) {
  const name = simd ? 'simd' : 'scalar';

  test(`${name}: valid vectors decode to the manifest's hashes`, async () => {
    const decoder = await createDecoder({ simd });
    assert.equal(decoder.simd, simd);
    for (const v of manifest.valid) {
      const bytes = vector(v.file);
      assert.equal(bytes.length, v.size, v.file);
      const a = decoder.decode(bytes);
      assert.equal(a.complete, true);
      assert.equal(a.framesDecoded, a.frameCount);
      assert.deepEqual(describe(a), expected(v), v.file);
      assert.equal(sha256(a.allPositions()), v.positions_sha256, `${v.file}: positions`);
      // frame by frame, into a caller's array, equals the whole
      const frame = new Float32Array(a.vertexCount * 3), whole = a.allPositions();
      for (let f = 0; f < a.frameCount; f++) {
        assert.equal(a.positionsAt(f, frame), frame);
        assert.deepEqual(frame, whole.subarray(f * frame.length, (f + 1) * frame.length));
      }
      a.dispose();
      // the input's vertex order
      const o = decoder.decode(bytes, { originalOrder: true });
      assert.equal(o.originalOrder, v.has_original_order);
      assert.equal(sha256(o.allPositions()), v.positions_original_order_sha256, `${v.file}: input order`);
      if (o.originalIndex) {
        const mapped = a.indices.map((i) => o.originalIndex[i]);
        assert.deepEqual(o.indices, mapped);
      }
      o.dispose();
    }
  });

  test(`${name}: invalid vectors fail with the manifest's status and message`, async () => {
    const decoder = await createDecoder({ simd });
    for (const v of manifest.invalid) {
      assert.throws(() => decoder.decode(vector(v.file)), (e) => {
        assert.ok(e instanceof DMCError && e instanceof Error, v.file);
        assert.equal(e.status, v.status, v.file);
        assert.equal(e.code, STATUS[v.status]);
        // (native.test.mjs checks the sentence against today's native decoder, to the letter)
        assert.ok(e.detail.includes(v.message_contains), `${v.file}: ${e.detail}`);
        assert.equal(e.message, `${v.status}: ${e.detail}`);
        return true;
      });
    }
  });
}

test('the SIMD build is what createDecoder() picks by default where the engine has SIMD', async () => {
  const d = await createDecoder();
  assert.equal(d.simd, build.simdByDefault && simdSupported());
});
