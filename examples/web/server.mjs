// server.mjs - the small static server of `make demo` and tests/browser.
// Node only, no npm dependencies.
//
//   node examples/web/server.mjs [--port N] [--host H] [--throttle KBITS]
//        [--throttle-prefix /data/] [--mount /prefix=DIR]... [--open PATH]
//
// Serves examples/web/ at /, js/dist/ at /dist/ (the npm package the page
// imports), build/node/node_modules/{three,meshoptimizer} at /vendor/ (for
// three.html and gltf.html) and every --mount DIR at its prefix (the
// encoded files). Port 0
// picks a free port. It prints one line "dmc demo: http://HOST:PORT/PATH"
// (PATH from --open) and serves until stopped.
//
// --throttle KBITS limits each response body to KBITS kilobits per second
// (10000 is a 10 Mbit/s link), sent in slices every 10 ms, so a page sees
// a file arrive the way it would over that link. With --throttle-prefix P
// only paths under P are throttled (the data, not the page and its code).
//
// As a module: startServer(options) resolves to {url, port, close(), events};
// events is an EventEmitter with 'served' {path, bytes, startMs, endMs}
// after a body's last byte has been written (tests use it to know when the
// last byte left).
import { createServer } from 'node:http';
import { createReadStream, statSync } from 'node:fs';
import { EventEmitter } from 'node:events';
import { dirname, extname, join, resolve, sep } from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';
import { performance } from 'node:perf_hooks';

const HERE = dirname(fileURLToPath(import.meta.url));
const ROOT = resolve(HERE, '..', '..');

export const MIME = {
  '.html': 'text/html; charset=utf-8',
  '.js': 'text/javascript; charset=utf-8',
  '.mjs': 'text/javascript; charset=utf-8',
  '.cjs': 'text/javascript; charset=utf-8',
  '.css': 'text/css; charset=utf-8',
  '.json': 'application/json',
  '.map': 'application/json',
  '.wasm': 'application/wasm',
  '.dmc': 'application/octet-stream',
  '.glb': 'model/gltf-binary',
  '.gltf': 'model/gltf+json',
  '.bin': 'application/octet-stream',
  '.png': 'image/png',
  '.svg': 'image/svg+xml',
  '.txt': 'text/plain; charset=utf-8',
  '.ts': 'text/plain; charset=utf-8',
};

// Resolves a URL path against the mounts (longest prefix first); null if
// nothing matches or the path tries to leave its directory.
function locate(mounts, urlPath) {
  let path;
  try { path = decodeURIComponent(urlPath); } catch { return null; }
  for (const [prefix, dir] of mounts) {
    if (!(path === prefix.replace(/\/$/, '') || path.startsWith(prefix))) continue;
    let rel = path.slice(prefix.length);
    if (rel === '' || rel.endsWith('/')) rel += 'index.html';
    const file = resolve(dir, '.' + sep + rel);
    if (file !== dir && !file.startsWith(dir + sep)) return null;
    return file;
  }
  return null;
}

// Copies a read stream to the response at `kbits` kilobits per second (0: unlimited).
function send(stream, res, kbits, onDone) {
  let sent = 0;
  const finish = () => onDone(sent);
  if (!kbits) {
    stream.on('data', (c) => { sent += c.length; });
    stream.pipe(res);
    res.on('finish', finish);
    return;
  }
  const perTick = Math.max(1, Math.round(kbits * 1000 / 8 / 100)); // bytes per 10 ms
  const t0 = performance.now();
  let pending = Buffer.alloc(0), ended = false, timer = null;
  stream.on('data', (c) => {
    pending = pending.length ? Buffer.concat([pending, c]) : c;
    if (pending.length > 4 * perTick) stream.pause();
  });
  stream.on('end', () => { ended = true; });
  stream.on('error', () => res.destroy());
  res.on('close', () => { clearInterval(timer); stream.destroy(); });
  timer = setInterval(() => {
    // how much the link would have carried by now, less what went already
    const allowed = Math.floor((performance.now() - t0) / 10 * perTick) - sent;
    if (allowed > 0 && pending.length) {
      const n = Math.min(allowed, pending.length);
      const slice = pending.subarray(0, n);
      pending = pending.subarray(n);
      sent += n;
      if (ended && pending.length === 0) {
        clearInterval(timer);
        res.end(slice, finish);
        return;
      }
      res.write(slice);
      if (pending.length < 2 * perTick) stream.resume();
    } else if (ended && pending.length === 0) {
      clearInterval(timer);
      res.end(finish);
    }
  }, 10);
}

