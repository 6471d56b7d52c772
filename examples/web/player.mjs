// player.mjs - the dmc web player: fetches a .dmc (?src=URL, a dropped or
// chosen file), decodes it as it arrives with the npm package dmc-decoder
// and plays from the moment the first segment is in; every position is
// reconstructed on the GPU (renderer.mjs).
//
// For tests and benchmarks the page keeps its state in `window.dmcPlayer`
// and logs "dmc:first-frame", "dmc:complete" and "dmc:error" to the console.
import { createDecoder } from 'dmc-decoder';
import { Renderer } from './renderer.mjs';
import { OrbitCamera } from './camera.mjs';

const $ = (id) => document.getElementById(id);
const canvas = $('view');
const params = new URLSearchParams(location.search);

const state = {
  source: null,
  loadStart: 0,        // performance.now() when the load began
  totalBytes: 0,       // Content-Length or file size (0: unknown)
  receivedBytes: 0,
  decodeMs: 0,         // time spent in the decoder (push/end), network excluded
  uploadMs: 0,         // packing and uploading segments to the GPU
  animation: null,
  firstFrame: null,    // {ms, bytes}: when the first frame was drawn
  complete: false,     // every byte decoded
  downloaded: false,   // every byte received
  error: null,
  playing: false,
  time: 0,             // seconds into the animation
  speed: 1,
  loop: true,
  frame: 0,            // the frame on screen
  framesDrawn: 0,      // draws that showed a frame
  renderFps: 0,
  generation: 0,       // a newer load cancels an older one
  smooth: params.get('shading') !== 'flat', // per-frame vertex normals (?shading=flat: face normals)
  segments: [],        // the decoded segments' arrays, for the normals
  normals: null,       // the vertex normals of normalsFrame
  normalsFrame: -1,
  map: null,           // the file's vertex map, when it has UVs (files made from glTF)
  textured: false,     // ?texture=URL loaded
};

let renderer = null, camera = null;
try {
  renderer = new Renderer(canvas);
  camera = new OrbitCamera(canvas);
  $('s-gpu').textContent = renderer.info.unmasked || renderer.info.renderer;
} catch (e) {
  showError(e.message);
}

// ---- user interface ----------------------------------------------------------------------

function fmtBytes(n) {
  if (n >= 1 << 20) return (n / (1 << 20)).toFixed(2) + ' MiB';
  if (n >= 1024) return (n / 1024).toFixed(1) + ' KiB';
  return n + ' B';
}

function showError(message) {
  state.error = message;
  $('error').textContent = message;
  $('error').hidden = false;
  console.log('dmc:error ' + message);
}

function updateStats() {
  const a = state.animation;
  $('s-size').textContent = state.totalBytes ? fmtBytes(state.totalBytes) + ' (' + state.totalBytes + ' bytes)' : 'unknown';
  $('s-received').textContent = fmtBytes(state.receivedBytes) +
    (state.totalBytes ? ' (' + (100 * state.receivedBytes / state.totalBytes).toFixed(0) + ' %)' : '');
  $('progress-bar').style.width = state.totalBytes ? (100 * state.receivedBytes / state.totalBytes) + '%' : '0';
  $('s-decode').textContent = state.decodeMs.toFixed(1) + ' ms';
  $('s-upload').textContent = state.uploadMs.toFixed(1) + ' ms';
  if (state.firstFrame) $('s-first').textContent = state.firstFrame.ms.toFixed(0) + ' ms, ' + fmtBytes(state.firstFrame.bytes);
  if (!a || !a.vertexCount) return;
  const size = state.totalBytes || (state.complete ? state.receivedBytes : 0);
  $('s-bpfv').textContent = size ? (size * 8 / (a.vertexCount * a.frameCount)).toFixed(3) : '–';
  $('s-mesh').textContent = a.vertexCount + ' / ' + a.triangleCount;
  $('s-frames').textContent = a.framesDecoded + ' / ' + a.frameCount;
  $('s-segments').textContent = a.segments.filter(Boolean).length + ' / ' + a.segmentCount +
    (a.segmentCount > 1 ? ' (' + Math.ceil(a.frameCount / a.segmentCount) + ' frames each)' : '');
  $('segment-note').hidden = a.segmentCount <= 1;
  // per segment: its basis vectors in so far, "of B" while it still refines
  const bs = [...new Set(a.segments.filter(Boolean).map((s) => s.positions ? 'none (FAMC)' :
    s.complete ? String(s.basisCount) : s.basisCount + ' of ' + s.basisTotal + ' (refining)'))];
  $('s-basis').textContent = bs.length ? bs.join(', ') : '–';
  $('s-fps').textContent = a.fps.toFixed(2);
  $('scrubber').max = String(a.frameCount - 1);
  $('scrubber').disabled = !a.framesDecoded;
  $('play').disabled = !a.framesDecoded;
}

