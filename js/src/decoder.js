// dmc-decoder: the body shared by every entry of the package. wasm/pack.mjs
// inserts one of the loaders at @LOADER@ (wasm_fetch.js: dist/index.mjs,
// wasm_node.js: dist/index.cjs, wasm_embedded.js: dist/embedded.mjs and the
// classic script dist/dmc_decoder.js), wraps the whole in a function, fills
// in the @...@ placeholders and returns the API object this file ends with.
//
// The body uses nothing but ECMAScript and WebAssembly; a loader defines
// builtinWasm(k), the package's own build FILES[k] (a Response, bytes or a
// promise of either; bytes when it has them at hand, so that decode() can
// compile the FAMC module at once), and fetchWasm(url), a URL the caller gave.
'use strict';

var SIMD_BY_DEFAULT = '@SIMD_BY_DEFAULT@' === 'true';
var VERSION = '@VERSION@';
var BUILD = '@BUILD@'; // JSON: sizes and SHA-256 of the package's wasm builds
// scalar, SIMD; then the FAMC module (scalar: the whole decoder, FAMC
// included), which the default builds (made with DMC_NO_FAMC) leave out:
// loaded only for a file in FAMC mode (docs/WASM.md)
var FILES = ['dmc_decoder.wasm', 'dmc_decoder_simd.wasm', 'dmc_decoder_famc.wasm'];

// @LOADER@ (pack.mjs puts the entry's loader here, before anything runs)

// ---- status codes (include/dmc.h) ---------------------------------------------------

var STATUS_NAMES = [
  'DMC_OK', 'DMC_ERROR_INVALID_ARGUMENT', 'DMC_ERROR_OUT_OF_MEMORY', 'DMC_ERROR_IO',
  'DMC_ERROR_FORMAT', 'DMC_ERROR_TRUNCATED', 'DMC_ERROR_BAD_DATA', 'DMC_ERROR_MISMATCH',
  'DMC_ERROR_TOO_LARGE', 'DMC_ERROR_UNSUPPORTED'
];
var STATUS = {};
for (var i = 0; i < STATUS_NAMES.length; i++) STATUS[STATUS_NAMES[i]] = i;

// An error of the decoder or of its use. `status` is the decoder's status
// name (e.g. 'DMC_ERROR_TRUNCATED'), `code` its number, `detail` the
// decoder's sentence; `message` is 'STATUS: detail'.
class DMCError extends Error {
  constructor(status, detail) {
    super(status + ': ' + detail);
    this.name = 'DMCError';
    this.status = status;
    this.code = STATUS[status] === undefined ? -1 : STATUS[status];
    this.detail = detail;
  }
}

function invalid(detail) {
  return new DMCError('DMC_ERROR_INVALID_ARGUMENT', detail);
}

// ---- bytes -----------------------------------------------------------------------------

function tag(x) {
  return Object.prototype.toString.call(x);
}

// Uint8Array view of an ArrayBuffer, a typed array, a DataView or a Node
// Buffer (checked without instanceof, so values from other realms work).
function asBytes(chunk, what) {
  if (ArrayBuffer.isView(chunk)) return new Uint8Array(chunk.buffer, chunk.byteOffset, chunk.byteLength);
  var t = tag(chunk);
  if (t === '[object ArrayBuffer]' || t === '[object SharedArrayBuffer]') return new Uint8Array(chunk);
  throw new TypeError((what || 'dmc-decoder') + ': expected bytes (Uint8Array, ArrayBuffer or a view), got ' +
                      (chunk === null ? 'null' : typeof chunk));
}

// UTF-8 (lenient) from wasm memory, up to the first NUL.
function cString(u8, ptr) {
  var end = ptr, s = '', i;
  while (u8[end] !== 0) end++;
  if (typeof TextDecoder !== 'undefined') return new TextDecoder().decode(u8.subarray(ptr, end));
  for (i = ptr; i < end; i++) s += String.fromCharCode(u8[i] < 128 ? u8[i] : 0xFFFD);
  return s;
}

// ---- the wasm instance -------------------------------------------------------------------

