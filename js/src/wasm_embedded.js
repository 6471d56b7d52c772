// The loader of the single-file entries (dist/embedded.mjs, embedded.cjs and
// the classic script dist/dmc_decoder.js): the wasm builds are inside the
// JS as base64, so there is nothing to locate or serve, and nothing but
// ECMAScript and WebAssembly is needed (fetch only for a URL the caller gives).
var WASM_BASE64 = '@WASM_BASE64@';
var WASM_SIMD_BASE64 = '@WASM_SIMD_BASE64@'; // '' when the package has no SIMD build
// the FAMC module (scalar, for every engine: docs/WASM.md), compiled when a FAMC file comes
var WASM_FAMC_BASE64 = '@WASM_FAMC_BASE64@';

function base64Bytes(s) {
  var alphabet = 'ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/';
  var table = new Uint8Array(128), n = s.length, i, j = 0;
  for (i = 0; i < 64; i++) table[alphabet.charCodeAt(i)] = i;
  var pad = n > 0 && s.charCodeAt(n - 1) === 61 ? (s.charCodeAt(n - 2) === 61 ? 2 : 1) : 0;
  var out = new Uint8Array((n >> 2) * 3 - pad);
  for (i = 0; i < n; i += 4) {
    var v = table[s.charCodeAt(i)] << 18 | table[s.charCodeAt(i + 1)] << 12 |
            table[s.charCodeAt(i + 2)] << 6 | table[s.charCodeAt(i + 3)];
    out[j++] = v >> 16;
    if (j < out.length) out[j++] = v >> 8 & 255;
    if (j < out.length) out[j++] = v & 255;
  }
  return out;
}

function builtinWasm(k) {
  return base64Bytes(k > 1 ? WASM_FAMC_BASE64 : k ? WASM_SIMD_BASE64 : WASM_BASE64);
}

function fetchWasm(url) {
  return fetch(url);
}