function setPlaying(on) {
  state.playing = on;
  $('play').textContent = on ? 'Pause' : 'Play';
}

$('play').addEventListener('click', () => {
  const a = state.animation;
  if (!state.playing && a && !state.loop && state.frame >= a.frameCount - 1) state.time = 0;
  setPlaying(!state.playing);
});
$('speed').addEventListener('change', (e) => { state.speed = Number(e.target.value); });
$('loop').addEventListener('change', (e) => { state.loop = e.target.checked; });
$('scrubber').addEventListener('input', (e) => seek(Number(e.target.value)));
$('file').addEventListener('change', (e) => { if (e.target.files[0]) load({ file: e.target.files[0] }); });
window.addEventListener('keydown', (e) => {
  if (e.target.tagName === 'INPUT' && e.target.type !== 'range') return;
  if (e.code === 'Space') { e.preventDefault(); $('play').click(); }
  if (e.code === 'ArrowRight') seek(state.frame + 1);
  if (e.code === 'ArrowLeft') seek(state.frame - 1);
});
for (const ev of ['dragenter', 'dragover']) document.addEventListener(ev, (e) => {
  e.preventDefault();
  document.body.classList.add('dragging');
});
document.addEventListener('dragleave', (e) => { if (!e.relatedTarget) document.body.classList.remove('dragging'); });
document.addEventListener('drop', (e) => {
  e.preventDefault();
  document.body.classList.remove('dragging');
  const f = e.dataTransfer.files[0];
  if (f) load({ file: f });
});

function seek(frame) {
  const a = state.animation;
  if (!a || !a.framesDecoded) return;
  frame = Math.max(0, Math.min(a.framesDecoded - 1, frame | 0));
  state.time = (frame + 0.5) / a.fps;
  setPlaying(false);
  draw(frame);
}

// ---- drawing -----------------------------------------------------------------------------

// The frame's positions from its segment (the sum of js/src/index.d.ts,
// "Segment"; a FAMC segment has them as they are), then area-weighted
// vertex normals: a few ms a frame for pdance's 7061 vertices, done only
// when the frame changes.
function vertexNormals(frame) {
  const a = state.animation, V = a.vertexCount, tri = a.indices;
  const s = state.segments.find((g) => g && frame >= g.firstFrame && frame < g.firstFrame + g.frameCount);
  if (!s) return null;
  const F = s.frameCount, B = s.basisCount, t = frame - s.firstFrame;
  const n = state.normals && state.normals.length === V * 3 ? state.normals : new Float32Array(V * 3);
  const p = s.positions ? s.positions.subarray(t * V * 3, (t + 1) * V * 3) : new Float32Array(V * 3);
  for (let c = 0; c < 3 && !s.positions; c++) {
    const row = (c * F + t) * B, m = s.mean[c * F + t];
    for (let v = 0; v < V; v++) p[v * 3 + c] = m;
    for (let j = 0; j < B; j++) {
      const b = s.basis[row + j], f = s.features.subarray(j * V, j * V + V);
      for (let v = 0; v < V; v++) p[v * 3 + c] += f[v] * b;
    }
  }
  n.fill(0);
  for (let i = 0; i < tri.length; i += 3) {
    const a3 = tri[i] * 3, b3 = tri[i + 1] * 3, c3 = tri[i + 2] * 3;
    const ux = p[b3] - p[a3], uy = p[b3 + 1] - p[a3 + 1], uz = p[b3 + 2] - p[a3 + 2];
    const wx = p[c3] - p[a3], wy = p[c3 + 1] - p[a3 + 1], wz = p[c3 + 2] - p[a3 + 2];
    const nx = uy * wz - uz * wy, ny = uz * wx - ux * wz, nz = ux * wy - uy * wx;
    for (const k of [a3, b3, c3]) { n[k] += nx; n[k + 1] += ny; n[k + 2] += nz; }
  }
  for (let k = 0; k < n.length; k += 3) {
    const l = Math.hypot(n[k], n[k + 1], n[k + 2]);
    if (l > 0) { n[k] /= l; n[k + 1] /= l; n[k + 2] /= l; }
  }
  return n;
}