// One malloc'd scratch block per instance holds the structs the C functions
// write: dmc_error at 0 (516 bytes), dmc_event at 520, dmc_stream_info at
// 528, dmc_segment_view at 584, dmc_vertex_map at 624. wasm/layout_check.c
// fails the wasm build if the wasm32 layout of those structs differs from
// these offsets.
var EVENT_OFF = 520, INFO_OFF = 528, VIEW_OFF = 584, VMAP_OFF = 624, SCRATCH_SIZE = 648;
var PIECE = 1 << 20; // bytes copied into wasm per dmc_decoder_push

// ---- loading the wasm ------------------------------------------------------------------

// (module (memory 0) (func (result v128) (memory.copy (i32.const 0) (i32.const 0)
// (i32.const 0)) (drop (i32.extend8_s (i32.const 0))) (v128.const i32x4 0 0 0 0))):
// it validates exactly where the engine has fixed-width SIMD, bulk memory
// and sign extension, all the SIMD build needs beyond the scalar one
// (emcc's wasm-opt validates it with no more; every engine with SIMD has
// the other two)
var SIMD_PROBE = [0, 97, 115, 109, 1, 0, 0, 0, 1, 5, 1, 96, 0, 1, 123, 3, 2, 1, 0, 5, 3, 1, 0, 0, 10, 36, 1, 34, 0,
                  65, 0, 65, 0, 65, 0, 252, 10, 0, 0, 65, 0, 192, 26, 253, 12,
                  0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 11];

var simdValid = null;
function simdSupported() {
  if (!JSON.parse(BUILD).simd) return false; // a package built with WASM_SIMD=0
  if (simdValid === null) {
    try { simdValid = WebAssembly.validate(new Uint8Array(SIMD_PROBE)); } catch (e) { simdValid = false; }
  }
  return simdValid;
}

// compileStreaming compiles while the bytes arrive, but only from a response
// typed application/wasm: from a server that sends another type the bytes
// are compiled after the download, rather than failing.
function compileResponse(res) {
  if (!res.ok) throw new DMCError('DMC_ERROR_IO', 'HTTP ' + res.status + ' for ' + (res.url || 'the wasm'));
  var type = (res.headers.get('Content-Type') || '').split(';')[0].trim().toLowerCase();
  if (type === 'application/wasm' && typeof WebAssembly.compileStreaming === 'function')
    return WebAssembly.compileStreaming(res);
  return res.arrayBuffer().then(function (b) { return WebAssembly.compile(b); });
}

// A WebAssembly.Module from a module, a fetch Response or bytes.
function compileAny(x) {
  if (tag(x) === '[object WebAssembly.Module]') return x;
  if (x && typeof x.arrayBuffer === 'function' && x.headers) return compileResponse(x);
  return WebAssembly.compile(asBytes(x, 'createDecoder: wasm'));
}

// a file or URL that could not be read is a DMCError naming it
function ioError(what) {
  return function (e) {
    throw e instanceof DMCError ? e : new DMCError('DMC_ERROR_IO', 'cannot load ' + what + ': ' + (e && e.message || e));
  };
}

// The package's own builds, compiled once per build and shared by every
// decoder (a failed load is tried again by the next createDecoder()).
// sync: the Module now (from bytes the loader has at hand), else undefined.
var compiled = {}, modules = {};
function builtin(key, sync) {
  var m = modules[key], b;
  if (!m && !compiled[key]) {
    try {
      b = builtinWasm(key);
      if (sync && ArrayBuffer.isView(b)) return (modules[key] = new WebAssembly.Module(b));
    } catch (e) {
      b = Promise.reject(e);
    }
    compiled[key] = Promise.resolve(b).catch(ioError(FILES[key])).then(compileAny)
      .then(function (x) { return (modules[key] = x); });
    compiled[key].catch(function () { compiled[key] = null; });
  }
  return sync ? m : m ? Promise.resolve(m) : compiled[key];
}

var IMPORTS = { env: { emscripten_notify_memory_growth: function () {} } };

