// decode.mjs - streams a .dmc file through the wasm decoder (the npm
// package dmc-decoder) and writes a PC2 point cache, the way a web player
// would consume it: the header (and triangles) first, previews, then each segment as
// soon as its bytes have been read.
//
//   make js                                  # builds js/dist
//   node examples/node/decode.mjs IN.dmc [OUT.pc2] [--chunk BYTES]
//
// In an installed project, import from 'dmc-decoder' instead of the path.
import { createReadStream, closeSync, openSync, writeSync } from 'node:fs';
import { performance } from 'node:perf_hooks';
import { createDecoder } from '../../js/dist/index.mjs';

const args = process.argv.slice(2);
let chunk = 64 * 1024;
const i = args.indexOf('--chunk');
if (i >= 0) chunk = Number(args.splice(i, 2)[1]);
const [input, output] = args;
if (!input) {
  console.error('usage: node examples/node/decode.mjs IN.dmc [OUT.pc2] [--chunk BYTES]');
  process.exit(2);
}

const t0 = performance.now();
const decoder = await createDecoder();
let fd = null, frame = null;
try {
  // a Node read stream is an async iterable of Buffers: stream() takes it as it is
  for await (const event of decoder.stream(createReadStream(input, { highWaterMark: chunk }), { originalOrder: true })) {
    const a = event.animation;
    const ms = (performance.now() - t0).toFixed(1);
    if (event.type === 'header') {
      console.log(`${ms} ms  header: ${a.vertexCount} vertices, ${a.triangleCount} triangles, ${a.frameCount} frames ` +
                  `at ${a.fps} fps in ${a.segmentCount} segment(s)${a.hasOriginalOrder ? ', input vertex order' : ''} ` +
                  `(simd ${decoder.simd})`);
      frame = new Float32Array(a.vertexCount * 3);
      if (output) {
        // PC2: "POINTCACHE2\0", version 1, vertex count, start frame, sampling, frame count
        const head = Buffer.alloc(32);
        head.write('POINTCACHE2\0', 0, 'latin1');
        head.writeInt32LE(1, 12);
        head.writeInt32LE(a.vertexCount, 16);
        head.writeFloatLE(a.startFrame, 20);
        head.writeFloatLE(a.sampling, 24);
        head.writeInt32LE(a.frameCount, 28);
        fd = openSync(output, 'w');
        writeSync(fd, head);
      }
    } else if (event.type === 'segment') {
      const s = event.segment;
      console.log(`${ms} ms  segment ${event.index}: frames ${s.firstFrame}..${s.firstFrame + s.frameCount - 1}, ` +
                  `${s.basisCount} basis vectors (mean ${s.mean.length}, basis ${s.basis.length}, features ${s.features.length} floats)`);
      if (fd !== null)
        for (let f = s.firstFrame; f < s.firstFrame + s.frameCount; f++) {
          a.positionsAt(f, frame);
          writeSync(fd, new Uint8Array(frame.buffer));
        }
      a.releaseSegment(event.index); // memory stays bounded however long the file is
    } else if (event.type === 'preview') {
      // a player would show it; a file is written from whole segments
      console.log(`${ms} ms  preview of segment ${event.index}: ${event.segment.basisCount} of ` +
                  `${event.segment.basisTotal} basis vectors`);
    } else {
      console.log(`${ms} ms  end${output ? `: wrote ${output}` : ''}`);
      a.dispose();
    }
  }
} catch (e) {
  // a DMCError: e.status is the decoder's status name, e.message says what was wrong
  console.error(`decode.mjs: ${input}: ${e.message}`);
  process.exitCode = 1;
} finally {
  if (fd !== null) closeSync(fd);
}
