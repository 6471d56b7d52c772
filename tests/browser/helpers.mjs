// Shared by tests/browser and the web benchmark (tests/bench/web_first_frame.mjs):
// Debian's Chromium driven by playwright-core (installed by the Makefile into
// build/node, never a downloaded browser), the player's server, test data.
import { execFileSync } from 'node:child_process';
import { existsSync, mkdirSync, readFileSync } from 'node:fs';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';

export const ROOT = resolve(dirname(fileURLToPath(import.meta.url)), '..', '..');
export const OUT = resolve(ROOT, process.env.OUT || 'build/release');
export const SHARED = process.env.DMC_SHARED_DATA || join(ROOT, '..', 'shared', 'data');
export const NODE_MODULES = join(ROOT, 'build', 'node', 'node_modules');
export const CHROMIUM = process.env.CHROMIUM || '/usr/bin/chromium';
export const ARTEFACTS = join(ROOT, 'build', 'browser');

// What is missing to run a browser, or null.
export function missing() {
  if (!existsSync(join(NODE_MODULES, 'playwright-core', 'package.json')))
    return 'playwright-core is not in build/node (make test installs it)';
  if (!existsSync(CHROMIUM)) return CHROMIUM + ' is missing (Debian package chromium, make deps)';
  if (!existsSync(join(ROOT, 'js', 'dist', 'index.mjs'))) return 'js/dist is not built (make js)';
  if (!existsSync(join(OUT, 'bin', 'dmcenc'))) return OUT + '/bin/dmcenc is not built';
  return null;
}

// Headless Chromium with WebGL2 on SwiftShader (there is no GPU).
export async function launch() {
  const { chromium } = await import(pathToFileURL(join(NODE_MODULES, 'playwright-core', 'index.mjs')).href);
  return chromium.launch({
    executablePath: CHROMIUM,
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking',
           '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
    timeout: 30000,
  });
}

// Encodes IN (.pc2 with .obj beside it) into DIR/NAME.dmc; returns the path.
export function encode(input, dir, name, args = []) {
  mkdirSync(dir, { recursive: true });
  const out = join(dir, name + '.dmc');
  const mesh = input.replace(/\.[^.]*$/, '.obj');
  execFileSync(join(OUT, 'bin', 'dmcenc'), [input, ...(existsSync(mesh) ? ['--mesh', mesh] : []), '-o', out, '-q', ...args]);
  return out;
}

// The animation the browser tests play: pdance when ../shared/data has it,
// else the project's generated sample; in several segments (whose chunks
// the error tests damage), or encoded with `args` (with [], the encoder's
// defaults: one segment, shown from its first basis vector; name -one).
export function testAnimation(dir, args) {
  const pdance = join(SHARED, 'seq', 'pdance.pc2'), one = args !== undefined;
  if (existsSync(pdance))
    return { name: one ? 'pdance-one' : 'pdance', file: encode(pdance, dir, one ? 'pdance-one' : 'pdance', one ? args : ['--segment', '50']) };
  const sample = join(dir, 'sample.pc2');
  if (!existsSync(sample))
    execFileSync(process.execPath, [join(ROOT, 'examples', 'sample', 'make_sample.mjs'), join(dir, 'sample')]);
  return { name: one ? 'sample-one' : 'sample', file: encode(sample, dir, one ? 'sample-one' : 'sample', one ? args : ['--segment', '20']) };
}

// The chunks of a .dmc file, as the JS suites read them
export { chunks, crc32 } from '../js/helpers.mjs';

export function read(path) {
  return new Uint8Array(readFileSync(path));
}

// The pixel differences of two RGBA readPixels images a and b of the test
// pages (three.test.mjs, gltf_plugin.test.mjs): per pixel the largest
// channel difference; its max, mean, the shares of pixels over 0, 2 and 8;
// and b's pixels that are not the pages' background 0x1c1f24 (lit) in how
// many shades. It runs in the page: each PAGE inlines its source
// (`${pixelDiff}`), so it uses nothing outside itself.
export function pixelDiff(a, b) {
  let max = 0, over0 = 0, over2 = 0, over8 = 0, sum = 0, lit = 0;
  const levels = new Set();
  for (let i = 0; i < a.length; i += 4) {
    const d = Math.max(Math.abs(a[i] - b[i]), Math.abs(a[i + 1] - b[i + 1]), Math.abs(a[i + 2] - b[i + 2]));
    max = Math.max(max, d);
    sum += d;
    if (d > 0) over0++;
    if (d > 2) over2++;
    if (d > 8) over8++;
    if (Math.abs(b[i] - 28) + Math.abs(b[i + 1] - 31) + Math.abs(b[i + 2] - 36) > 24) { lit++; levels.add(b[i] >> 2); }
  }
  const n = a.length / 4;
  return { max, mean: sum / n, over0: over0 / n, over2: over2 / n, over8: over8 / n, lit: lit / n, shades: levels.size };
}