// options.wasm: a URL, a Response, bytes or a Module, or a function of the
// file name returning one (or a promise of one). Not cached: the caller
// holds what it gave.
function given(source, file) {
  return Promise.resolve(typeof source === 'function' ? source(file) : source).then(function (s) {
    if (typeof s === 'string' || tag(s) === '[object URL]') return Promise.resolve(fetchWasm(String(s))).catch(ioError(String(s)));
    if (tag(s) === '[object WebAssembly.Module]' || s && typeof s.arrayBuffer === 'function' && s.headers ||
        ArrayBuffer.isView(s) || tag(s) === '[object ArrayBuffer]') return s;
    throw new TypeError('createDecoder: wasm must be a URL, a Response, bytes, a WebAssembly.Module or a function of the file name');
  }).then(compileAny);
}

class Wasm {
  constructor(instance, maxMemory) {
    var e = instance.exports;
    this.e = e;
    this.maxMemory = maxMemory;
    this.memory = e.memory;
    this.buffer = null;
    if (e._initialize) e._initialize();
    this.scratch = this.malloc(SCRATCH_SIZE);
    this.clearError();
    this.input = 0;
    this.inputSize = 0;
  }
  u8() {
    if (this.buffer !== this.memory.buffer) {
      this.buffer = this.memory.buffer;
      this.U8 = new Uint8Array(this.buffer);
      this.U32 = new Uint32Array(this.buffer);
      this.I32 = new Int32Array(this.buffer);
      this.F32 = new Float32Array(this.buffer);
      this.F64 = new Float64Array(this.buffer);
    }
    return this.U8;
  }
  malloc(n) {
    var p = this.e.malloc(n) >>> 0;
    if (!p) throw new DMCError('DMC_ERROR_OUT_OF_MEMORY', 'out of WebAssembly memory for ' + n + ' bytes');
    return p;
  }
  free(p) {
    if (p) this.e.free(p);
  }
  // The DMCError for a failed call: its status, and the sentence it wrote
  // into the dmc_error at scratch (cleared again for the next call).
  fail(status) {
    var u8 = this.u8();
    var name = cString(u8, this.e.dmc_status_string(status) >>> 0);
    var detail = cString(u8, this.scratch + 4) || name;
    this.clearError();
    return new DMCError(name, detail);
  }
  clearError() {
    this.u8();
    this.I32[this.scratch >> 2] = 0;
    this.U8[this.scratch + 4] = 0;
  }
  // copies bytes into the reusable input area and returns its address
  stage(bytes) {
    if (bytes.length > this.inputSize) {
      this.free(this.input);
      this.input = 0;
      this.inputSize = 0;
      this.input = this.malloc(bytes.length);
      this.inputSize = bytes.length;
    }
    this.u8().set(bytes, this.input);
    return this.input;
  }
}

var registry = typeof FinalizationRegistry === 'function'
  ? new FinalizationRegistry(function (held) { held.release(); })
  : null;

// ---- one file being decoded -------------------------------------------------------------

// Owns one C dmc_decoder; what it decodes is published on its Animation.
class Session {
  constructor(decoder, options) {
    this.d = decoder;
    this.finished = false;
    this.error = null;
    this.seen = false; // an event (and so the animation) has been handed out
    this.held = { ptr: 0, frame: 0, w: null, release: function () {
      if (this.ptr) { this.w.e.dmc_decoder_destroy(this.ptr); this.ptr = 0; }
      if (this.frame) { this.w.free(this.frame); this.frame = 0; }
    } };
    // the bytes so far, kept (not decoded) until HEAD's coding mode is in
    // (null once the module is picked); wait: a FAMC file's module is loading
    this.kept = new Uint8Array(0);
    this.wait = null;
    this.open(decoder._w);
    this.animation = new Animation(this, options || {});
    if (registry) registry.register(this.animation, this.held, this.held);
  }

  // a C decoder in instance w
  open(w) {
    var st = w.e.dmc_decoder_create(0, w.scratch + EVENT_OFF, w.scratch);
    if (st !== 0) throw w.fail(st);
    w.u8();
    this.w = this.held.w = w;
    this.ptr = this.held.ptr = w.U32[(w.scratch + EVENT_OFF) >> 2];
    // the cap is the C decoder's: a file that needs more fails before the
    // allocation, so the instance's memory does not grow for it
    st = w.maxMemory ? w.e.dmc_decoder_set_memory_limit(this.ptr, BigInt(w.maxMemory), w.scratch) : 0;
    if (st !== 0) {
      this.held.release();
      throw w.fail(st);
    }
  }

