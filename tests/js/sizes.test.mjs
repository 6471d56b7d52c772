// Sizes: what a page fetches from the package (the default entry's JS and
// the one wasm file it loads, each gzip -9) stays within its budget, and
// docs/WASM.md's size table is what wasm/bench/sizes.mjs makes of the
// current js/dist, so that it cannot go stale. Sizes are deterministic: the
// same sources and tools give the same bytes.
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import { join } from 'node:path';
import { test } from 'node:test';
import { block } from '../../wasm/bench/doc.mjs';
import { measure, sizes, table } from '../../wasm/bench/sizes.mjs';
import { DIST, EMBEDDED_BUDGET, FAMC_BUDGET, LOADER_BUDGET, PAYLOAD_BUDGET, ROOT } from './helpers.mjs';

test('the default entry: its JS and one wasm build within the budget (gzip -9)', (t) => {
  const [simd, scalar] = sizes(DIST);
  for (const r of [simd, scalar]) {
    t.diagnostic(`${r.files.join(' + ')}: ${r.raw} B, gzip ${r.gzip} B (budget ${PAYLOAD_BUDGET}; issue 25's goal 30720)`);
    assert.ok(r.gzip <= PAYLOAD_BUDGET, `${r.files.join(' + ')}: ${r.gzip} B gzipped, over the budget of ${PAYLOAD_BUDGET} B`);
  }
  const js = measure(DIST, 'index.mjs').gzip;
  assert.ok(js <= LOADER_BUDGET, `index.mjs: ${js} B gzipped, over ${LOADER_BUDGET} B`);
});

test('the single-file entries within their budget', () => {
  const rows = sizes(DIST).filter((r) => ['embedded.mjs', 'dmc_decoder.js'].includes(r.files[0]));
  assert.equal(rows.length, 2);
  for (const r of rows)
    assert.ok(r.gzip <= EMBEDDED_BUDGET, `${r.files[0]}: ${r.gzip} B gzipped, over ${EMBEDDED_BUDGET} B`);
});

test('the FAMC module (fetched only for FAMC files) within its budget', (t) => {
  const famc = measure(DIST, 'dmc_decoder_famc.wasm');
  t.diagnostic(`dmc_decoder_famc.wasm: ${famc.raw} B, gzip ${famc.gzip} B (budget ${FAMC_BUDGET})`);
  assert.ok(famc.gzip <= FAMC_BUDGET, `dmc_decoder_famc.wasm: ${famc.gzip} B gzipped, over the budget of ${FAMC_BUDGET} B`);
  // the default entry's JS loads it by a literal URL, which bundlers find
  assert.ok(readFileSync(join(DIST, 'index.mjs'), 'utf8').includes("new URL('./dmc_decoder_famc.wasm',import.meta.url)"));
});

test("docs/WASM.md's size table is the current one (make wasm-sizes writes it)", () => {
  const doc = block(readFileSync(join(ROOT, 'docs', 'WASM.md'), 'utf8'), 'sizes');
  assert.notEqual(doc, null, 'docs/WASM.md has a <!-- sizes:begin --> ... <!-- sizes:end --> block');
  assert.equal(doc, table(DIST), 'docs/WASM.md: the size table is stale: run make wasm-sizes (or make wasm-bench)');
});
