// Types of dmc-decoder (the same for every entry: the default ES module and
// CommonJS ones, dmc-decoder/embedded and, as the global DMC, the classic script).

/** Status names of include/dmc.h. */
export type DMCStatus =
  | 'DMC_OK'
  | 'DMC_ERROR_INVALID_ARGUMENT'
  | 'DMC_ERROR_OUT_OF_MEMORY'
  | 'DMC_ERROR_IO'
  | 'DMC_ERROR_FORMAT'
  | 'DMC_ERROR_TRUNCATED'
  | 'DMC_ERROR_BAD_DATA'
  | 'DMC_ERROR_MISMATCH'
  | 'DMC_ERROR_TOO_LARGE'
  | 'DMC_ERROR_UNSUPPORTED';

/** Status name -> number, as in include/dmc.h. */
export declare const STATUS: { readonly [K in DMCStatus]: number };

/** What the decoder (or a wrong call) reports. `message` is `${status}: ${detail}`. */
export declare class DMCError extends Error {
  /** message: `${status}: ${detail}` */
  constructor(status: DMCStatus, detail: string);
  readonly name: 'DMCError';
  /** e.g. 'DMC_ERROR_TRUNCATED' */
  readonly status: DMCStatus;
  /** the status number (5 for DMC_ERROR_TRUNCATED) */
  readonly code: number;
  /** the decoder's sentence: which chunk, field and value was wrong */
  readonly detail: string;
  /** thrown by Decoder.push() or end(): the events that call completed before the error */
  readonly events?: DecodeEvent[];
  /** thrown by decode() or end() for a FAMC file whose module is not loaded
   * yet (DMC_ERROR_UNSUPPORTED): the load it started; call again once it settles */
  readonly famc?: Promise<unknown>;
}

/** One segment: frames firstFrame .. firstFrame + frameCount - 1 as a PCA.
 * With F = frameCount, B = basisCount, V = vertexCount, local frame
 * t = frame - firstFrame and axis a (0 x, 1 y, 2 z), vertex v (decoder order):
 *   p = mean[a*F + t] + sum over j = 0..B-1 of features[j*V + v] * basis[(a*F + t)*B + j]
 * (in float32, ascending j, no fused multiply-add: what positionsAt computes,
 * and what a vertex shader can compute from these arrays).
 * A FAMC segment (Animation.mode 2) has no PCA: `positions` holds its
 * frames themselves, and mean, basis and features are null (basisCount and
 * basisTotal 0; it arrives whole, complete). */
export interface Segment {
  readonly index: number;
  readonly firstFrame: number;
  readonly frameCount: number;
  /** basis vectors decoded so far: basisTotal once complete, fewer in a preview */
  readonly basisCount: number;
  /** the segment's basis vectors when all have arrived */
  readonly basisTotal: number;
  /** all basis vectors are in: these arrays are final (a preview's are replaced by the next event's) */
  readonly complete: boolean;
  /** 3F floats: x over the frames, then y, then z (null: FAMC) */
  readonly mean: Float32Array | null;
  /** 3F x B floats, row (a*F + t) holds the B coefficients of that frame and axis (null: FAMC) */
  readonly basis: Float32Array | null;
  /** B x V floats, basis vector j's feature of vertex v at j*V + v (null: FAMC) */
  readonly features: Float32Array | null;
  /** FAMC: F x V x 3 floats, frame t's vertex v at (t*V + v)*3 (x, y, z; decoder
   * order: positionsAt(firstFrame + t) without originalOrder); null in the other modes */
  readonly positions: Float32Array | null;
  /** true after Animation.releaseSegment: the arrays stay, positionsAt refuses its frames */
  readonly released: boolean;
}

/** The vertex map of a file made from glTF (the vmap chunk, docs/FORMAT.md):
 * the glTF vertex layout, split at UV seams, to texture the model. */