  // Picks the module once the bytes reach HEAD's coding mode and patch size
  // (signature 8 bytes, chunk header 8, then u32s at payload bytes 28 and
  // 32: file bytes 44 and 48; encoders write HEAD first, and the FAMC
  // module reads every file anyway): FAMC (mode 2) and patches (a big
  // mesh) go to the FAMC module, the whole decoder, when it is at hand;
  // then the kept bytes are decoded. `end`: no more bytes will come.
  pick(end) {
    var k = this.kept, self = this, w, h = k.length > 51 && new DataView(k.buffer);
    if (!h && !end) return;
    if (h && (h.getUint32(44, true) === 2 || h.getUint32(48, true) !== 0) && !(w = this.d._famcNow())) {
      this.wait = this.wait || this.d.loadFamc().catch(function (e) { self.error = e; });
      if (!end) return;
      // a synchronous call cannot wait for the download
      var e = new DMCError('DMC_ERROR_UNSUPPORTED', 'a FAMC file or one with patches: await decoder.loadFamc()');
      e.famc = this.wait;
      throw e;
    }
    this.kept = this.wait = null;
    if (w) {
      this.held.release();
      this.open(w);
    }
    this.feed(k);
  }

  alive() {
    if (!this.held.ptr) throw invalid('the animation was disposed');
  }

  // before decoding more: alive, and no error so far (the first one sticks)
  check() {
    this.alive();
    if (this.error) throw this.error;
  }

  // Copies at most PIECE bytes into the C decoder (nothing is decoded yet).
  feed(bytes) {
    var w = this.w;
    this.check();
    if (this.finished) throw invalid('push after the end of the stream');
    var k = this.kept;
    if (k) {
      (this.kept = new Uint8Array(k.length + bytes.length)).set(k);
      this.kept.set(bytes, k.length);
      return this.pick();
    }
    var p = w.stage(bytes);
    var st = w.e.dmc_decoder_push(this.ptr, p, bytes.length, w.scratch);
    if (st !== 0) this.raise(st);
  }

  end() {
    this.check();
    if (this.finished) throw invalid('the stream has already ended');
    if (this.kept) this.pick(true);
    this.finished = true;
    this.w.e.dmc_decoder_finish(this.ptr);
  }

  // Decodes up to the next event: returns it, or null when more bytes are needed.
  next() {
    var a = this.animation;
    if (a.complete) return null; // after 'end' (the caller may have disposed it already)
    this.check();
    if (this.kept) this.pick(); // the FAMC module may have come
    if (this.kept) return null;
    var w = this.w, ev = w.scratch + EVENT_OFF;
    var st = w.e.dmc_decoder_next(this.ptr, ev, w.scratch);
    if (st !== 0) this.raise(st);
    w.u8();
    var type = w.U32[ev >> 2], index = w.U32[(ev >> 2) + 1];
    if (type === 0) return null; // NEED_DATA
    this.seen = true;
    if (type === 1) {
      a._header();
      return { type: 'header', animation: a };
    }
    if (type === 2) return { type: 'segment', index: index, segment: a._segment(index), animation: a };
    if (type === 4) return { type: 'preview', index: index, segment: a._segment(index), animation: a };
    a.complete = true;
    return { type: 'end', animation: a };
  }

  // push(): all the events the chunk completes. Pieces of at most PIECE
  // bytes, each decoded before the next is copied: the decoder's input
  // buffer stays small whatever the chunk size.
  push(chunk) {
    var bytes = asBytes(chunk, 'push'), events = [], at, e;
    this.check();
    if (this.finished) throw invalid('push after the end of the stream');
    try {
      for (at = 0; at < bytes.length; at += PIECE) {
        this.feed(bytes.subarray(at, at + PIECE));
        while ((e = this.next())) events.push(e);
      }
    } catch (err) {
      err.events = events; // what this call completed before the error
      throw err;
    }
    return events;
  }

