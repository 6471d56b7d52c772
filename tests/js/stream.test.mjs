// Streaming: stream() over async iterables, ReadableStreams and Responses,
// push()/end(), random chunk sizes; the header first, then previews and
// each segment as soon as their last byte has arrived; the same bits as
// decode().
import assert from 'node:assert/strict';
import { test } from 'node:test';
import { createDecoder, DMCError } from '../../js/dist/index.mjs';
import { manifest, vector, sha256, split, random, chunks, describe, expected } from './helpers.mjs';

// The events a file gives, in order: the header; per segment a preview
// after each of its chunks but the last (SEGM, then PART chunks; a FAMC
// chunk is a whole segment), then the segment; the end.
function eventOrder(bytes) {
  const want = ['header'];
  let seg = -1;
  for (const c of chunks(bytes)) {
    if (c.tag === 'SEGM' || c.tag === 'FAMC') {
      if (seg >= 0) want.push(`segment ${seg}`);
      seg++;
    } else if (c.tag === 'PART') want.push(`preview ${seg}`);
  }
  if (seg >= 0) want.push(`segment ${seg}`);
  want.push('end');
  return want;
}

// Frame f of a segment from its arrays, as the Segment type documents it
// (float32, ascending j), in decoder order.
function segmentFrame(seg, V, f) {
  const F = seg.frameCount, B = seg.basisCount, t = f - seg.firstFrame, out = new Float32Array(3 * V);
  for (let v = 0; v < V; v++)
    for (let a = 0; a < 3; a++) {
      let p = seg.mean[a * F + t];
      for (let j = 0; j < B; j++) p = Math.fround(p + Math.fround(seg.features[j * V + v] * seg.basis[(a * F + t) * B + j]));
      out[3 * v + a] = p;
    }
  return out;
}

// Consumes events as a player would: a preview's frames as soon as it
// arrives, and positions of each segment's frames as soon as the segment
// arrives. Returns what the manifest records.
function collector() {
  const positions = [];
  const order = [];
  let animation = null;
  return {
    on(ev) {
      order.push(ev.type === 'segment' || ev.type === 'preview' ? `${ev.type} ${ev.index}` : ev.type);
      animation = ev.animation;
      if (ev.type === 'preview') {
        const seg = ev.segment;
        assert.equal(seg, animation.segments[ev.index]);
        assert.ok(!seg.complete && seg.basisCount > 0 && seg.basisCount < seg.basisTotal);
        assert.equal(seg.basis.length, 3 * seg.frameCount * seg.basisCount);
        assert.equal(seg.features.length, animation.vertexCount * seg.basisCount);
        assert.ok(animation.framesDecoded >= seg.firstFrame + seg.frameCount);
        // the preview's positions are its arrays' (the first basisCount vectors)
        if (!animation.originalOrder)
          assert.deepEqual(animation.positionsAt(seg.firstFrame), segmentFrame(seg, animation.vertexCount, seg.firstFrame));
      }
      if (ev.type === 'segment') {
        assert.equal(ev.segment, animation.segments[ev.index]);
        assert.ok(ev.segment.complete && ev.segment.basisCount === ev.segment.basisTotal);
        assert.ok(animation.framesDecoded >= ev.segment.firstFrame + ev.segment.frameCount);
        for (let f = ev.segment.firstFrame; f < ev.segment.firstFrame + ev.segment.frameCount; f++)
          positions.push(animation.positionsAt(f));
        animation.releaseSegment(ev.index); // bounded memory: the JS copies stay
        assert.equal(ev.segment.released, true);
      }
    },
    check(v) {
      assert.deepEqual(order, eventOrder(vector(v.file)), v.file);
      assert.deepEqual(describe(animation), expected(v), v.file);
      assert.equal(sha256(...positions), v.positions_sha256, v.file);
      animation.dispose();
    },
  };
}

async function* generate(pieces) {
  for (const p of pieces) {
    await null; // a real await between chunks
    yield p;
  }
}

function readable(pieces, onCancel) {
  let i = 0;
  return new ReadableStream({
    pull(controller) {
      if (i < pieces.length) controller.enqueue(pieces[i++]);
      else controller.close();
    },
    cancel() { if (onCancel) onCancel(); },
  });
}

test('stream() over an async generator, random chunk sizes, gives the manifest', async () => {
  const decoder = await createDecoder();
  const rnd = random(1);
  for (const v of manifest.valid)
    for (const max of [1, 7, 64, 1000]) {
      const c = collector();
      for await (const ev of decoder.stream(generate(split(vector(v.file), max, rnd)))) c.on(ev);
      c.check(v);
    }
});

test('stream() over a ReadableStream and over a fetch Response', async () => {
  const decoder = await createDecoder();
  const rnd = random(2);
  for (const v of manifest.valid) {
    const c = collector();
    for await (const ev of decoder.stream(readable(split(vector(v.file), 50, rnd)))) c.on(ev);
    c.check(v);
    const r = collector();
    for await (const ev of decoder.stream(new Response(readable(split(vector(v.file), 300, rnd))))) r.on(ev);
    r.check(v);
  }
});

test('stream() over bytes, ArrayBuffers, Buffers and a sync iterable', async () => {
  const decoder = await createDecoder();
  const v = manifest.valid.find((x) => x.segment_count > 1);
  const bytes = vector(v.file);
  const sources = [
    bytes, bytes.slice().buffer, Buffer.from(bytes), new DataView(bytes.slice().buffer),
    split(bytes, 100, random(3)).map((p) => p.slice().buffer), // an array of ArrayBuffers
  ];
  for (const source of sources) {
    const c = collector();
    for await (const ev of decoder.stream(source)) c.on(ev);
    c.check(v);
  }
});

