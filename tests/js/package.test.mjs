// Packaging: `npm pack` gives a tarball holding exactly the package's files;
// installed (offline, from the tarball) into an empty project, it imports as
// an ES module and as CommonJS (the default entries, which read the wasm
// file beside them, and dmc-decoder/embedded), its classic script and wasm
// files resolve through the exports map, and each decodes a vector to the
// manifest's hash.
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import { mkdirSync, mkdtempSync, readFileSync, readdirSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { test } from 'node:test';
import { ROOT, VECTORS, manifest } from './helpers.mjs';

function haveNpm() {
  try {
    execFileSync('npm', ['--version'], { stdio: 'ignore' });
    return true;
  } catch {
    return false;
  }
}

test('npm pack, install offline into an empty project, import as ESM and CommonJS', { skip: !haveNpm() && 'npm is not installed' }, (t) => {
  const tmp = mkdtempSync(join(tmpdir(), 'dmc-package-'));
  // a private npm cache and no registry traffic: the install must work from the tarball alone
  const env = { ...process.env, npm_config_cache: join(tmp, 'cache'), npm_config_audit: 'false',
    npm_config_fund: 'false', npm_config_update_notifier: 'false', npm_config_loglevel: 'error' };
  try {
    // --ignore-scripts: js/dist is built by the suite's `make js`; a plain `npm pack` runs it (prepack)
    const packed = JSON.parse(execFileSync('npm', ['pack', '--json', '--ignore-scripts', '--pack-destination', tmp],
      { cwd: join(ROOT, 'js'), env, encoding: 'utf8' }));
    const files = packed[0].files.map((f) => f.path).sort();
    const dist = ['dmc_decoder.d.ts', 'dmc_decoder.js', 'dmc_decoder.wasm', 'dmc_decoder_famc.wasm', 'dmc_decoder_simd.wasm',
      'embedded.cjs', 'embedded.mjs',
      'index.cjs', 'index.d.cts', 'index.d.mts', 'index.mjs', 'three.d.mts', 'three.mjs'];
    assert.deepEqual(files, ['LICENSE', 'README.md', ...dist.map((f) => 'dist/' + f), 'package.json']);
    const tarball = join(tmp, packed[0].filename);
    t.diagnostic(`tarball ${packed[0].filename}: ${packed[0].size} bytes, unpacked ${packed[0].unpackedSize}`);

    const project = join(tmp, 'project');
    mkdirSync(project);
    writeFileSync(join(project, 'package.json'), JSON.stringify({ name: 'consumer', version: '1.0.0', private: true }));
    execFileSync('npm', ['install', '--offline', '--no-save', '--ignore-scripts', tarball], { cwd: project, env, stdio: 'pipe' });
    assert.deepEqual(readdirSync(join(project, 'node_modules', 'dmc-decoder', 'dist')).sort(), dist);

    const v = manifest.valid.find((x) => x.segment_count > 1);
    const famc = manifest.valid.find((x) => x.file === 'famc.dmc');
    const file = JSON.stringify(join(VECTORS, v.file)), famcFile = JSON.stringify(join(VECTORS, famc.file));
    // and a FAMC file, through the FAMC module beside the entry (or inside it)
    const check = `
      const decoder = await createDecoder();
      for (const f of [${file}, ${famcFile}]) {
        const a = decoder.decode(new Uint8Array(readFileSync(f)));
        const p = a.allPositions();
        console.log(createHash('sha256').update(new Uint8Array(p.buffer)).digest('hex'));
      }`;
    writeFileSync(join(project, 'esm.mjs'), `
      import { createDecoder } from 'dmc-decoder';
      import { readFileSync } from 'node:fs';
      import { createHash } from 'node:crypto';
      ${check}`);
    writeFileSync(join(project, 'cjs.cjs'), `
      const { createDecoder } = require('dmc-decoder');
      const { readFileSync } = require('node:fs');
      const { createHash } = require('node:crypto');
      (async () => { ${check} })();`);
    writeFileSync(join(project, 'embedded.mjs'), `
      import { createDecoder } from 'dmc-decoder/embedded';
      import { readFileSync } from 'node:fs';
      import { createHash } from 'node:crypto';
      ${check}`);
    writeFileSync(join(project, 'embedded.cjs'), `
      const { createDecoder } = require('dmc-decoder/embedded');
      const { readFileSync } = require('node:fs');
      const { createHash } = require('node:crypto');
      (async () => { ${check} })();`);
    // the wasm files resolve by name, for callers who serve them elsewhere: createDecoder({ wasm })
    writeFileSync(join(project, 'wasm.cjs'), `
      const { createDecoder } = require('dmc-decoder');
      const { readFileSync } = require('node:fs');
      const { createHash } = require('node:crypto');
      const wasm = (file) => readFileSync(require.resolve('dmc-decoder/' + file));
      (async () => { ${check.replace('createDecoder()', 'createDecoder({ wasm })')} })();`);
    writeFileSync(join(project, 'classic.cjs'), `
      const vm = require('node:vm');
      const { readFileSync } = require('node:fs');
      const { createHash } = require('node:crypto');
      const context = vm.createContext({});
      vm.runInContext(readFileSync(require.resolve('dmc-decoder/classic'), 'utf8'), context);
      const { createDecoder } = context.DMC;
      (async () => { ${check} })();`);
    for (const script of ['esm.mjs', 'cjs.cjs', 'embedded.mjs', 'embedded.cjs', 'wasm.cjs', 'classic.cjs']) {
      const out = execFileSync(process.execPath, [script], { cwd: project, encoding: 'utf8' }).trim();
      assert.equal(out, v.positions_sha256 + '\n' + famc.positions_sha256, script);
    }
    // the types are where package.json says
    const pkg = JSON.parse(readFileSync(join(project, 'node_modules', 'dmc-decoder', 'package.json'), 'utf8'));
    assert.equal(pkg.exports['.'].import.types, './dist/index.d.mts');
    assert.equal(pkg.exports['.'].require.types, './dist/index.d.cts');
    assert.equal(pkg.exports['./embedded'].import.types, './dist/index.d.mts');
    // dmc-decoder/three: an ES module (three a peer dependency, not installed here)
    assert.equal(pkg.exports['./three'].import, './dist/three.mjs');
    assert.equal(pkg.exports['./three'].types, './dist/three.d.mts');
    assert.ok(pkg.peerDependencies.three && pkg.peerDependenciesMeta.three.optional);
    assert.match(readFileSync(join(project, 'node_modules', 'dmc-decoder', pkg.types), 'utf8'), /export declare function createDecoder/);
  } finally {
    rmSync(tmp, { recursive: true, force: true });
  }
});