  finish() {
    var events = [], e;
    try {
      this.end();
      while ((e = this.next())) events.push(e);
    } catch (err) {
      err.events = events;
      throw err;
    }
    return events;
  }

  raise(st) {
    this.error = this.w.fail(st);
    throw this.error;
  }

  // after an error or an early stop: an animation the caller never saw is
  // freed now; one it saw is its to dispose (decoded frames stay usable)
  abandon() {
    if (!this.seen) this.animation.dispose();
  }
}

// ---- the decoded animation ----------------------------------------------------------------

class VertexMap {
  constructor(vertexCount, originalOrder, source, indices, uvs) {
    this.vertexCount = vertexCount;
    this.originalOrder = originalOrder;
    this.source = source;
    this.indices = indices;
    this.uvs = uvs;
  }

  // Positions of the map's vertices from a frame of the animation's.
  gather(positions, out) {
    var G = this.vertexCount, src = this.source;
    if (!out) out = new Float32Array(G * 3);
    else if (!(out instanceof Float32Array) || out.length < G * 3) throw invalid('out must be a Float32Array of ' + G * 3);
    for (var g = 0; g < G; g++) {
      var k = src[g] * 3;
      out[3 * g] = positions[k]; out[3 * g + 1] = positions[k + 1]; out[3 * g + 2] = positions[k + 2];
    }
    return out;
  }
}

class Animation {
  constructor(session, options) {
    this._s = session;
    this._originalOrder = !!options.originalOrder;
    this.vertexCount = 0;
    this.triangleCount = 0;
    this.frameCount = 0;
    this.segmentCount = 0;
    this.anchorCount = 0;
    this.mode = 0;
    this.fps = 0;
    this.startFrame = 0;
    this.sampling = 1;
    this.duration = 0;
    this.hasOriginalOrder = false;
    this.originalOrder = false;
    this.indices = null;
    this.originalIndex = null;
    this.vertexMap = null;
    this.segments = [];
    this.framesDecoded = 0;
    this.complete = false;
  }

  _header() {
    var s = this._s, w = s.w, info = w.scratch + INFO_OFF;
    if (w.e.dmc_decoder_info(s.ptr, info) !== 0) throw invalid('no header');
    w.u8();
    var u = info >> 2;
    this.vertexCount = w.U32[u];
    this.triangleCount = w.U32[u + 1];
    this.frameCount = w.U32[u + 2];
    this.segmentCount = w.U32[u + 3];
    this.anchorCount = w.U32[u + 4];
    this.fps = w.F64[(info + 24) >> 3];
    this.startFrame = w.F64[(info + 32) >> 3];
    this.sampling = w.F64[(info + 40) >> 3];
    this.hasOriginalOrder = w.I32[(info + 48) >> 2] !== 0;
    this.mode = w.U32[u + 13];
    this.originalOrder = this._originalOrder && this.hasOriginalOrder;
    this.duration = this.frameCount / this.fps;
    var n = this.triangleCount * 3, t = w.e.dmc_decoder_triangles(s.ptr) >>> 0;
    this.indices = w.U32.slice(t >> 2, (t >> 2) + n);
    if (this.hasOriginalOrder) {
      var o = w.e.dmc_decoder_original_index(s.ptr) >>> 0;
      this.originalIndex = w.U32.slice(o >> 2, (o >> 2) + this.vertexCount);
      if (this.originalOrder)
        for (var i = 0; i < n; i++) this.indices[i] = this.originalIndex[this.indices[i]];
    }
    this._vertexMap();
    s.framePtr = s.held.frame = w.malloc(this.vertexCount * 12);
  }

