// Native and wasm decode to the same bits, beyond the committed vectors:
// random synthetic animations encoded now by dmcenc and decoded by dmcdec
// (native, PC2 output) and by the wasm package, compared byte for byte;
// and pdance from ../shared/data at the default settings (skipped when the
// shared data is missing). Needs the native tools in $OUT/bin (make all).
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import { existsSync, mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { test } from 'node:test';
import { createDecoder, build, simdSupported } from '../../js/dist/index.mjs';
import { OUT, ROOT, SHARED, haveShared, manifest, random, vector } from './helpers.mjs';

const dmcenc = join(OUT, 'bin', 'dmcenc'), dmcdec = join(OUT, 'bin', 'dmcdec');
const haveTools = existsSync(dmcenc) && existsSync(dmcdec);

function writePc2(path, V, F, positions) {
  const head = Buffer.alloc(32);
  head.write('POINTCACHE2\0', 0, 'latin1');
  head.writeInt32LE(1, 12);
  head.writeInt32LE(V, 16);
  head.writeFloatLE(0, 20);
  head.writeFloatLE(1, 24);
  head.writeInt32LE(F, 28);
  writeFileSync(path, Buffer.concat([head, Buffer.from(positions.buffer, positions.byteOffset, positions.byteLength)]));
}

function pc2Positions(path) {
  const b = readFileSync(path);
  assert.equal(b.toString('latin1', 0, 11), 'POINTCACHE2');
  return b.subarray(32);
}

// A waving nx x ny grid, its vertices in a random order.
function synthetic(nx, ny, F, rnd) {
  const V = nx * ny, perm = [...Array(V).keys()];
  for (let i = V - 1; i > 0; i--) { const j = rnd(i + 1); [perm[i], perm[j]] = [perm[j], perm[i]]; }
  const a = 1 + rnd(5) / 4, b = rnd(7) / 10, p = new Float32Array(V * F * 3);
  for (let f = 0; f < F; f++)
    for (let y = 0; y < ny; y++)
      for (let x = 0; x < nx; x++) {
        const o = (f * V + perm[y * nx + x]) * 3;
        p[o] = x * 0.1 + 0.01 * f;
        p[o + 1] = y * 0.1 + 0.05 * Math.sin(0.2 * f + x * b);
        p[o + 2] = 0.3 * Math.sin(a * x + 0.1 * f) * Math.cos(0.4 * y - b * f / 10);
      }
  let obj = '';
  for (let v = 0; v < V; v++) obj += `v ${p[v * 3]} ${p[v * 3 + 1]} ${p[v * 3 + 2]}\n`;
  for (let y = 0; y + 1 < ny; y++)
    for (let x = 0; x + 1 < nx; x++) {
      const i = perm[y * nx + x] + 1, j = perm[y * nx + x + 1] + 1, k = perm[(y + 1) * nx + x] + 1, l = perm[(y + 1) * nx + x + 1] + 1;
      obj += `f ${i} ${j} ${l}\nf ${i} ${l} ${k}\n`;
    }
  return { V, F, positions: p, obj };
}

const builds = [false];
if (build.simd && simdSupported()) builds.push(true);

test('random animations: dmcdec and the wasm decoder give the same bytes', { skip: !haveTools && `no ${dmcenc}` }, async () => {
  const dir = mkdtempSync(join(tmpdir(), 'dmc-native-'));
  const decoders = await Promise.all(builds.map((simd) => createDecoder({ simd })));
  const rnd = random(2024);
  try {
    for (let k = 0; k < 10; k++) {
      // the last case is large enough to make the wasm memory grow several times
      const big = k === 9;
      const s = synthetic(big ? 110 : 3 + rnd(25), big ? 100 : 2 + rnd(20), big ? 24 : 1 + rnd(60), rnd);
      writePc2(join(dir, 'in.pc2'), s.V, s.F, s.positions);
      writeFileSync(join(dir, 'mesh.obj'), s.obj);
      const args = [join(dir, 'in.pc2'), '--mesh', join(dir, 'mesh.obj'), '-o', join(dir, 'a.dmc'), '-q',
        '-b', String(rnd(14)), '-k', String(2 + rnd(8)), '--anchor-trials', '1', '--seed', String(1 + rnd(100))];
      if (rnd(2)) args.push('--keep-order');
      if (rnd(2)) args.push('--segment', String(1 + rnd(20)));
      if (rnd(3) === 0) args.push('--anchors', String(1 + rnd(8)));
      execFileSync(dmcenc, args);
      execFileSync(dmcdec, [join(dir, 'a.dmc'), '-o', join(dir, 'out.pc2'), '-q']);
      const native = pc2Positions(join(dir, 'out.pc2'));
      const bytes = readFileSync(join(dir, 'a.dmc'));
      for (const decoder of decoders) {
        const a = decoder.decode(bytes, { originalOrder: true });
        const wasm = a.allPositions();
        assert.ok(Buffer.from(wasm.buffer).equals(native), `case ${k} (${args.slice(5).join(' ')}), simd ${decoder.simd}: differs`);
        a.dispose();
      }
    }
  } finally {
    rmSync(dir, { recursive: true, force: true });
  }
});

test('pdance at the default settings: the same bytes natively and in wasm', {
  skip: (!haveTools && 'no native tools') || (!haveShared('seq/pdance.pc2') && '../shared/data is missing'),
}, async () => {
  const dir = mkdtempSync(join(tmpdir(), 'dmc-pdance-'));
  try {
    execFileSync(dmcenc, [join(SHARED, 'seq', 'pdance.pc2'), '--mesh', join(SHARED, 'seq', 'pdance.obj'), '-o', join(dir, 'p.dmc'), '-q']);
    execFileSync(dmcdec, [join(dir, 'p.dmc'), '-o', join(dir, 'p.pc2'), '-q']);
    const native = pc2Positions(join(dir, 'p.pc2'));
    const bytes = readFileSync(join(dir, 'p.dmc'));
    for (const simd of builds) {
      const decoder = await createDecoder({ simd });
      // streamed in network-sized chunks, as a player gets it
      let animation = null;
      const pieces = [];
      for (let at = 0; at < bytes.length; at += 16384) pieces.push(bytes.subarray(at, at + 16384));
      // dmcdec writes the input's order, which dmcenc stores by default
      for await (const ev of decoder.stream(pieces, { originalOrder: true })) animation = ev.animation;
      assert.equal(animation.vertexCount, 7061);
      assert.ok(Buffer.from(animation.allPositions().buffer).equals(native), `simd ${simd}: differs`);
      animation.dispose();
    }
  } finally {
    rmSync(dir, { recursive: true, force: true });
  }
});

test('FAMC files (mode 2): dmcdec and the package (its FAMC module) give the same bytes', { skip: !haveTools && 'no native tools' }, async () => {
  const dir = mkdtempSync(join(tmpdir(), 'dmc-famc-'));
  const rnd = random(77);
  try {
    const inputs = [];
    for (let k = 0; k < 3; k++) {
      const s = synthetic(3 + rnd(12), 2 + rnd(10), 2 + rnd(40), rnd);
      writePc2(join(dir, `in${k}.pc2`), s.V, s.F, s.positions);
      writeFileSync(join(dir, `in${k}.obj`), s.obj);
      inputs.push([join(dir, `in${k}.pc2`), join(dir, `in${k}.obj`), ...(k === 1 ? ['--segment', '7'] : [])]);
    }
    if (haveShared('seq/horse-gallop.pc2'))
      inputs.push([join(SHARED, 'seq', 'horse-gallop.pc2'), join(SHARED, 'seq', 'horse-gallop.obj')]);
    for (const [pc2, obj, ...extra] of inputs) {
      execFileSync(dmcenc, [pc2, '--mesh', obj, '-o', join(dir, 'f.dmc'), '-q', '--mode', 'famc', ...extra]);
      execFileSync(dmcdec, [join(dir, 'f.dmc'), '-o', join(dir, 'f.pc2'), '-q']);
      const native = pc2Positions(join(dir, 'f.pc2'));
      const bytes = readFileSync(join(dir, 'f.dmc'));
      for (const simd of builds) {
        // a fresh decoder: stream() meets the FAMC file and switches by itself
        const decoder = await createDecoder({ simd });
        let animation = null;
        const pieces = [];
        for (let at = 0; at < bytes.length; at += 4096) pieces.push(bytes.subarray(at, at + 4096));
        for await (const ev of decoder.stream(pieces, { originalOrder: true })) animation = ev.animation;
        assert.equal(animation.mode, 2);
        assert.ok(Buffer.from(animation.allPositions().buffer).equals(native), `${pc2} ${extra.join(' ')}, simd ${simd}: differs`);
        animation.dispose();
      }
    }
  } finally {
    rmSync(dir, { recursive: true, force: true });
  }
});

test('examples/node/decode.mjs writes the PC2 dmcdec writes', { skip: !haveTools && 'no native tools' }, () => {
  const dir = mkdtempSync(join(tmpdir(), 'dmc-example-'));
  try {
    for (const name of ['keep_order.dmc', 'multi_segment.dmc']) {
      const input = join(ROOT, 'tests', 'vectors', name);
      const log = execFileSync(process.execPath, [join(ROOT, 'examples', 'node', 'decode.mjs'), input, join(dir, 'js.pc2'), '--chunk', '100'], { encoding: 'utf8' });
      assert.match(log, /header: .* segment 0: .* end: wrote/s);
      execFileSync(dmcdec, [input, '-o', join(dir, 'c.pc2'), '-q']);
      assert.ok(readFileSync(join(dir, 'js.pc2')).equals(readFileSync(join(dir, 'c.pc2'))), name);
    }
  } finally {
    rmSync(dir, { recursive: true, force: true });
  }
});

test('invalid vectors: the wasm decoder says what dmcdec says, to the letter', { skip: !haveTools && 'no native tools' }, async () => {
  const decoders = await Promise.all(builds.map((simd) => createDecoder({ simd, famc: true })));
  for (const v of manifest.invalid) {
    const input = join(ROOT, 'tests', 'vectors', v.file);
    let stderr = '';
    try {
      execFileSync(dmcdec, [input, '-o', join(tmpdir(), 'dmc-never-written.pc2')], { stdio: ['ignore', 'ignore', 'pipe'] });
      assert.fail(`dmcdec accepted ${v.file}`);
    } catch (e) {
      assert.equal(e.status, 1, v.file);
      stderr = e.stderr.toString();
    }
    for (const decoder of decoders)
      assert.throws(() => decoder.decode(vector(v.file)), (e) => {
        assert.equal(stderr.trim(), `dmcdec: ${input}: ${e.detail}`, v.file);
        return true;
      });
  }
});
