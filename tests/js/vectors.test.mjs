// The committed test vectors through the wasm decoder (scalar and SIMD
// builds; FAMC files through the FAMC module): the same hashes as the
// native decoder (tests/unit/test_vectors.c checks the native side against
// the same manifest), the same errors. The default modules refuse FAMC
// files by themselves; the package switches to the FAMC module.
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import { join } from 'node:path';
import { test } from 'node:test';
import { createDecoder, build, simdSupported, DMCError, STATUS } from '../../js/dist/index.mjs';
import { DIST, manifest, vector, sha256, describe, expected } from './helpers.mjs';

const isFamc = (v) => v.file.startsWith('famc');

const builds = [false];
if (build.simd && simdSupported()) builds.push(true);

test('the manifest covers multi-segment, PERM, B = 0, one frame, and errors', () => {
  assert.equal(manifest.hash, 'sha256');
  assert.ok(manifest.valid.some((v) => v.segment_count > 1));
  assert.ok(manifest.valid.some((v) => v.has_original_order));
  assert.ok(manifest.valid.some((v) => v.segments[0].basis_count === 0));
  assert.ok(manifest.valid.some((v) => v.frame_count === 1));
  assert.ok(manifest.invalid.length >= 6);
  assert.ok(manifest.valid.filter(isFamc).length >= 2 && manifest.invalid.filter(isFamc).length >= 4, 'FAMC vectors');
});

