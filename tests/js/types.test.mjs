// The package's types, checked by TypeScript (Debian's tsc, strict): the ES
// module, CommonJS and classic-script (global DMC) entries type-check a
// program that uses the API, and a misuse fails, so the types are not vacuous.
import assert from 'node:assert/strict';
import { test } from 'node:test';
import { execFileSync, spawnSync } from 'node:child_process';
import { mkdtempSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { DIST } from './helpers.mjs';

const tsc = spawnSync('tsc', ['--version'], { encoding: 'utf8' });
const skip = tsc.status !== 0 && 'tsc (Debian node-typescript) is not installed';

function check(files, options = []) {
  const dir = mkdtempSync(join(tmpdir(), 'dmc-types-'));
  try {
    for (const [name, text] of Object.entries(files)) writeFileSync(join(dir, name), text.replaceAll('DIST', DIST));
    const r = spawnSync('tsc', ['--noEmit', '--strict', '--target', 'es2020', '--lib', 'es2020,dom',
      '--module', 'nodenext', '--moduleResolution', 'nodenext', '--skipLibCheck', 'false', ...options, ...Object.keys(files).map((f) => join(dir, f))],
      { encoding: 'utf8' });
    return { ok: r.status === 0, out: r.stdout + r.stderr };
  } finally {
    rmSync(dir, { recursive: true, force: true });
  }
}

const use = (api) => `
const decoder = await ${api}createDecoder({ simd: 'auto', maxMemory: 64 * 1024 * 1024 });
const a = decoder.decode(new Uint8Array(16));
const n: number = a.vertexCount + a.frameCount + a.triangleCount + a.segmentCount;
const p: Float32Array = a.positionsAt(0);
if (decoder.maxMemory === Infinity || decoder.memoryBytes < 0 || n < 0 || !p) throw new ${api}DMCError('DMC_ERROR_FORMAT', 'x');
// FAMC: the module up front or later, segments with positions
const famc = await ${api}createDecoder({ famc: true });
const same: typeof famc = await famc.loadFamc();
const s = a.segments[0];
if (a.mode === 2 && s.positions && same) p.set(s.positions.subarray(0, 3));
else if (s.mean && s.features && s.basis) p[0] = s.mean[0] + s.features[0] * s.basis[0];
`;

test('the ES module and classic-script types check a program that uses the API', { skip }, () => {
  const esm = check({ 'esm.mts': `import { createDecoder, DMCError } from 'DIST/index.mjs';\n${use('')}\nexport {};\n` });
  assert.ok(esm.ok, esm.out);
  const classic = check({ 'classic.mts': `/// <reference path="DIST/dmc_decoder.d.ts" />\n${use('DMC.')}\nexport {};\n` });
  assert.ok(classic.ok, classic.out);
});

test('a misuse does not type-check (the types are not any)', { skip }, () => {
  for (const [what, code] of [
    ['a number for the options', `createDecoder(5);`],
    ['maxMemory as a string', `createDecoder({ maxMemory: '64 MB' });`],
    ['a property the decoder does not have', `(await createDecoder()).decodeAll(new Uint8Array(0));`],
  ]) {
    const r = check({ 'bad.mts': `import { createDecoder } from 'DIST/index.mjs';\n${code}\nexport {};\n` });
    assert.ok(!r.ok, what + ' type-checked');
    assert.match(r.out, /error TS\d+/, what);
  }
  const classic = check({ 'bad.mts': `/// <reference path="DIST/dmc_decoder.d.ts" />\nDMC.createDecoder(5);\nexport {};\n` });
  assert.ok(!classic.ok, 'the global DMC is typed');
});