function draw(frame) {
  if (!renderer) return false;
  const aspect = canvas.clientWidth / Math.max(1, canvas.clientHeight);
  const t0 = performance.now();
  if (state.smooth && frame !== state.normalsFrame && state.animation) {
    const n = vertexNormals(frame);
    if (n) {
      renderer.setNormals(state.map ? state.map.gather(n) : n); // a seam's copies share their normal
      state.normals = n;
      state.normalsFrame = frame;
    }
  }
  const ok = renderer.render(frame, camera.view(), camera.projection(aspect));
  if (!ok) return false;
  state.frame = frame;
  state.framesDrawn++;
  $('frame-label').textContent = frame + ' / ' + (state.animation.frameCount - 1);
  if (document.activeElement !== $('scrubber')) $('scrubber').value = String(frame);
  if (!state.firstFrame) {
    renderer.gl.finish(); // the first frame's time includes the GPU's work
    const now = performance.now();
    state.firstFrame = { ms: now - state.loadStart, bytes: state.receivedBytes, decodeMs: state.decodeMs,
                         uploadMs: state.uploadMs, drawMs: now - t0, decoderReadyMs: state.decoderReadyMs,
                         headersMs: state.headersMs };
    console.log('dmc:first-frame ' + JSON.stringify(state.firstFrame));
    updateStats();
  }
  return true;
}

let lastTick = performance.now(), fpsCount = 0, fpsStart = lastTick;
function tick(now) {
  const dt = Math.min(0.25, (now - lastTick) / 1000);
  lastTick = now;
  const a = state.animation;
  if (a && a.framesDecoded > 0) {
    if (state.playing) {
      state.time += dt * state.speed;
      if (state.time * a.fps >= a.frameCount) {
        if (state.loop && a.framesDecoded === a.frameCount) state.time %= a.duration;
        else if (state.loop) state.time = a.framesDecoded / a.fps; // wait for the rest
        else { state.time = (a.frameCount - 0.5) / a.fps; setPlaying(false); }
      }
    }
    let frame = Math.min(a.frameCount - 1, Math.floor(state.time * a.fps));
    const waiting = frame >= a.framesDecoded;
    $('buffering').hidden = !waiting;
    if (waiting) { // hold at the last decoded frame until more arrives
      frame = a.framesDecoded - 1;
      state.time = (frame + 0.5) / a.fps;
    }
    draw(frame);
    fpsCount++;
  }
  if (now - fpsStart >= 1000) {
    state.renderFps = fpsCount * 1000 / (now - fpsStart);
    $('s-render').textContent = state.renderFps.toFixed(1);
    fpsCount = 0;
    fpsStart = now;
  }
  requestAnimationFrame(tick);
}
requestAnimationFrame(tick);

// ?texture=URL: an image the vertex map's UVs address (glTF convention)
function loadTexture(url) {
  const image = new Image();
  image.crossOrigin = 'anonymous';
  image.onload = () => {
    renderer.setTexture(image);
    state.textured = true;
    draw(state.frame);
  };
  image.onerror = () => console.log('dmc:error cannot load the texture ' + url);
  image.src = url;
}

// ---- loading -----------------------------------------------------------------------------

// the bounding box of the first segment's first, middle and last frames,
// from the CPU decoder (once, to aim the camera at where the mesh moves)
function frameCamera(a, seg) {
  const min = [Infinity, Infinity, Infinity], max = [-Infinity, -Infinity, -Infinity];
  const last = seg.firstFrame + seg.frameCount - 1;
  for (const f of new Set([seg.firstFrame, (seg.firstFrame + last) >> 1, last])) {
    const p = a.positionsAt(f);
    for (let i = 0; i < p.length; i += 3)
      for (let k = 0; k < 3; k++) { min[k] = Math.min(min[k], p[i + k]); max[k] = Math.max(max[k], p[i + k]); }
  }
  camera.fit(min, max, params.get('up') === 'z' ? 2 : 1);
}