export interface VertexMap {
  /** vertices of the glTF layout (more than Animation.vertexCount at seams) */
  readonly vertexCount: number;
  /** vertex g is glTF vertex g (`dmcenc --gltf-order`); else the map's own order */
  readonly originalOrder: boolean;
  /** for each map vertex, the Animation vertex (in positionsAt's order) whose position it takes */
  readonly source: Uint32Array;
  /** triangleCount * 3 map-vertex indices, counter-clockwise: triangle t of Animation.indices */
  readonly indices: Uint32Array;
  /** 2 floats (u, v) per map vertex, glTF convention (v down), or null */
  readonly uvs: Float32Array | null;
  /** The map vertices' positions from one frame of positionsAt, into `out` or a new array. */
  gather(positions: Float32Array, out?: Float32Array): Float32Array;
}

/** A decoded (or decoding) file. Filled in as the stream arrives: counts and
 * indices with the header, `segments[i]` with segment i. */
export interface Animation {
  readonly vertexCount: number;
  readonly triangleCount: number;
  readonly frameCount: number;
  readonly segmentCount: number;
  readonly anchorCount: number;
  /** the coding mode: 0 Laplacian (PCA), 1 Coddyc (PCA), 2 FAMC (segments carry positions) */
  readonly mode: 0 | 1 | 2;
  /** frames per second */
  readonly fps: number;
  /** frameCount / fps, seconds */
  readonly duration: number;
  /** PC2 metadata carried through (informative) */
  readonly startFrame: number;
  readonly sampling: number;
  /** the file stores the input's vertex order (PERM chunk, `dmcenc --keep-order`) */
  readonly hasOriginalOrder: boolean;
  /** indices and positions are in the input's order (decode option originalOrder, and the file has it) */
  readonly originalOrder: boolean;
  /** triangleCount * 3 vertex indices, counter-clockwise, matching positionsAt's order */
  readonly indices: Uint32Array;
  /** input index of each decoder-order vertex, or null without a PERM chunk */
  readonly originalIndex: Uint32Array | null;
  /** the glTF vertex layout with UVs (files made from glTF), or null; set with the header */
  readonly vertexMap: VertexMap | null;
  /** by index; during a stream, entries appear as segments arrive */
  readonly segments: Segment[];
  /** frames 0 .. framesDecoded - 1 can be shown (from a segment's first preview on) */
  readonly framesDecoded: number;
  /** the whole file has been decoded */
  readonly complete: boolean;
  /** The segment holding `frame`, or null if it has not arrived. */
  segmentAt(frame: number): Segment | null;
  /** Positions of one frame, vertexCount * 3 floats (x, y, z per vertex),
   * written into `out` (e.g. a three.js position attribute's array) or a new
   * array. Throws DMCError for a frame whose segment is not decoded or was released. */
  positionsAt(frame: number, out?: Float32Array): Float32Array;
  /** All frames, frame-major: frameCount * vertexCount * 3 floats. */
  allPositions(out?: Float32Array): Float32Array;
  /** Frees the decoder's copy of segment `index` (the JS arrays stay). */
  releaseSegment(index: number): void;
  /** Frees the wasm memory this animation holds. Idempotent. */
  dispose(): void;
}

export interface DecodeOptions {
  /** Give indices and positions in the input's vertex order when the file
   * stores it (`dmcenc --keep-order`). Default false: decoder order (always a
   * consistent mesh; segment features are in decoder order either way). */
  originalOrder?: boolean;
}

export type DecodeEvent =
  | { type: 'header'; animation: Animation }
  | { type: 'preview'; index: number; segment: Segment; animation: Animation }
  | { type: 'segment'; index: number; segment: Segment; animation: Animation }
  | { type: 'end'; animation: Animation };

/** Bytes the decoder accepts. */
export type Bytes = ArrayBuffer | ArrayBufferView;

/** What stream() reads: a fetch Response or its body, a Blob or File, any
 * async or sync iterable of chunks (a Node stream, an async generator), or bytes. */
export type Source =
  | ReadableStream<Uint8Array>
  | Blob
  | { body: ReadableStream<Uint8Array> | null; arrayBuffer(): Promise<ArrayBuffer>; ok?: boolean; status?: number }
  | AsyncIterable<Bytes>
  | Iterable<Bytes>
  | Bytes;