  // The file's vmap chunk (files made from glTF): the glTF vertex layout,
  // split at UV seams, with its triangles and UVs. source[] is mapped into
  // the order positionsAt uses.
  _vertexMap() {
    var s = this._s, w = s.w, m = w.scratch + VMAP_OFF;
    if (w.e.dmc_decoder_vertex_map(s.ptr, m) !== 0) return;
    w.u8();
    var u = m >> 2, G = w.U32[u], src = w.U32[u + 2] >>> 0, tri = w.U32[u + 3] >>> 0, uv = w.U32[u + 4] >>> 0;
    var source = w.U32.slice(src >> 2, (src >> 2) + G);
    if (this.originalOrder)
      for (var g = 0; g < G; g++) source[g] = this.originalIndex[source[g]];
    this.vertexMap = new VertexMap(G, w.U32[u + 1] !== 0, source,
      w.U32.slice(tri >> 2, (tri >> 2) + this.triangleCount * 3),
      uv ? w.F32.slice(uv >> 2, (uv >> 2) + 2 * G) : null);
  }

  _segment(index) {
    var s = this._s, w = s.w, view = w.scratch + VIEW_OFF;
    if (w.e.dmc_decoder_segment(s.ptr, index, view) !== 0) throw invalid('segment ' + index + ' is not decoded');
    w.u8();
    var u = view >> 2, F = w.U32[u + 1], B = w.U32[u + 2], V = this.vertexCount;
    var mean = w.U32[u + 3] >>> 2, basis = w.U32[u + 4] >>> 2, features = w.U32[u + 5] >>> 2;
    var total = w.U32[u + 6], stride = w.U32[u + 7], positions = w.U32[u + 8] >>> 2, rows = null;
    if (positions) {
      // FAMC: the segment's positions, frame t at t V 3 (mean, basis and features null)
      positions = w.F32.slice(positions, positions + 3 * F * V);
    } else if (stride === B) {
      rows = w.F32.slice(basis, basis + 3 * F * B);
    } else {
      // a preview's basis rows have room for the vectors still to come
      rows = new Float32Array(3 * F * B);
      for (var r = 0; r < 3 * F; r++) rows.set(w.F32.subarray(basis + r * stride, basis + r * stride + B), r * B);
    }
    var seg = {
      index: index,
      firstFrame: w.U32[u],
      frameCount: F,
      basisCount: B,
      basisTotal: total,
      complete: B === total,
      mean: rows && w.F32.slice(mean, mean + 3 * F),
      basis: rows,
      features: rows && w.F32.slice(features, features + B * V),
      positions: positions || null,
      released: false
    };
    this.segments[index] = seg;
    this.framesDecoded = seg.firstFrame + F;
    return seg;
  }

  // The segment holding `frame`, or null while it has not arrived.
  segmentAt(frame) {
    for (var i = 0; i < this.segments.length; i++) {
      var s = this.segments[i];
      if (s && frame >= s.firstFrame && frame < s.firstFrame + s.frameCount) return s;
    }
    return null;
  }

  // Positions of one frame (vertexCount * 3 floats, x y z per vertex) into
  // `out` (a Float32Array of at least that length; allocated when omitted).
  positionsAt(frame, out) {
    var s = this._s, w = s.w, n = this.vertexCount * 3;
    s.alive(); // frames decoded before an error stay available
    if (!this.indices) throw invalid('positionsAt before the header has been decoded');
    if (!(frame >= 0 && frame < this.frameCount && Math.floor(frame) === frame))
      throw invalid('frame ' + frame + ' is not an integer in 0..' + (this.frameCount - 1));
    if (out === undefined || out === null) out = new Float32Array(n);
    else if (tag(out) !== '[object Float32Array]' || out.length < n)
      throw invalid('positionsAt: out must be a Float32Array of at least ' + n + ' floats');
    var st = w.e.dmc_decoder_frame_positions(s.ptr, frame, this.originalOrder ? 1 : 0, s.framePtr, w.scratch);
    if (st !== 0) throw w.fail(st);
    w.u8();
    out.set(w.F32.subarray(s.framePtr >> 2, (s.framePtr >> 2) + n));
    return out;
  }

  // All frames, frame-major (frameCount * vertexCount * 3 floats).
  allPositions(out) {
    var n = this.vertexCount * 3, total = n * this.frameCount;
    if (out === undefined || out === null) out = new Float32Array(total);
    else if (tag(out) !== '[object Float32Array]' || out.length < total)
      throw invalid('allPositions: out must be a Float32Array of at least ' + total + ' floats');
    for (var f = 0; f < this.frameCount; f++) this.positionsAt(f, out.subarray(f * n, (f + 1) * n));
    return out;
  }