export function startServer(options = {}) {
  const kbits = Number(options.throttle || 0);
  const throttled = (path) => !options.throttlePrefix || path.startsWith(options.throttlePrefix);
  const mounts = [['/dist/', resolve(ROOT, 'js', 'dist')]];
  // three.js and meshoptimizer from `make web-npm`, for three.html and gltf.html
  for (const pkg of ['three', 'meshoptimizer']) mounts.push(['/vendor/' + pkg + '/', resolve(ROOT, 'build', 'node', 'node_modules', pkg)]);
  for (const [prefix, dir] of options.mounts || []) mounts.push([prefix.endsWith('/') ? prefix : prefix + '/', resolve(dir)]);
  mounts.push(['/', resolve(options.root || HERE)]);
  mounts.sort((a, b) => b[0].length - a[0].length);
  const events = new EventEmitter();
  const server = createServer((req, res) => {
    const url = new URL(req.url, 'http://x');
    const file = locate(mounts, url.pathname);
    let st = null;
    try { st = file && statSync(file); } catch { st = null; }
    if (st && st.isDirectory()) {
      res.writeHead(301, { Location: url.pathname + '/' + url.search });
      res.end();
      return;
    }
    if (!st || !st.isFile() || (req.method !== 'GET' && req.method !== 'HEAD')) {
      res.writeHead(st ? 405 : 404, { 'Content-Type': 'text/plain; charset=utf-8' });
      res.end(st ? 'method not allowed\n' : 'not found: ' + url.pathname + '\n');
      return;
    }
    res.writeHead(200, {
      'Content-Type': MIME[extname(file).toLowerCase()] || 'application/octet-stream',
      'Content-Length': st.size,
      'Cache-Control': 'no-store',
      'X-Content-Type-Options': 'nosniff',
    });
    if (req.method === 'HEAD') { res.end(); return; }
    const startMs = performance.now();
    send(createReadStream(file), res, throttled(url.pathname) ? kbits : 0, (bytes) => {
      events.emit('served', { path: url.pathname, bytes, size: st.size, startMs, endMs: performance.now() });
    });
  });
  return new Promise((resolvePromise, reject) => {
    server.on('error', reject);
    server.listen(Number(options.port || 0), options.host || '127.0.0.1', () => {
      const { port } = server.address();
      const host = options.host && options.host !== '0.0.0.0' ? options.host : '127.0.0.1';
      resolvePromise({
        port,
        url: 'http://' + (host.includes(':') ? '[' + host + ']' : host) + ':' + port + '/',
        events,
        close: () => new Promise((r) => { server.closeAllConnections(); server.close(() => r()); }),
      });
    });
  });
}

function usage() {
  console.error('usage: node examples/web/server.mjs [--port N] [--host H] [--throttle KBITS] [--throttle-prefix P] [--mount /prefix=DIR]... [--open PATH]');
  process.exit(2);
}

async function main(argv) {
  const o = { mounts: [], port: 8080 };
  let open = '';
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i], v = argv[i + 1];
    if (a === '--port' && v !== undefined) { o.port = Number(v); i++; }
    else if (a === '--host' && v !== undefined) { o.host = v; i++; }
    else if (a === '--throttle' && v !== undefined) { o.throttle = Number(v); i++; }
    else if (a === '--throttle-prefix' && v !== undefined) { o.throttlePrefix = v; i++; }
    else if (a === '--mount' && v && v.includes('=')) { o.mounts.push(v.split(/=(.*)/s).slice(0, 2)); i++; }
    else if (a === '--open' && v !== undefined) { open = v.replace(/^\//, ''); i++; }
    else usage();
  }
  if (!Number.isInteger(o.port) || o.port < 0 || !(Number(o.throttle || 0) >= 0)) usage();
  let s;
  try {
    s = await startServer(o);
  } catch (e) {
    // a busy port is the usual failure (a demo still running): say what to do, not a stack trace
    if (!e || e.code !== 'EADDRINUSE') throw e;
    console.error('dmc demo: port ' + o.port + ' is in use: run with PORT=another (e.g. make demo PORT=' + (o.port + 1) + ')');
    process.exit(1);
  }
  console.log('dmc demo: ' + s.url + open + (o.throttle ? '   (throttled to ' + o.throttle + ' kbit/s)' : ''));
  console.log('Ctrl-C stops the server.');
}

if (import.meta.url === pathToFileURL(process.argv[1] || '').href) main(process.argv.slice(2));
