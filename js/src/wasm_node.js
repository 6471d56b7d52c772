// The loader of dist/index.cjs, the default CommonJS entry (Node): the
// build createDecoder() picks is read from the file beside it (the FAMC
// module at once, so that decode() can switch to it).

function builtinWasm(k) {
  var path = require('path').join(__dirname, FILES[k]);
  return k > 1 ? require('fs').readFileSync(path) : fetchWasm(path);
}

// http(s): URLs are fetched; anything else is a path or a file: URL
function fetchWasm(url) {
  if (/^(https?|data|blob):/i.test(url)) return fetch(url);
  return require('fs').promises.readFile(url.slice(0, 5) === 'file:' ? require('url').fileURLToPath(url) : url);
}
