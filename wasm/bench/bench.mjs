// bench.mjs - wasm decode times for `make wasm-bench` (wasm/bench/run.sh):
//
//   node wasm/bench/bench.mjs [--runs N] [--native decode_time.txt] FILE...
//
// Best of N, measured as wasm/bench/decode_time.c measures the native
// decoder: decode = decoder.decode(bytes) (all segments decoded and kept),
// frames = every frame through positionsAt() into one array (the wasm
// computes, JS copies out). Without --native: one line per file and build,
// "file build decode_ms frames_ms sha256". With it (decode_time's output):
// a Markdown table of native, wasm scalar and wasm SIMD side by side, and
// whether all three computed the same bits (SHA-256 of the positions).
import { createHash } from 'node:crypto';
import { readFileSync } from 'node:fs';
import { performance } from 'node:perf_hooks';
import { createDecoder, simdSupported, build } from '../../js/dist/index.mjs';

let runs = 5, native = null;
const files = [];
for (let i = 2; i < process.argv.length; i++) {
  if (process.argv[i] === '--runs') runs = Number(process.argv[++i]);
  else if (process.argv[i] === '--native') native = readFileSync(process.argv[++i], 'utf8');
  else files.push(process.argv[i]);
}
const rows = [];
const builds = [['scalar', false]];
if (build.simd && simdSupported()) builds.push(['simd', true]);
// start-up: the first createDecoder() of a build reads its file, compiles and instantiates
const startup = [];
for (const [name, simd] of builds) {
  const t0 = performance.now();
  await createDecoder({ simd });
  const t1 = performance.now();
  await createDecoder({ simd });
  startup.push(`${name} ${(t1 - t0).toFixed(1)} ms first, ${(performance.now() - t1).toFixed(1)} ms next`);
}
for (const file of files) {
  const bytes = readFileSync(file);
  for (const [name, simd] of builds) {
    const decoder = await createDecoder({ simd });
    let bestDecode = Infinity, bestFrames = Infinity, sha = '';
    for (let k = 0; k < runs; k++) {
      const t0 = performance.now();
      const a = decoder.decode(bytes);
      const t1 = performance.now();
      const all = new Float32Array(a.vertexCount * 3 * a.frameCount);
      const t2 = performance.now();
      a.allPositions(all);
      const t3 = performance.now();
      bestDecode = Math.min(bestDecode, t1 - t0);
      bestFrames = Math.min(bestFrames, t3 - t2);
      sha = createHash('sha256').update(new Uint8Array(all.buffer)).digest('hex');
      a.dispose();
    }
    rows.push({ file, name, decode: bestDecode, frames: bestFrames, sha });
    if (!native) console.log(`${file} ${name} ${bestDecode.toFixed(3)} ${bestFrames.toFixed(3)} ${sha}`);
  }
}
if (native) {
  console.log(`createDecoder() (the default entry): ${startup.join('; ')}.\n`);
  const ms = (x) => (x === undefined ? '-' : x < 1 ? x.toFixed(3) : x.toFixed(1));
  console.log('| file | bytes | V x F | decode native / wasm / wasm SIMD (ms) | all frames native / wasm / wasm SIMD (ms) | same bits |');
  console.log('|---|---:|---|---|---|---|');
  for (const line of native.trim().split('\n')) {
    const [file, bytes, decode, frames, sha] = line.split(' ');
    const s = rows.find((r) => r.file === file && r.name === 'scalar');
    const v = rows.find((r) => r.file === file && r.name === 'simd');
    const d = (await createDecoder()).decode(readFileSync(file));
    const same = [s, v].filter(Boolean).every((r) => r.sha === sha) ? 'yes' : 'NO';
    console.log(`| ${file.split('/').pop()} | ${bytes} | ${d.vertexCount} x ${d.frameCount} | ${ms(Number(decode))} / ${ms(s && s.decode)} / ${ms(v && v.decode)} ` +
                `| ${ms(Number(frames))} / ${ms(s && s.frames)} / ${ms(v && v.frames)} | ${same} |`);
    d.dispose();
  }
}