test('push()/end() with random chunks gives the manifest', async () => {
  const decoder = await createDecoder();
  const rnd = random(4);
  for (const v of manifest.valid) {
    const c = collector();
    for (const piece of split(vector(v.file), 40, rnd)) for (const ev of decoder.push(piece)) c.on(ev);
    for (const ev of decoder.end()) c.on(ev);
    c.check(v);
  }
});

test('each event comes with the last byte of its chunk, not before', async () => {
  const decoder = await createDecoder();
  for (const v of manifest.valid) {
    const bytes = vector(v.file);
    const list = chunks(bytes);
    // the header is complete with CONN (or PERM, or ANCH, when present); a
    // preview of segment i with each of its chunks but the last, the segment with its last
    const headerEnd = list.filter((c) => ['CONN', 'PERM', 'ANCH'].includes(c.tag)).at(-1).end;
    const want = [['header', headerEnd]];
    let seg = -1;
    for (let i = 0; i < list.length; i++) {
      if (list[i].tag === 'SEGM' || list[i].tag === 'FAMC') seg++;
      if (list[i].tag !== 'SEGM' && list[i].tag !== 'PART' && list[i].tag !== 'FAMC') continue;
      const last = i + 1 === list.length || list[i + 1].tag !== 'PART';
      want.push([last ? seg : `preview ${seg}`, list[i].end]);
    }
    const ends = want.map((w) => w[1]);
    const cuts = [...new Set(ends.flatMap((e) => [e - 1, e]))].sort((a, b) => a - b);
    let at = 0;
    const seen = [];
    for (const cut of cuts) {
      for (const ev of decoder.push(bytes.subarray(at, cut)))
        seen.push([ev.type === 'segment' ? ev.index : ev.type === 'preview' ? `preview ${ev.index}` : ev.type, cut]);
      at = cut;
    }
    for (const ev of decoder.push(bytes.subarray(at))) seen.push([ev.type, bytes.length]);
    const last = decoder.end();
    assert.deepEqual(last.map((e) => e.type), ['end']);
    assert.deepEqual(seen, want, v.file);
    last[0].animation.dispose();
  }
});

test('errors in a stream: the events before it, then a DMCError', async () => {
  const decoder = await createDecoder();
  const rnd = random(5);
  for (const v of manifest.invalid) {
    const events = [];
    await assert.rejects(async () => {
      for await (const ev of decoder.stream(generate(split(vector(v.file), 30, rnd)))) events.push(ev.type);
    }, (e) => e instanceof DMCError && e.status === v.status && e.detail.includes(v.message_contains));
    assert.equal(events.includes('header'), v.header_before_error, v.file);
    assert.equal(events.filter((t) => t === 'segment').length, v.segments_before_error, v.file);
    // push(): the same error, and the next push() starts a new stream
    assert.throws(() => { for (const p of split(vector(v.file), 30, rnd)) decoder.push(p); decoder.end(); },
      (e) => e.status === v.status);
    const good = manifest.valid[0];
    const c = collector();
    for (const ev of decoder.push(vector(good.file))) c.on(ev);
    for (const ev of decoder.end()) c.on(ev);
    c.check(good);
  }
});

test('breaking out of stream() cancels the ReadableStream; the animation stays usable', async () => {
  const decoder = await createDecoder();
  const v = manifest.valid.find((x) => x.segment_count > 2);
  let cancelled = false, animation = null;
  for await (const ev of decoder.stream(readable(split(vector(v.file), 20, random(6)), () => { cancelled = true; }))) {
    if (ev.type === 'segment') { animation = ev.animation; break; }
  }
  assert.equal(cancelled, true);
  assert.equal(animation.complete, false);
  assert.equal(animation.framesDecoded, v.segments[0].frame_count);
  assert.equal(animation.positionsAt(0).length, v.vertex_count * 3);
  assert.equal(animation.segmentAt(v.segments[0].frame_count), null);
  assert.throws(() => animation.positionsAt(v.segments[0].frame_count), (e) => e.status === 'DMC_ERROR_INVALID_ARGUMENT');
  animation.dispose();
});

test('an HTTP error response is an error, not a decode', async () => {
  const decoder = await createDecoder();
  const response = new Response('not found', { status: 404, statusText: 'Not Found' });
  await assert.rejects(async () => { for await (const ev of decoder.stream(response)) void ev; },
    (e) => e instanceof DMCError && e.status === 'DMC_ERROR_IO' && /404/.test(e.message));
});

test('several streams on one decoder at once, interleaved, keep their bits', async () => {
  // many decoders share nothing; one decoder decodes several files at once
  const decoder = await createDecoder();
  const files = manifest.valid.map((v) => ({ v, pieces: split(vector(v.file), 25, random(7)), c: collector() }));
  const streams = files.map((f) => decoder.stream(f.pieces));
  // interleave the streams' events
  let open = streams.length;
  const iters = streams.map((s) => s[Symbol.asyncIterator]());
  const done = new Array(streams.length).fill(false);
  while (open > 0)
    for (let i = 0; i < iters.length; i++) {
      if (done[i]) continue;
      const r = await iters[i].next();
      if (r.done) { done[i] = true; open--; } else files[i].c.on(r.value);
    }
  for (const f of files) f.c.check(f.v);
});