function onEvent(ev, gen) {
  if (gen !== state.generation) return;
  const a = ev.animation;
  state.animation = a;
  if (ev.type === 'header') {
    // a file made from glTF draws its map's vertices, textured when the
    // page has ?texture=URL and the map carries UVs
    state.map = a.vertexMap && a.vertexMap.uvs ? a.vertexMap : null;
    renderer.setMesh(a.indices, a.vertexCount, state.map);
    if (state.map && params.get('texture')) loadTexture(params.get('texture'));
    state.segments = [];
    state.normals = null;
    state.normalsFrame = -1;
  } else if (ev.type === 'segment' || ev.type === 'preview') {
    // a preview shows the segment from the basis vectors in so far; each
    // later event replaces its textures, refining it in place
    const t0 = performance.now(), first = !state.segments[ev.index];
    renderer.addSegment(ev.segment);
    state.uploadMs += performance.now() - t0;
    state.segments[ev.index] = ev.segment; // its arrays are copies: they outlive releaseSegment
    state.normalsFrame = -1;
    if (first && (ev.index === 0 || !state.firstFrame)) {
      frameCamera(a, ev.segment);
      state.time = 0;
      setPlaying(params.get('autoplay') !== '0');
      draw(ev.segment.firstFrame); // now, not at the next animation frame
    } else if (!state.playing) {
      draw(state.frame);
    }
    // the GPU has it: the decoder's copy can go (bounded wasm memory)
    if (ev.type === 'segment') a.releaseSegment(ev.index);
  } else if (ev.type === 'end') {
    state.complete = true;
    console.log('dmc:complete ' + JSON.stringify({ ms: performance.now() - state.loadStart, decodeMs: state.decodeMs }));
  }
  updateStats();
}

// Opens the source: a ReadableStream of its bytes and its size if known.
async function open(src, signal) {
  if (src.file) return { body: src.file.stream(), size: src.file.size, name: src.file.name };
  const response = await fetch(src.url, { signal, cache: 'no-store' });
  if (!response.ok) throw new Error('cannot load ' + src.url + ': HTTP ' + response.status + ' ' + response.statusText);
  const size = Number(response.headers.get('Content-Length')) || 0;
  return { body: response.body, size, name: src.url };
}

let controller = null;
async function load(src) {
  if (controller) controller.abort();
  controller = new AbortController();
  const gen = ++state.generation;
  if (state.animation) state.animation.dispose(); // the previous file's wasm memory
  Object.assign(state, {
    source: src, loadStart: performance.now(), totalBytes: 0, receivedBytes: 0, decodeMs: 0, uploadMs: 0,
    animation: null, firstFrame: null, complete: false, downloaded: false, error: null, frame: 0, time: 0,
  });
  setPlaying(false);
  $('error').hidden = true;
  $('drop').hidden = true;
  if (!renderer) return showError('WebGL2 is not available: the player needs it');
  renderer.dispose();
  updateStats();
  let reader = null;
  try {
    // compiling the wasm and the request's round trip overlap
    const [decoder, { body, size, name }] = await Promise.all([
      createDecoder().then((d) => { state.decoderReadyMs = performance.now() - state.loadStart; return d; }),
      open(src, controller.signal).then((o) => { state.headersMs = performance.now() - state.loadStart; return o; })]);
    $('source').textContent = name;
    state.totalBytes = size;
    reader = body.getReader();
    // the decoder's time is what the loop spends outside reader.read()
    let waitMs = 0;
    async function* bytes() {
      for (;;) {
        const t = performance.now();
        const r = await reader.read();
        waitMs += performance.now() - t;
        if (gen !== state.generation) return;
        if (r.done) { state.downloaded = true; return; }
        state.receivedBytes += r.value.byteLength;
        updateStats();
        yield r.value;
      }
    }
    let t0 = performance.now();
    waitMs = 0;
    for await (const ev of decoder.stream(bytes())) {
      state.decodeMs += performance.now() - t0 - waitMs;
      if (gen !== state.generation) return;
      onEvent(ev, gen);
      // one task per segment: the page paints (and stays responsive) while a file decodes
      if (ev.type === 'segment' || ev.type === 'preview') await new Promise((r) => setTimeout(r, 0));
      t0 = performance.now();
      waitMs = 0;
    }
    updateStats();
  } catch (e) {
    if (gen !== state.generation || e.name === 'AbortError') return;
    if (reader) reader.cancel().catch(() => {});
    // DMCError messages name the status and what was wrong ("DMC_ERROR_BAD_DATA: ...")
    const decoded = state.animation && state.animation.framesDecoded;
    showError('Cannot play ' + (src.file ? src.file.name : src.url) + ':\n' + e.message +
              (decoded ? '\n(frames 0-' + (decoded - 1) + ' decoded before the error stay playable)' : ''));
    updateStats();
  }
}

// for tests and benchmarks (tests/browser): state, and the GPU's positions of a frame
window.dmcPlayer = {
  state,
  load: (url) => load({ url }),
  readPositions: (frame) => Array.from(renderer.readPositions(frame)),
  seek,
  play: () => setPlaying(true),
  pause: () => setPlaying(false),
  rendererInfo: renderer && renderer.info,
};

const src = params.get('src');
if (src) load({ url: src });
else $('drop').hidden = false;
