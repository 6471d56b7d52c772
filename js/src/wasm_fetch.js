// The loader of dist/index.mjs, the default ES module: the build
// createDecoder() picks is the file beside the module, fetched and compiled
// while it downloads. A page fetches this JS and one wasm file.

// Literal URLs relative to import.meta.url: the form bundlers (webpack 5,
// Vite, Parcel) find and copy; a CDN serves the files beside the module.
function builtinWasm(simd) {
  return fetchWasm(simd ? new URL('./dmc_decoder_simd.wasm', import.meta.url).href
                        : new URL('./dmc_decoder.wasm', import.meta.url).href);
}

// Node cannot fetch file: URLs: the file is read instead. node:fs is
// imported only then, by a name no bundler resolves, so that browsers and
// their bundles never see it.
var NODE_FS = 'node:fs/promises';
function fetchWasm(url) {
  if (url.slice(0, 5) !== 'file:') return fetch(url);
  return import(/* webpackIgnore: true */ /* @vite-ignore */ NODE_FS).then(function (fs) { return fs.readFile(new URL(url)); });
}