  // Frees the decoder's copy of a segment (the JS arrays stay); positionsAt
  // then refuses its frames. For long files played in bounded memory.
  releaseSegment(index) {
    var s = this._s;
    if (!s.held.ptr) return;
    s.w.e.dmc_decoder_release_segment(s.ptr, index);
    if (this.segments[index]) this.segments[index].released = true;
  }

  // Frees everything this animation holds in wasm memory. Idempotent.
  dispose() {
    var s = this._s;
    if (registry) registry.unregister(s.held);
    s.held.release();
  }
}

// ---- sources for stream() ------------------------------------------------------------------

async function* chunksOf(source) {
  if (source && typeof source === 'object' && !ArrayBuffer.isView(source) && source.body !== undefined &&
      typeof source.arrayBuffer === 'function') {
    // a fetch Response
    if (!source.ok && source.status) throw new DMCError('DMC_ERROR_IO', 'HTTP ' + source.status + ' ' + (source.statusText || ''));
    if (source.body === null) { yield await source.arrayBuffer(); return; }
    source = source.body;
  }
  if (source && typeof source.getReader !== 'function' && typeof source.stream === 'function' &&
      typeof source.arrayBuffer === 'function') source = source.stream(); // a Blob or File
  if (source && typeof source.getReader === 'function') {
    var reader = source.getReader(), done = false;
    try {
      for (;;) {
        var r = await reader.read();
        if (r.done) { done = true; return; }
        yield r.value;
      }
    } finally {
      if (!done) { try { await reader.cancel(); } catch (e) { /* already errored */ } }
      try { reader.releaseLock(); } catch (e) { /* pending read */ }
    }
  }
  if (source && (ArrayBuffer.isView(source) || tag(source) === '[object ArrayBuffer]')) {
    yield source;
    return;
  }
  if (source && typeof source[Symbol.asyncIterator] === 'function') {
    for await (var c of source) yield c;
    return;
  }
  if (source && typeof source[Symbol.iterator] === 'function' && typeof source !== 'string') {
    for (var d of source) yield d;
    return;
  }
  throw new TypeError('stream: expected a ReadableStream, a Response, a Blob, an (async) iterable of chunks, or bytes');
}

// ---- the decoder ------------------------------------------------------------------------------

class Decoder {
  constructor(instance, simd, maxMemory) {
    this._w = new Wasm(instance, maxMemory);
    this._session = null;
    this._famc = this._load = null; // the FAMC module's instance, once a FAMC file needed it
    this.simd = simd;
    this.version = VERSION;
    this.maxMemory = maxMemory === 0 ? Infinity : maxMemory;
  }

  // The FAMC module's instance if it can be had now (loaded, or compiled
  // from bytes the loader has at hand: Node, embedded), else null
  _famcNow(i) {
    try {
      this._famc = this._famc || new Wasm(i || new WebAssembly.Instance(builtin(2, true), IMPORTS), this._w.maxMemory);
    } catch (e) { /* not at hand: loadFamc() */ }
    return this._famc;
  }

  // Loads the FAMC module (compiled once per process) into this decoder;
  // resolves to the decoder. A FAMC file needs it: stream() and push() wait
  // for it, decode() and end() cannot (where it is not at hand).
  loadFamc() {
    var self = this;
    return (this._load = this._load || builtin(2).then(function (m) { return WebAssembly.instantiate(m, IMPORTS); })
      .then(function (i) { self._famcNow(i); return self; }, function (e) { self._load = null; throw e; }));
  }

  // Bytes of wasm memory this decoder's instance holds (it grows, never shrinks).
  get memoryBytes() {
    return this._w.memory.buffer.byteLength;
  }

  // Decodes a whole file. Throws DMCError on invalid or truncated input.
  decode(bytes, options) {
    asBytes(bytes, 'decode'); // checked here, so that the message names decode, not the push it calls
    var s = new Session(this, options);
    try {
      s.push(bytes);
      s.finish();
    } catch (e) {
      s.animation.dispose();
      throw e;
    }
    return s.animation;
  }

