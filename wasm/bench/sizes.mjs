// sizes.mjs - what a page fetches from the package, raw and gzip -9: the
// size table of docs/WASM.md (`make wasm-bench`, `make wasm-sizes`), and
// the figures tests/js/sizes.test.mjs holds to its budget.
//
//   node wasm/bench/sizes.mjs [--dist js/dist] [--write docs/WASM.md]
//
// Prints the table; with --write also puts it between the file's
// `<!-- sizes:begin -->` and `<!-- sizes:end -->`. gzip is node's zlib at
// level 9, each file on its own (a browser fetches them separately): a pure
// function of the files, so a test can check that the doc is current.
import { readFileSync } from 'node:fs';
import { join } from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';
import { gzipSync } from 'node:zlib';
import { spliceFile } from './doc.mjs';

export const DIST = join(fileURLToPath(import.meta.url), '..', '..', '..', 'js', 'dist');

// raw and gzipped bytes of one file of dist/
export function measure(dist, name) {
  const bytes = readFileSync(join(dist, name));
  return { raw: bytes.length, gzip: gzipSync(bytes, { level: 9 }).length };
}

// The rows: each entry's files, what the page fetches, summed. The first
// two are the default entry (its budget: PAYLOAD_BUDGET), then the
// single-file entries, then what a FAMC file adds (the FAMC module).
export function sizes(dist = DIST) {
  const entries = [
    ['default entry (`dmc-decoder`), engines with SIMD', ['index.mjs', 'dmc_decoder_simd.wasm']],
    ['default entry, engines without SIMD', ['index.mjs', 'dmc_decoder.wasm']],
    ['`dmc-decoder/embedded` (both builds and the FAMC module inside, base64)', ['embedded.mjs']],
    ['classic script `dmc_decoder.js` (embedded; `embedded.cjs` requires it)', ['dmc_decoder.js']],
    ['the FAMC module, fetched only for a FAMC file (default entry)', ['dmc_decoder_famc.wasm']],
    ['default entry playing a FAMC file, engines with SIMD', ['index.mjs', 'dmc_decoder_simd.wasm', 'dmc_decoder_famc.wasm']],
  ];
  return entries.map(([what, files]) => {
    const each = files.map((f) => measure(dist, f));
    return { what, files, raw: each.reduce((s, x) => s + x.raw, 0), gzip: each.reduce((s, x) => s + x.gzip, 0),
             each: Object.fromEntries(files.map((f, i) => [f, each[i]])) };
  });
}

const n = (x) => String(x).replace(/\B(?=(\d{3})+$)/g, ',');

// The Markdown table (ends with a newline).
export function table(dist = DIST) {
  const lines = ['| what a page fetches | files | raw | gzip -9 |', '|---|---|---:|---:|'];
  for (const r of sizes(dist)) {
    const files = r.files.map((f) => `\`${f}\` ${n(r.each[f].raw)} / ${n(r.each[f].gzip)}`).join(' + ');
    lines.push(`| ${r.what} | ${files} | ${n(r.raw)} B | **${n(r.gzip)} B** |`);
  }
  return lines.join('\n') + '\n';
}

if (import.meta.url === pathToFileURL(process.argv[1] || '').href) {
  let dist = DIST, write = null;
  for (let i = 2; i < process.argv.length; i += 2) {
    if (process.argv[i] === '--dist') dist = process.argv[i + 1];
    else if (process.argv[i] === '--write') write = process.argv[i + 1];
    else {
      console.error('usage: node wasm/bench/sizes.mjs [--dist js/dist] [--write docs/WASM.md]');
      process.exit(2);
    }
  }
  const text = table(dist);
  process.stdout.write(text);
  if (write) spliceFile(write, 'sizes', text);
}