export interface Decoder {
  /** true when this instance runs the SIMD build */
  readonly simd: boolean;
  readonly version: string;
  /** The cap createDecoder was given (Infinity: none). */
  readonly maxMemory: number;
  /** Bytes of wasm memory the decoder's instance holds now (it grows, never shrinks). */
  readonly memoryBytes: number;
  /** Decodes a whole file. Throws DMCError (status DMC_ERROR_FORMAT, _TRUNCATED, _UNSUPPORTED, ...). */
  decode(bytes: Bytes, options?: DecodeOptions): Animation;
  /** Yields the header first, then each segment as soon as its bytes have
   * arrived, then 'end'. Throws DMCError. Breaking out cancels a ReadableStream. */
  stream(source: Source, options?: DecodeOptions): AsyncGenerator<DecodeEvent, void, undefined>;
  /** Own transport: feed chunks as they come; returns the events they completed. */
  push(chunk: Bytes): DecodeEvent[];
  /** No more chunks: returns the last events ('end'); throws DMC_ERROR_TRUNCATED if the file is incomplete. */
  end(): DecodeEvent[];
  /** Options of the next push() stream (before its first push). */
  begin(options?: DecodeOptions): this;
  /** Loads the FAMC module (dmc_decoder_famc.wasm, compiled once per page or
   * process) into this decoder; resolves to it. FAMC files need it: stream()
   * and push() wait for it by themselves; decode() and end() are synchronous
   * and, where it cannot be read at once (a browser's default entry), throw
   * DMC_ERROR_UNSUPPORTED (error.famc: this load) until it is in. */
  loadFamc(): Promise<this>;
}

/** Where a wasm build can come from: a URL (fetched; in Node a file: URL,
 * and with require() also a path, is read), a fetch Response or a promise of
 * one, its bytes, or a compiled module. */
export type WasmSource =
  | string
  | URL
  | { arrayBuffer(): Promise<ArrayBuffer>; headers: { get(name: string): string | null }; ok: boolean; status: number }
  | Bytes
  | WebAssembly.Module;

/** The package's two wasm files (dist/ of the package, and the exports
 * 'dmc-decoder/dmc_decoder.wasm' and 'dmc-decoder/dmc_decoder_simd.wasm'). */
export type WasmFile = 'dmc_decoder.wasm' | 'dmc_decoder_simd.wasm';

export interface CreateOptions {
  /** 'auto' (default): the SIMD build where the engine supports it and the
   * package marks it faster; true: require it; false: the scalar build. */
  simd?: 'auto' | boolean;
  /** Where the build comes from. Default: the package's file beside the
   * entry (the default entries fetch or read it; the embedded ones carry
   * it). A function is called with the file `simd` chose and returns its
   * source (or a promise of it): for a bundler or CDN that puts the files
   * elsewhere, e.g. `(file) => new URL(file, 'https://cdn.example/dmc/')`.
   * A source given directly must be the build `simd` chooses (with 'auto':
   * the SIMD one where simdSupported()); it is not cached, so pass a
   * WebAssembly.Module to compile once for many decoders. */
  wasm?: WasmSource | Promise<WasmSource> | ((file: WasmFile) => WasmSource | Promise<WasmSource>);
  /** The most one file's decoding may hold, in bytes (default 512 MB;
   * Infinity: no cap). A file that needs more fails with DMCError
   * DMC_ERROR_TOO_LARGE ("the file needs more than the memory limit")
   * before the memory is taken, so the instance stays small. Release
   * segments (animation.releaseSegment) to play long files under it. */
  maxMemory?: number;
  /** true: load the FAMC module (for files in FAMC mode) before resolving, so
   * that decode() takes FAMC files anywhere; default: loaded when a FAMC file comes. */
  famc?: boolean;
}

/** Compiles (once per build) and instantiates the decoder; each decoder has
 * its own wasm memory. Throws DMCError DMC_ERROR_IO when the wasm cannot be
 * fetched or read, DMC_ERROR_UNSUPPORTED for simd: true without SIMD. */
export declare function createDecoder(options?: CreateOptions): Promise<Decoder>;

/** Whether this engine can run the package's SIMD build. */
export declare function simdSupported(): boolean;

export declare const version: string;

/** The package's wasm builds (beside the default entries, inside the embedded ones). */
export declare const build: {
  readonly wasm: { readonly bytes: number; readonly sha256: string };
  readonly simd: { readonly bytes: number; readonly sha256: string } | null;
  readonly simdByDefault: boolean;
};