for (const simd of builds) {
  const name = simd ? 'simd' : 'scalar';

  test(`${name}: valid vectors decode to the manifest's hashes`, async () => {
    // famc: true: the FAMC module loaded up front, so that decode() (synchronous) can switch to it
    const decoder = await createDecoder({ simd, famc: true });
    assert.equal(decoder.simd, simd);
    for (const v of manifest.valid) {
      const bytes = vector(v.file);
      assert.equal(bytes.length, v.size, v.file);
      const a = decoder.decode(bytes);
      assert.equal(a.complete, true);
      assert.equal(a.framesDecoded, a.frameCount);
      assert.deepEqual(describe(a), expected(v), v.file);
      assert.equal(a.mode, isFamc(v) ? 2 : v.file.includes('coddyc') ? 1 : a.mode, v.file);
      for (const s of a.segments) {
        // FAMC segments carry their positions, the others their PCA
        assert.equal(s.positions === null, !isFamc(v), v.file);
        assert.equal(s.mean === null, isFamc(v), v.file);
        if (s.positions) assert.equal(s.positions.length, s.frameCount * a.vertexCount * 3);
      }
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
    const decoder = await createDecoder({ simd, famc: true });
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

// The C API of a wasm module, used directly (no JS package around it): the
// status and message of the first error dmc_decoder_next reports for a file.
function rawDecode(file, bytes) {
  const { exports: e } = new WebAssembly.Instance(new WebAssembly.Module(readFileSync(join(DIST, file))),
    { env: { emscripten_notify_memory_growth() {} } });
  e._initialize();
  const scratch = e.malloc(1024), input = e.malloc(bytes.length);
  const u32 = () => new Uint32Array(e.memory.buffer);
  assert.equal(e.dmc_decoder_create(0, scratch + 520, scratch), 0);
  const d = u32()[(scratch + 520) >> 2];
  new Uint8Array(e.memory.buffer).set(bytes, input);
  assert.equal(e.dmc_decoder_push(d, input, bytes.length, scratch), 0);
  e.dmc_decoder_finish(d);
  let status = 0, events = 0;
  while ((status = e.dmc_decoder_next(d, scratch + 600, scratch)) === 0 && u32()[(scratch + 600) >> 2] !== 3) events++;
  const u8 = new Uint8Array(e.memory.buffer);
  const message = new TextDecoder().decode(u8.subarray(scratch + 4, u8.indexOf(0, scratch + 4)));
  e.dmc_decoder_destroy(d);
  return { status, message, events };
}

test('the default modules, used directly, refuse FAMC files (DMC_ERROR_UNSUPPORTED); the FAMC module reads every file', () => {
  const famc = vector('famc.dmc'), pca = vector(manifest.valid[0].file);
  for (const file of ['dmc_decoder.wasm', ...(build.simd ? ['dmc_decoder_simd.wasm'] : [])]) {
    const r = rawDecode(file, famc);
    assert.equal(r.status, STATUS.DMC_ERROR_UNSUPPORTED, file);
    assert.match(r.message, /FAMC mode \(2\) needs a decoder built with FAMC/, file);
    assert.equal(r.events, 0, `${file}: refused at HEAD, before the header event`);
    assert.equal(rawDecode(file, pca).status, 0, file);
  }
  const r = rawDecode('dmc_decoder_famc.wasm', famc);
  assert.deepEqual([r.status, r.events], [0, 3], 'the header and two segments, then the end');
  assert.equal(rawDecode('dmc_decoder_famc.wasm', pca).status, 0);
});

test('files with patches (a big mesh\'s) go to the FAMC module too: the default modules refuse them at HEAD', async () => {
  const bytes = vector('patches.dmc');
  for (const file of ['dmc_decoder.wasm', ...(build.simd ? ['dmc_decoder_simd.wasm'] : [])]) {
    const r = rawDecode(file, bytes);
    assert.equal(r.status, STATUS.DMC_ERROR_UNSUPPORTED, file);
    assert.match(r.message, /patches of 256 vertices need the whole decoder/, file);
    assert.equal(r.events, 0, file);
  }
  assert.equal(rawDecode('dmc_decoder_famc.wasm', bytes).status, 0);
  // the package switches by itself: stream() waits for the module
  const d = await createDecoder();
  let done = 0;
  for await (const ev of d.stream([bytes.subarray(0, 40), bytes.subarray(40)])) if (ev.type === 'end') done++;
  assert.equal(done, 1);
});

test('a FAMC file switches the package to the FAMC module: stream(), push(), decode()', async () => {
  const v = manifest.valid.find((x) => x.file === 'famc.dmc'), bytes = vector(v.file);
  // stream(): waits for the module by itself
  let d = await createDecoder(), a = null, order = [];
  for await (const ev of d.stream([bytes.subarray(0, 30), bytes.subarray(30, 700), bytes.subarray(700)])) {
    order.push(ev.type);
    a = ev.animation;
  }
  assert.deepEqual(order, ['header', 'segment', 'segment', 'end']);
  assert.equal(sha256(a.allPositions()), v.positions_sha256);
  assert.equal(a.framesDecoded, v.frame_count);
  a.dispose();
  // the decoder keeps its FAMC instance: decode() switches synchronously now
  assert.equal(sha256(d.decode(bytes).allPositions()), v.positions_sha256);
  // in Node the FAMC module is at hand (read from beside the entry): a fresh
  // decoder's decode() and push()/end() switch at once (in a browser they
  // cannot wait for the download: tests/browser/famc.test.mjs)
  d = await createDecoder();
  const pca = manifest.valid[0];
  assert.equal(sha256(d.decode(vector(pca.file)).allPositions()), pca.positions_sha256, 'a PCA file needs no FAMC module');
  assert.equal(sha256(d.decode(bytes, { originalOrder: true }).allPositions()), v.positions_original_order_sha256);
  d = await createDecoder();
  const events = [...d.push(bytes.subarray(0, 40)), ...d.push(bytes.subarray(40, 900)), ...d.push(bytes.subarray(900)), ...d.end()];
  assert.deepEqual(events.map((e) => e.type), ['header', 'segment', 'segment', 'end']);
  assert.equal(events[0].animation.mode, 2);
  assert.equal(sha256(events[0].animation.allPositions()), v.positions_sha256);
  assert.equal(events[1].segment.positions.length, events[1].segment.frameCount * v.vertex_count * 3);
  assert.equal(events[1].segment.basisCount, 0);
  assert.equal(events[1].segment.complete, true);
  // loadFamc() resolves to the decoder, once per decoder
  assert.equal(await d.loadFamc(), d);
  assert.equal(d.loadFamc(), d.loadFamc());
  // createDecoder({ famc: true }) resolves once the FAMC module is in
  d = await createDecoder({ famc: true });
  assert.equal(sha256(d.decode(bytes).allPositions()), v.positions_sha256);
});
