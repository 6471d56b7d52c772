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
