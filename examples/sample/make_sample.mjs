// make_sample.mjs - writes the project's own sample animation, so that
// `make demo` and tests/browser work on a fresh clone without ../shared:
// a torus (a closed, subdivided surface) that twists, ripples and breathes,
// as OUT.obj (the triangles and frame 0) and OUT.pc2 (every frame).
// Generated, not committed: nothing binary or third-party in the repository.
//
//   node examples/sample/make_sample.mjs OUT_BASENAME [--frames N] [--ring U] [--tube V]
//
// Defaults: 120 frames at 30 fps, 96 x 32 = 3072 vertices, 6144 triangles.
import { writeFileSync } from 'node:fs';

const args = process.argv.slice(2);
const opt = (name, def) => {
  const i = args.indexOf(name);
  if (i < 0) return def;
  const v = Number(args.splice(i, 2)[1]);
  if (!Number.isInteger(v) || v < 3) { console.error('make_sample: ' + name + ' needs an integer >= 3'); process.exit(2); }
  return v;
};
const frames = opt('--frames', 120), U = opt('--ring', 96), V = opt('--tube', 32);
const base = args[0];
if (!base || args.length !== 1) {
  console.error('usage: node examples/sample/make_sample.mjs OUT_BASENAME [--frames N] [--ring U] [--tube V]');
  process.exit(2);
}

// Vertex (i, j) of frame f: angle u around the ring, v around the tube.
// Every motion is periodic over the clip, so it loops without a jump.
function position(i, j, f, out, o) {
  const phase = 2 * Math.PI * f / frames;
  const u = 2 * Math.PI * i / U;
  const twist = 1.2 * Math.sin(u) * Math.sin(phase);             // the tube turns about its axis
  const v = 2 * Math.PI * j / V + twist;
  const r = 0.32 * (1 + 0.22 * Math.sin(3 * u - 2 * phase));       // bulges travelling along the ring
  const R = 1 + 0.08 * Math.sin(2 * phase);                        // the whole ring breathes
  const wave = 0.25 * Math.sin(2 * u + phase);                     // and waves up and down
  const ripple = 0.03 * Math.sin(8 * v + 6 * u - 3 * phase);       // fine surface ripples
  const rr = r + ripple;
  out[o] = (R + rr * Math.cos(v)) * Math.cos(u);
  out[o + 1] = rr * Math.sin(v) + wave;
  out[o + 2] = (R + rr * Math.cos(v)) * Math.sin(u);
}

const n = U * V;
const first = new Float32Array(n * 3);
for (let i = 0; i < U; i++) for (let j = 0; j < V; j++) position(i, j, 0, first, (i * V + j) * 3);

// OBJ: frame 0 and two counter-clockwise triangles per quad (outward normals)
const lines = ['# dmc sample: a twisting, rippling torus (examples/sample/make_sample.mjs)'];
for (let k = 0; k < n; k++) lines.push('v ' + first[3 * k].toPrecision(8) + ' ' + first[3 * k + 1].toPrecision(8) + ' ' + first[3 * k + 2].toPrecision(8));
const id = (i, j) => ((i % U) * V + (j % V)) + 1;
for (let i = 0; i < U; i++)
  for (let j = 0; j < V; j++) {
    const a = id(i, j), b = id(i + 1, j), c = id(i + 1, j + 1), d = id(i, j + 1);
    lines.push('f ' + a + ' ' + d + ' ' + c, 'f ' + a + ' ' + c + ' ' + b);
  }
writeFileSync(base + '.obj', lines.join('\n') + '\n');

// PC2: 32-byte header, then frames x vertices x 3 float32, little endian
const pc2 = Buffer.alloc(32 + frames * n * 12);
pc2.write('POINTCACHE2\0', 0, 'latin1');
pc2.writeInt32LE(1, 12);
pc2.writeInt32LE(n, 16);
pc2.writeFloatLE(0, 20);
pc2.writeFloatLE(1, 24);
pc2.writeInt32LE(frames, 28);
const frame = new Float32Array(n * 3);
for (let f = 0; f < frames; f++) {
  for (let i = 0; i < U; i++) for (let j = 0; j < V; j++) position(i, j, f, frame, (i * V + j) * 3);
  Buffer.from(frame.buffer).copy(pc2, 32 + f * n * 12);
}
writeFileSync(base + '.pc2', pc2);
console.log('make_sample: ' + base + '.obj, ' + base + '.pc2: ' + n + ' vertices, ' + 2 * n + ' triangles, ' + frames + ' frames');