  // Decodes as bytes arrive: yields {type: 'header'} first (counts and
  // indices known); then for each segment {type: 'preview', index, segment}
  // each time more of its basis vectors have arrived (segment.basisCount of
  // segment.basisTotal: positionsAt gives the best positions the bytes so
  // far allow), and {type: 'segment', index, segment} once all of it is in;
  // then {type: 'end'}. Every event carries `animation`. Breaking out of
  // the loop cancels a ReadableStream source.
  async *stream(source, options) {
    var s = new Session(this, options), e;
    try {
      for await (var chunk of chunksOf(source)) {
        var bytes = asBytes(chunk, 'stream');
        // one event at a time: each segment is yielded before the next is decoded
        for (var at = 0; at < bytes.length; at += PIECE) {
          s.feed(bytes.subarray(at, at + PIECE));
          if (s.wait) await s.wait; // a FAMC file: its module
          while ((e = s.next())) yield e;
        }
      }
      s.end();
      while ((e = s.next())) yield e;
    } finally {
      s.abandon();
    }
  }

  // For callers with their own transport: push() chunks as they come, then
  // end(). Each returns the events that became available. One push stream
  // at a time per decoder; end() (or an error) closes it.
  push(chunk) {
    asBytes(chunk, 'push');
    if (!this._session) this._open();
    try {
      return this._session.push(chunk);
    } catch (e) {
      this._session.abandon();
      this._session = null;
      throw e;
    }
  }

  end() {
    if (!this._session) this._open();
    var s = this._session;
    this._session = null;
    try {
      return s.finish();
    } catch (e) {
      if (e.famc) this._session = s; // still open: end() again once the FAMC module is in
      else s.abandon();
      throw e;
    }
  }

  // Options (originalOrder) for the next push stream; optional.
  begin(options) {
    if (this._session) throw invalid('begin: a push stream is open; end() it first');
    this._pushOptions = options;
    return this;
  }

  _open() {
    this._session = new Session(this, this._pushOptions);
    this._pushOptions = undefined;
  }
}

// The default cap on what one file's decoding may hold: enough for meshes of
// about a million vertices, small enough that a hostile file cannot take a tab.
var DEFAULT_MAX_MEMORY = 512 * 1024 * 1024;

function memoryCap(options) {
  var m = options && options.maxMemory !== undefined ? options.maxMemory : DEFAULT_MAX_MEMORY;
  if (m === Infinity) return 0;
  if (typeof m !== 'number' || !(m >= 1) || m !== Math.floor(m) || m > 4294967296)
    throw invalid('createDecoder: maxMemory must be a whole number of bytes, 1 to 2^32, or Infinity');
  return m;
}

// Instantiates a decoder (its own wasm instance and memory; the compiled
// module is shared). options.simd: 'auto' (default), true or false;
// options.wasm: where the build comes from (default: the package's file);
// options.maxMemory: bytes one file's decoding may hold (default 512 MB).
async function createDecoder(options) {
  var want = options && options.simd !== undefined ? options.simd : 'auto';
  var cap = memoryCap(options);
  if (want !== 'auto' && want !== true && want !== false)
    throw invalid("createDecoder: simd must be 'auto', true or false");
  var simd = want === true ? true : want === 'auto' ? SIMD_BY_DEFAULT && simdSupported() : false;
  if (simd && !simdSupported())
    throw new DMCError('DMC_ERROR_UNSUPPORTED', 'this engine has no WebAssembly SIMD (or the package has no SIMD build)');
  var source = options && options.wasm;
  var module = await (source === undefined || source === null ? builtin(simd ? 1 : 0) : given(source, FILES[simd ? 1 : 0]));
  var d = new Decoder(await WebAssembly.instantiate(module, IMPORTS), simd, cap);
  return options && options.famc ? d.loadFamc() : d;
}

return {
  createDecoder: createDecoder,
  DMCError: DMCError,
  STATUS: STATUS,
  version: VERSION,
  simdSupported: simdSupported,
  build: JSON.parse(BUILD)
};
