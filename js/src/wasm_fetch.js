// The loader of dist/index.mjs, the default ES module: the build
// createDecoder() picks is the file beside the module, fetched and compiled
// while it downloads. A page fetches this JS and one wasm file (two for a
// FAMC file: the FAMC module too).

// Literal URLs relative to import.meta.url: the form bundlers (webpack 5,
// Vite, Parcel) find and copy; a CDN serves the files beside the module.
function builtinWasm(k) {
  var url = k > 1 ? new URL('./dmc_decoder_famc.wasm', import.meta.url) : k ? new URL('./dmc_decoder_simd.wasm', import.meta.url)
    : new URL('./dmc_decoder.wasm', import.meta.url);
  // Node 20.16+: the FAMC module read at once, so that decode() can switch to it
  if (k > 1 && url.protocol === 'file:' && typeof process === 'object' && process.getBuiltinModule)
    return process.getBuiltinModule('fs').readFileSync(url);
  return fetchWasm(url.href);
}

// Node cannot fetch file: URLs: the file is read instead. node:fs is
// imported only then, by a name no bundler resolves, so that browsers and
// their bundles never see it.
var NODE_FS = 'node:fs/promises';
function fetchWasm(url) {
  if (url.slice(0, 5) !== 'file:') return fetch(url);
  return import(/* webpackIgnore: true */ /* @vite-ignore */ NODE_FS).then(function (fs) { return fs.readFile(new URL(url)); });
}
