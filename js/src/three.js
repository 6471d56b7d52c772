// dmc-decoder/three: .dmc animations in three.js (docs/THREE.md of the dmc
// repository). ES module; three is a peer dependency, imported as 'three'.
//
//   DMCLoader  a THREE.Loader for bare .dmc files: load(url, onLoad, ...) gives
//              a DMCMesh as soon as its first frame can be drawn, and the
//              mesh goes on streaming (events 'segment', 'complete', 'error').
//   DMCGLTFPlugin  a GLTFLoader plugin for glTF files with the DMC_vertex_animation
//              extension (docs/GLTF_EXTENSION.md): each stream becomes a
//              DMCStream (an Object3D in gltf.scene) whose `time` a clip of
//              gltf.animations drives, drawn with DMCMesh's vertex shader (or,
//              option cpu, from attributes written on the CPU); registerDMC(loader)
//              registers it.
//   DMCMesh    a THREE.Mesh whose vertex shader reconstructs the positions and
//              the per-frame vertex normals from the segment textures (through
//              onBeforeCompile of any of three's mesh materials). Playback:
//              mesh.time (seconds) or an AnimationMixer with mesh.animations[0].
//
// Textures per segment (two RGBA32F, read with texelFetch only):
//   features: vertex v's B features as T = ceil(B / 4) texels at v T .. v T + T - 1,
//             in rows of 2048 texels;
//   basis:    one row per frame: T texels of x coefficients, T of y, T of z,
//             then one texel (mean x, y, z, 0).
// A FAMC segment (mode 2) has no PCA: its positions (segment.positions) go
// into its features texture a frame at a time, texel v = (x, y, z, 0) of
// vertex v (dmcDirect), which dmcReconstruct returns as they are;
// and, per file, an adjacency texture: texel v (start, count) of vertex v's
// incident triangles, then the triangles as the pairs (a, b) of their other
// two vertices, counter-clockwise, two pairs a texel, ordered around v so that
// one triangle's b is the next one's a: the shader sums the cross products
// (p_a - p_v) x (p_b - p_v) (three's computeVertexNormals, area-weighted),
// reconstructing each neighbour once.
import {
  AnimationClip, Box3, BufferAttribute, BufferGeometry, DataTexture, FloatType, Loader, Mesh,
  MeshDepthMaterial, MeshDistanceMaterial, MeshStandardMaterial, NearestFilter, NumberKeyframeTrack,
  Object3D, RGBAFormat, Sphere,
} from 'three';
import { createDecoder } from './index.mjs';

export const TEX_WIDTH = 2048; // texels per row (WebGL2 guarantees 2048)

const GLSL = `
uniform highp sampler2D dmcFeatures;
uniform highp sampler2D dmcBasis;
uniform highp sampler2D dmcAdjacency;
uniform int dmcTexels;
uniform int dmcRow;
uniform int dmcDirect;
#ifdef DMC_BLEND
uniform highp sampler2D dmcFeatures2;
uniform highp sampler2D dmcBasis2;
uniform int dmcTexels2;
uniform int dmcRow2;
uniform int dmcDirect2;
uniform float dmcWeight;
#endif
#ifdef DMC_MAPPED
attribute float dmcSource;
#endif
ivec2 dmcTexel(int i) { return ivec2(i % ${TEX_WIDTH}, i / ${TEX_WIDTH}); }
vec3 dmcFrom(highp sampler2D features, highp sampler2D basis, int texels, int row, int direct, int v) {
  if (direct != 0) return texelFetch(features, dmcTexel(v), 0).xyz;
  vec3 p = texelFetch(basis, ivec2(3 * texels, row), 0).xyz;
  int base = v * texels;
  for (int k = 0; k < texels; k++) {
    vec4 f = texelFetch(features, dmcTexel(base + k), 0);
    vec4 bx = texelFetch(basis, ivec2(k, row), 0), by = texelFetch(basis, ivec2(texels + k, row), 0);
    vec4 bz = texelFetch(basis, ivec2(2 * texels + k, row), 0);
    // one product at a time, in the decoder's order: its float32 sum, bit for
    // bit where the compiler does not fuse them into FMAs (SwiftShader does not)
    p += f.x * vec3(bx.x, by.x, bz.x);
    p += f.y * vec3(bx.y, by.y, bz.y);
    p += f.z * vec3(bx.z, by.z, bz.z);
    p += f.w * vec3(bx.w, by.w, bz.w);
  }
  return p;
}
vec3 dmcReconstruct(int v) {
  vec3 p = dmcFrom(dmcFeatures, dmcBasis, dmcTexels, dmcRow, dmcDirect, v);
#ifdef DMC_BLEND
  // between two frames (glTF streams): (1 - w) p_i + w p_i+1, p_i itself at w = 0
  if (dmcWeight > 0.0)
    p = (1.0 - dmcWeight) * p + dmcWeight * dmcFrom(dmcFeatures2, dmcBasis2, dmcTexels2, dmcRow2, dmcDirect2, v);
#endif
  return p;
}
vec3 dmcNormal(int v, vec3 p) {
  vec4 r = texelFetch(dmcAdjacency, dmcTexel(v), 0);
  int start = int(r.x), count = int(r.y), last = -1;
  vec3 n = vec3(0.0), qb = vec3(0.0);
  for (int k = 0; k < count; k++) {
    int e = start + k;
    vec4 t = texelFetch(dmcAdjacency, dmcTexel(e >> 1), 0);
    vec2 ab = (e & 1) == 0 ? t.xy : t.zw;
    int a = int(ab.x), b = int(ab.y);
    vec3 qa;
    if (a == last) qa = qb; else qa = dmcReconstruct(a) - p;
    qb = dmcReconstruct(b) - p;
    n += cross(qa, qb);
    last = b;
  }
  return dot(n, n) > 0.0 ? normalize(n) : vec3(0.0, 0.0, 1.0);
}
`;

const MAIN = `void main() {
#ifdef DMC_MAPPED
  int dmcVertex = int(dmcSource);
#else
  int dmcVertex = gl_VertexID;
#endif
  vec3 dmcPosition = dmcReconstruct(dmcVertex);
`;

const BEGIN_VERTEX = `vec3 transformed = dmcPosition;
#ifdef USE_ALPHAHASH
  vPosition = dmcPosition;
#endif
`;

const BEGIN_NORMAL = `#ifdef FLAT_SHADED
  vec3 objectNormal = vec3(0.0, 0.0, 1.0);
#else
  vec3 objectNormal = dmcNormal(dmcVertex, dmcPosition);
#endif
#ifdef USE_TANGENT
  vec3 objectTangent = vec3(tangent.xyz);
#endif
`;

/** The GLSL the patched vertex shaders start with (dmcReconstruct, dmcNormal). */
export const DMC_GLSL = GLSL;

function floatTexture(data, width, height) {
  const t = new DataTexture(data, width, height, RGBAFormat, FloatType);
  t.minFilter = t.magFilter = NearestFilter;
  t.generateMipmaps = false;
  t.needsUpdate = true;
  return t;
}

/** The two textures' contents of one PCA segment (layout at the top; not FAMC's). */
export function packSegment(segment, vertexCount) {
  const F = segment.frameCount, B = segment.basisCount, V = vertexCount;
  const T = Math.max(1, Math.ceil(B / 4));
  const height = Math.max(1, Math.ceil(V * T / TEX_WIDTH));
  const features = new Float32Array(TEX_WIDTH * height * 4);
  for (let j = 0; j < B; j++) {
    const src = segment.features.subarray(j * V, (j + 1) * V), c = (j >> 2) * 4 + (j & 3);
    for (let v = 0; v < V; v++) features[v * T * 4 + c] = src[v];
  }
  const width = 3 * T + 1;
  const basis = new Float32Array(width * F * 4);
  for (let t = 0; t < F; t++) {
    const row = t * width * 4;
    for (let a = 0; a < 3; a++) {
      const src = (a * F + t) * B;
      for (let j = 0; j < B; j++) basis[row + (a * T + (j >> 2)) * 4 + (j & 3)] = segment.basis[src + j];
      basis[row + 3 * T * 4 + a] = segment.mean[a * F + t];
    }
  }
  return { T, features, featureHeight: height, basis, basisWidth: width, frames: F };
}

/** The adjacency texture's contents (layout at the top) for triangles `indices` of V vertices. */
export function packAdjacency(indices, V) {
  const count = new Uint32Array(V + 1);
  for (let i = 0; i < indices.length; i++) count[indices[i] + 1]++;
  for (let v = 0; v < V; v++) count[v + 1] += count[v];
  const E = indices.length, pa = new Uint32Array(E), pb = new Uint32Array(E), fill = count.slice(0, V);
  for (let i = 0; i < E; i += 3) {
    const x = indices[i], y = indices[i + 1], z = indices[i + 2];
    pa[fill[x]] = y; pb[fill[x]++] = z;
    pa[fill[y]] = z; pb[fill[y]++] = x;
    pa[fill[z]] = x; pb[fill[z]++] = y;
  }
  const height = Math.max(1, Math.ceil((V + Math.ceil(E / 2)) / TEX_WIDTH));
  const out = new Float32Array(TEX_WIDTH * height * 4);
  const first = V * 2; // entries start at texel V: entry index 2V
  const oa = [], ob = [], used = [];
  for (let v = 0; v < V; v++) {
    const s = count[v], n = count[v + 1] - s;
    out[v * 4] = first + s;
    out[v * 4 + 1] = n;
    // order the fan: start where no triangle ends (a boundary), then follow b -> a
    oa.length = ob.length = used.length = 0;
    for (let k = 0; k < n; k++) used.push(false);
    while (oa.length < n) {
      let k = -1;
      for (let i = 0; i < n && k < 0; i++) {
        if (used[i]) continue;
        let opens = true;
        for (let j = 0; j < n && opens; j++) if (!used[j] && j !== i && pb[s + j] === pa[s + i]) opens = false;
        if (opens) k = i;
      }
      if (k < 0) k = used.indexOf(false);
      for (;;) {
        used[k] = true;
        oa.push(pa[s + k]); ob.push(pb[s + k]);
        const b = pb[s + k];
        k = -1;
        for (let i = 0; i < n; i++) if (!used[i] && pa[s + i] === b) { k = i; break; }
        if (k < 0) break;
      }
    }
    for (let k = 0; k < n; k++) {
      out[(first + s + k) * 2] = oa[k];
      out[(first + s + k) * 2 + 1] = ob[k];
    }
  }
  return { data: out, height };
}

// A box that holds every frame of the segment: per axis and frame,
// mean +- sum_j |basis_j| max_v |features_j(v)| (conservative, cheap).
function segmentBounds(segment, V, box) {
  const F = segment.frameCount, B = segment.basisCount, fmax = new Float64Array(B);
  for (let j = 0; j < B; j++) {
    let m = 0;
    const f = segment.features.subarray(j * V, (j + 1) * V);
    for (let v = 0; v < V; v++) m = Math.max(m, Math.abs(f[v]));
    fmax[j] = m;
  }
  const min = [Infinity, Infinity, Infinity], max = [-Infinity, -Infinity, -Infinity];
  for (let a = 0; a < 3; a++)
    for (let t = 0; t < F; t++) {
      let r = 0;
      for (let j = 0; j < B; j++) r += Math.abs(segment.basis[(a * F + t) * B + j]) * fmax[j];
      const c = segment.mean[a * F + t];
      min[a] = Math.min(min[a], c - r);
      max[a] = Math.max(max[a], c + r);
    }
  box.min.set(Math.min(box.min.x, min[0]), Math.min(box.min.y, min[1]), Math.min(box.min.z, min[2]));
  box.max.set(Math.max(box.max.x, max[0]), Math.max(box.max.y, max[1]), Math.max(box.max.z, max[2]));
}

// The GPU side of one decoded segment: its two textures (PCA) or, for FAMC,
// a texture that bindFrame fills with the frame shown; the box of all its
// frames is added to `box`. Shared by DMCMesh and the glTF plugin's DMCStream.
function gpuSegment(seg, V, box) {
  if (seg.positions) {
    const rows = Math.ceil(V / TEX_WIDTH);
    box.union(new Box3().setFromArray(seg.positions));
    return { firstFrame: seg.firstFrame, frameCount: seg.frameCount, T: 1, positions: seg.positions,
             features: floatTexture(new Float32Array(TEX_WIDTH * rows * 4), TEX_WIDTH, rows), basis: null, shown: -1,
             rows, second: null }; // second: the texture of a blend's other frame in the same segment
  }
  const p = packSegment(seg, V);
  segmentBounds(seg, V, box);
  return { firstFrame: seg.firstFrame, frameCount: seg.frameCount, T: p.T,
           features: floatTexture(p.features, TEX_WIDTH, p.featureHeight),
           basis: floatTexture(p.basis, p.basisWidth, p.frames) };
}

function disposeGpuSegment(s) {
  s.features.dispose();
  if (s.basis) s.basis.dispose();
  if (s.second) s.second.features.dispose();
}

// Points the uniforms of slot '' (or '2', a blend's second frame) at `frame`
// of gpu segment s; a FAMC frame is written into the slot's texture first.
function bindFrame(u, s, frame, V, slot = '') {
  let tex = s;
  if (s.positions) {
    if (slot) tex = s.second || (s.second = { features: floatTexture(new Float32Array(TEX_WIDTH * s.rows * 4), TEX_WIDTH, s.rows), shown: -1 });
    if (tex.shown !== frame) {
      const src = s.positions, at = (frame - s.firstFrame) * V * 3, d = tex.features.image.data;
      for (let v = 0; v < V; v++) {
        d[4 * v] = src[at + 3 * v]; d[4 * v + 1] = src[at + 3 * v + 1]; d[4 * v + 2] = src[at + 3 * v + 2];
      }
      tex.features.needsUpdate = true;
      tex.shown = frame;
    }
  }
  u['dmcFeatures' + slot].value = tex.features;
  u['dmcBasis' + slot].value = s.basis || tex.features;
  u['dmcTexels' + slot].value = s.T;
  u['dmcRow' + slot].value = frame - s.firstFrame;
  u['dmcDirect' + slot].value = s.positions ? 1 : 0;
}

const PATCHED = Symbol('dmc');

// Makes `material` draw `owner`'s animation (owner: dmcUniforms and
// dmcDefines(), the #defines of its shader variant); keeps a previous
// onBeforeCompile and program cache key. Used by DMCMesh and DMCStream.
function patchShader(material, owner) {
  if (!material || material[PATCHED] === owner) return material;
  const previous = material[PATCHED] ? material.userData.dmcPrevious : material.onBeforeCompile;
  const previousKey = material[PATCHED] ? material.userData.dmcPreviousKey : material.customProgramCacheKey;
  material.userData.dmcPrevious = previous;
  material.userData.dmcPreviousKey = previousKey;
  material[PATCHED] = owner;
  material.onBeforeCompile = function (shader, renderer) {
    if (previous) previous.call(this, shader, renderer);
    Object.assign(shader.uniforms, owner.dmcUniforms);
    shader.vertexShader = owner.dmcDefines() + shader.vertexShader
      .replace('void main() {', GLSL + MAIN)
      .replace('#include <begin_vertex>', BEGIN_VERTEX)
      .replace('#include <beginnormal_vertex>', BEGIN_NORMAL);
  };
  material.customProgramCacheKey = function () {
    return 'dmc' + owner.dmcDefines().replace(/#define DMC_|\n/g, '') + (previousKey ? previousKey.call(this) : '');
  };
  material.needsUpdate = true;
  return material;
}

/**
 * A dmc animation as a three.js mesh: positions and vertex normals are
 * reconstructed in the vertex shader of its material (any of three's mesh
 * materials; one material per DMCMesh, clone it to share a look). Fed by
 * decoder events (DMCLoader does it; or `mesh.handle(event)` for each event
 * of `decoder.stream()` / `decoder.push()`).
 */
export class DMCMesh extends Mesh {
  constructor(material = new MeshStandardMaterial(), options = {}) {
    super(new BufferGeometry(), material);
    this.isDMCMesh = true;
    this.type = 'DMCMesh';
    /** the decoder's Animation (after the header event) */
    this.animation = null;
    /** the frame the shader shows */
    this.frame = 0;
    /** every segment has arrived */
    this.complete = false;
    /** release the decoder's copy of each segment once on the GPU (positionsAt then refuses its frames) */
    this.releaseSegments = options.releaseSegments !== false;
    /** draw the vertex map's vertices with their UVs (files made from glTF) */
    this.useVertexMap = options.useVertexMap !== false;
    this.dmcUniforms = {
      dmcFeatures: { value: null }, dmcBasis: { value: null }, dmcAdjacency: { value: null },
      dmcTexels: { value: 1 }, dmcRow: { value: 0 }, dmcDirect: { value: 0 },
    };
    this.dmcMapped = false;
    this.gpuSegments = [];
    this.animations = [];
    this.visible = false; // until a frame can be shown
    this._time = 0;
    this.customDepthMaterial = this.patchMaterial(new MeshDepthMaterial());
    this.customDistanceMaterial = this.patchMaterial(new MeshDistanceMaterial());
    for (const m of Array.isArray(material) ? material : [material]) this.patchMaterial(m);
  }

  /** frames per second (0 before the header) */
  get fps() { return this.animation ? this.animation.fps : 0; }
  /** seconds (0 before the header) */
  get duration() { return this.animation ? this.animation.duration : 0; }
  get frameCount() { return this.animation ? this.animation.frameCount : 0; }
  /** frames 0 .. framesDecoded - 1 can be shown */
  get framesDecoded() { return this.animation ? this.animation.framesDecoded : 0; }

  /** Seconds into the animation. Setting it shows frame floor(time * fps),
   * held at the last decoded frame while the rest streams in. An
   * AnimationMixer sets it through mesh.animations[0] (track '.time'). */
  get time() { return this._time; }
  set time(t) {
    this._time = t;
    if (this.animation) this._show(Math.floor(t * this.animation.fps + 1e-6));
  }

  /** Shows `frame` (clamped to the decoded frames) and sets time to its start.
   * Returns the frame shown, or -1 before the first segment. */
  setFrame(frame) {
    if (this.animation) this._time = frame / this.animation.fps;
    return this._show(frame);
  }

  _show(frame) {
    const a = this.animation;
    if (!a || a.framesDecoded === 0) return -1;
    frame = Math.max(0, Math.min(a.framesDecoded - 1, frame | 0));
    const s = this.gpuSegments.find((g) => g && frame >= g.firstFrame && frame < g.firstFrame + g.frameCount);
    if (!s) return -1;
    bindFrame(this.dmcUniforms, s, frame, this.animation.vertexCount);
    this.frame = frame;
    return frame;
  }

  /** The CPU's positions of `frame` (vertexCount * 3 floats, decoder order)
   * into `out` or a new array: the decoder's positionsAt, or, for a released
   * segment, the same float32 sum from the segment's arrays (the same bits). */
  positionsAt(frame, out) {
    const a = this.animation, s = a && a.segmentAt(frame);
    if (!s || !s.released) return a.positionsAt(frame, out);
    const V = a.vertexCount, F = s.frameCount, B = s.basisCount, t = frame - s.firstFrame, f32 = Math.fround;
    const p = out || new Float32Array(V * 3);
    if (s.positions) { // FAMC: the segment's own positions
      p.set(s.positions.subarray(t * V * 3, (t + 1) * V * 3));
      return p;
    }
    for (let c = 0; c < 3; c++) {
      const row = (c * F + t) * B, m = s.mean[c * F + t];
      for (let v = 0; v < V; v++) {
        let x = m;
        for (let j = 0; j < B; j++) x = f32(x + f32(s.features[j * V + v] * s.basis[row + j]));
        p[v * 3 + c] = x;
      }
    }
    return p;
  }

  /**
   * Makes `material` draw this mesh's animation: in its vertex shader,
   * `#include <begin_vertex>` becomes the reconstructed position and
   * `#include <beginnormal_vertex>` the frame's vertex normal (a ShaderMaterial
   * that includes them works too: DMC_GLSL's dmcReconstruct(v) and dmcNormal(v, p)
   * are there). Keeps a previous onBeforeCompile. Returns the material.
   */
  patchMaterial(material) {
    return patchShader(material, this);
  }

  /** the #defines of this mesh's shader variant */
  dmcDefines() { return this.dmcMapped ? '#define DMC_MAPPED\n' : ''; }

  // a material assigned after construction is patched before its first draw
  onBeforeRender(renderer, scene, camera, geometry, material) {
    if (material[PATCHED] !== this) this.patchMaterial(material);
  }

  /** Takes one decoder event ('header', 'segment', 'end'; any other event that
   * carries a segment, e.g. a coarser preview of it, replaces that segment's
   * textures until the next one). */
  handle(event) {
    if (event.type === 'header') this._header(event.animation);
    else if (event.segment) this._segment(event.segment, event.type === 'segment');
    if (event.type === 'end') {
      this.complete = true;
      this.dispatchEvent({ type: 'complete', animation: this.animation });
    }
  }

  _header(a) {
    if (a.originalOrder) throw new Error('DMCMesh draws the decoder\'s vertex order: decode without originalOrder');
    this.animation = a;
    const g = this.geometry, map = this.useVertexMap && a.vertexMap && a.vertexMap.uvs ? a.vertexMap : null;
    this.dmcMapped = !!map;
    g.setIndex(new BufferAttribute(map ? map.indices : a.indices, 1));
    // three needs a position attribute for the vertex count; the shader does not read it
    const drawn = map ? map.source.length : a.vertexCount;
    g.setAttribute('position', new BufferAttribute(new Float32Array(drawn * 3), 3));
    // and a normal attribute, without which three's materials shade flat (the shader computes the normals)
    g.setAttribute('normal', new BufferAttribute(new Float32Array(drawn * 3), 3));
    if (map) {
      g.setAttribute('dmcSource', new BufferAttribute(Float32Array.from(map.source), 1));
      g.setAttribute('uv', new BufferAttribute(map.uvs, 2)); // glTF convention: textures with flipY = false
    }
    const adj = packAdjacency(a.indices, a.vertexCount);
    this.dmcUniforms.dmcAdjacency.value = floatTexture(adj.data, TEX_WIDTH, adj.height);
    g.boundingBox = new Box3();
    g.boundingSphere = new Sphere();
    const track = new NumberKeyframeTrack('.time', [0, a.duration], [0, a.duration]);
    this.animations = [new AnimationClip('dmc', a.duration, [track])];
    for (const m of [this.material, this.customDepthMaterial, this.customDistanceMaterial].flat()) m.needsUpdate = true;
    this.dispatchEvent({ type: 'header', animation: a });
  }

  _segment(seg, final) {
    const a = this.animation, V = a.vertexCount, g = this.geometry;
    const old = this.gpuSegments[seg.index];
    if (old) disposeGpuSegment(old);
    this.gpuSegments[seg.index] = gpuSegment(seg, V, g.boundingBox);
    g.boundingBox.getBoundingSphere(g.boundingSphere);
    this.visible = true;
    this.time = this._time; // shows the held frame, or the current one once it has arrived
    if (!final) return;
    this.dispatchEvent({ type: 'segment', index: seg.index, segment: seg, animation: a });
    if (this.releaseSegments) a.releaseSegment(seg.index);
  }

  /** Frees the textures, the geometry and the depth materials (not the material). */
  dispose() {
    for (const s of this.gpuSegments) if (s) disposeGpuSegment(s);
    this.gpuSegments = [];
    if (this.dmcUniforms.dmcAdjacency.value) this.dmcUniforms.dmcAdjacency.value.dispose();
    this.geometry.dispose();
    this.customDepthMaterial.dispose();
    this.customDistanceMaterial.dispose();
  }
}

// The bytes of a fetch Response as an async iterable, reporting progress.
async function* counted(response, onProgress) {
  const total = Number(response.headers.get('Content-Length')) || 0;
  let loaded = 0;
  const reader = response.body.getReader();
  try {
    for (;;) {
      const { done, value } = await reader.read();
      if (done) return;
      loaded += value.length;
      if (onProgress) onProgress(new ProgressEvent('progress', { lengthComputable: total > 0, loaded, total }));
      yield value;
    }
  } finally {
    reader.releaseLock();
    response.body.cancel().catch(() => {});
  }
}

/**
 * Loads bare .dmc files into DMCMesh objects. onLoad gets the mesh as soon as
 * its first segment is on the GPU (setStreaming(false): once the file is
 * complete); the mesh keeps streaming and dispatches 'segment', 'complete'
 * and 'error' events; `mesh.loaded` settles when the file is complete.
 */
export class DMCLoader extends Loader {
  constructor(manager) {
    super(manager);
    this.decoder = null;
    this.material = null;
    this.streaming = true;
    this.meshOptions = {};
  }

  /** The decoder to use (a Decoder of dmc-decoder or dmc-decoder/embedded, or a promise of one); default createDecoder(). */
  setDecoder(decoder) { this.decoder = decoder; return this; }
  /** The material of the meshes (cloned for each; default a MeshStandardMaterial). */
  setMaterial(material) { this.material = material; return this; }
  /** false: onLoad once the whole file is in. */
  setStreaming(on) { this.streaming = on; return this; }
  /** DMCMesh options: { releaseSegments, useVertexMap }. */
  setMeshOptions(options) { this.meshOptions = options; return this; }

  _decoder() {
    if (!this.decoder) this.decoder = createDecoder();
    return Promise.resolve(this.decoder);
  }

  load(url, onLoad, onProgress, onError) {
    const full = this.manager.resolveURL(this.path + url);
    this.manager.itemStart(full);
    const failed = (e) => {
      if (onError) onError(e); else console.error(e);
      this.manager.itemError(full);
      this.manager.itemEnd(full);
    };
    const response = fetch(full, { headers: new Headers(this.requestHeader),
                                   credentials: this.withCredentials ? 'include' : 'same-origin' })
      .then((r) => {
        if (!r.ok) throw new Error(`DMCLoader: ${full}: HTTP ${r.status} ${r.statusText}`);
        return r.body ? counted(r, onProgress) : r.arrayBuffer();
      });
    this.stream(response).then((mesh) => {
      mesh.loaded.then(() => this.manager.itemEnd(full), failed);
      if (onLoad) onLoad(mesh);
    }, failed);
  }

  /** A mesh from whole bytes (ArrayBuffer or view); onLoad once decoded. */
  parse(data, onLoad, onError) {
    const s = this.streaming;
    this.streaming = false;
    const p = this.stream(data);
    this.streaming = s;
    p.then(onLoad, onError);
    return p;
  }

  /** Streams any source decoder.stream() takes (or a promise of one) into a
   * new DMCMesh; resolves as onLoad would. */
  async stream(source) {
    const decoder = await this._decoder();
    const material = this.material ? this.material.clone() : new MeshStandardMaterial();
    const mesh = new DMCMesh(material, this.meshOptions);
    let first = null;
    const shown = new Promise((resolve, reject) => { first = { resolve, reject }; });
    mesh.loaded = (async () => {
      try {
        for await (const event of decoder.stream(await source)) {
          mesh.handle(event);
          if (this.streaming && mesh.framesDecoded > 0) first.resolve(mesh);
        }
        first.resolve(mesh);
        return mesh;
      } catch (e) {
        first.reject(e);
        mesh.dispatchEvent({ type: 'error', error: e });
        throw e;
      }
    })();
    mesh.loaded.catch(() => {}); // reported through onError / the 'error' event
    return shown;
  }
}

// ---------------------------------------------------------------------------
// glTF with DMC_vertex_animation (docs/GLTF_EXTENSION.md, docs/THREE.md):
// a GLTFLoader plugin. Each stream is decoded whole; while it plays its
// targets are drawn by plain Meshes (children of the stream's Object3D, at
// the root of gltf.scene, identity transform), the glTF's own objects being
// hidden (layers) meanwhile. By default those meshes reconstruct the
// world-space positions and normals in the vertex shader, DMCMesh's way
// (the stream's textures, the vertex map as a dmcSource attribute, two
// frames blended); with the option `cpu` they get position and normal
// attributes written on the CPU at each frame.

export const DMC_EXTENSION = 'DMC_vertex_animation';

/**
 * Frame and weight of glTF time `t` in a stream ({ startTime, endTime, fps,
 * frameCount }): t clamped to [startTime, endTime]; frame i shows
 * startTime + i / fps (the last one endTime); the result is frame `frame`
 * blended with frame + 1 by `weight` in [0, 1) (weight 0 at a frame's time).
 */
export function dmcFrameAt(stream, t) {
  const N = stream.frameCount, start = stream.startTime, end = stream.endTime, fps = stream.fps;
  if (N <= 1 || !(t > start)) return { frame: 0, weight: 0 };
  if (t >= end) return { frame: N - 1, weight: 0 };
  const timeOf = (i) => (i >= N - 1 ? end : start + i / fps);
  let i = Math.floor((t - start) * fps + 1e-9);
  i = Math.max(0, Math.min(N - 2, i));
  if (timeOf(i) > t && i > 0) i--; // the rounding guard of floor went one past
  const t0 = timeOf(i), t1 = timeOf(i + 1);
  if (t >= t1) return { frame: i + 1, weight: 0 };
  const w = t1 > t0 ? (t - t0) / (t1 - t0) : 0;
  return { frame: i, weight: w > 0 ? w : 0 };
}

// area-weighted vertex normals of triangles `indices` (three's computeVertexNormals), normalized
function vertexNormals(p, indices, out) {
  out.fill(0);
  for (let i = 0; i < indices.length; i += 3) {
    const a = indices[i] * 3, b = indices[i + 1] * 3, c = indices[i + 2] * 3;
    const ux = p[b] - p[a], uy = p[b + 1] - p[a + 1], uz = p[b + 2] - p[a + 2];
    const vx = p[c] - p[a], vy = p[c + 1] - p[a + 1], vz = p[c + 2] - p[a + 2];
    const nx = uy * vz - uz * vy, ny = uz * vx - ux * vz, nz = ux * vy - uy * vx;
    out[a] += nx; out[a + 1] += ny; out[a + 2] += nz;
    out[b] += nx; out[b + 1] += ny; out[b + 2] += nz;
    out[c] += nx; out[c + 1] += ny; out[c + 2] += nz;
  }
  for (let v = 0; v < out.length; v += 3) {
    const l = Math.hypot(out[v], out[v + 1], out[v + 2]);
    if (l > 0) { out[v] /= l; out[v + 1] /= l; out[v + 2] /= l; }
  }
  return out;
}

/**
 * One stream of a glTF's DMC_vertex_animation, made by DMCGLTFPlugin: an
 * Object3D (identity transform, at the root of gltf.scene) whose `time`
 * (glTF seconds; NaN: not playing) shows the stream. While it plays, each
 * target is drawn by `target.streamMesh`, a plain Mesh child of this object
 * with the glTF primitive's attributes and (a clone of) its material, but the
 * decoded world-space positions, per-frame normals, no skin and no morph
 * targets (the glTF's object, `target.object`, is hidden through its layers).
 * Default: the vertex shader reconstructs them; options.cpu: CPU attributes.
 */
export class DMCStream extends Object3D {
  constructor(stream, animation, targets, options = {}) {
    if (!stream) throw new Error('DMCStream cannot be cloned: load the glTF again for a second copy');
    super();
    this.isDMCStream = true;
    this.type = 'DMCStream';
    /** the extension's stream object (name, startTime, endTime, fps, frameCount, vertexCount, targets, ...) */
    this.stream = stream;
    this.name = stream.name;
    /** the decoded .dmc stream (the decoder's Animation, its segments kept) */
    this.animation = animation;
    /** per target: the JSON's fields and `object` (GLTFLoader's Mesh or SkinnedMesh), `streamMesh` (drawn while playing) */
    this.targets = targets;
    /** positions and normals written on the CPU each frame instead of the vertex shader (fixed at construction) */
    this.cpu = options.cpu === true;
    /** the clip that drives `time` (set by the plugin) */
    this.clip = null;
    /** the frame shown (the lower one when blending), -1 when not playing */
    this.frame = -1;
    /** the blend towards frame + 1 */
    this.weight = 0;
    this._time = NaN;
    this._cache = new Map(); // frame -> decoded positions (decoder order), the last few
    const V = animation.vertexCount;
    this._positions = this.cpu ? new Float32Array(V * 3) : null; // the CPU path's frame and normals
    this._normals = this.cpu ? new Float32Array(V * 3) : null;
    // the shader's uniforms (slot 2: the blend's second frame), shared by every target's material
    this.dmcUniforms = {
      dmcFeatures: { value: null }, dmcBasis: { value: null }, dmcAdjacency: { value: null },
      dmcTexels: { value: 1 }, dmcRow: { value: 0 }, dmcDirect: { value: 0 },
      dmcFeatures2: { value: null }, dmcBasis2: { value: null },
      dmcTexels2: { value: 1 }, dmcRow2: { value: 0 }, dmcDirect2: { value: 0 }, dmcWeight: { value: 0 },
    };
    this._gpu = null; // { segments, box }: made at the first play on the GPU
  }

  get fps() { return this.stream.fps; }
  get frameCount() { return this.stream.frameCount; }
  get startTime() { return this.stream.startTime; }
  get endTime() { return this.stream.endTime; }
  /** whether the stream is shown (time is a number) */
  get playing() { return !Number.isNaN(this._time); }

  /** glTF seconds; setting a number shows the stream at that time (dmcFrameAt),
   * NaN stops it (the glTF's objects come back). An AnimationMixer sets it
   * through the stream's clip (track `<uuid>.time`); stopping the action
   * restores NaN. */
  get time() { return this._time; }
  set time(t) {
    t = Number(t);
    if (Number.isNaN(t)) { this.stop(); return; }
    this._time = t;
    const { frame, weight } = dmcFrameAt(this.stream, t);
    this._start();
    if (frame !== this.frame || weight !== this.weight) this._show(frame, weight);
  }

  /** Stops showing the stream: the glTF's objects are drawn as they are. */
  stop() {
    this._time = NaN;
    if (this.frame < 0) return;
    for (const k of this.targets) {
      if (k.streamMesh) this.remove(k.streamMesh);
      if (k.object && k.savedLayers !== undefined) { k.object.layers.mask = k.savedLayers; k.savedLayers = undefined; }
    }
    this.frame = -1;
    this.weight = 0;
  }

  /** The CPU's positions at glTF time t: vertexCount * 3 floats, the stream's
   * (glTF) vertex order, target k at firstVertex; the decoded frame bit for
   * bit at a frame's time, else the blend (what the shader draws, up to float
   * rounding). For picking, bounds, physics. */
  positionsAt(t, out) {
    const { frame, weight } = dmcFrameAt(this.stream, Number(t));
    if (!this._scratch) this._scratch = new Float32Array(this.animation.vertexCount * 3);
    return this.animation.vertexMap.gather(this._blend(frame, weight, this._scratch), out);
  }

  /** Makes `material` draw this stream (a ShaderMaterial that includes
   * <begin_vertex> and <beginnormal_vertex>, with a dmcSource attribute:
   * the decoder-order vertex of each drawn one). Returns the material. */
  patchMaterial(material) {
    return patchShader(material, this);
  }

  /** the #defines of the streams' shader variant: a vertex map, two frames blended */
  dmcDefines() { return '#define DMC_MAPPED\n#define DMC_BLEND\n'; }

  // the decoded positions of a frame, decoder order (a few kept)
  _frame(f) {
    let p = this._cache.get(f);
    if (p) { this._cache.delete(f); this._cache.set(f, p); return p; } // the most recent last
    if (this._cache.size >= 3) { // reuse the least recent's array
      p = this._cache.values().next().value;
      this._cache.delete(this._cache.keys().next().value);
    }
    p = this.animation.positionsAt(f, p);
    this._cache.set(f, p);
    return p;
  }

  // frame blended with frame + 1 by weight (double precision, stored as float32), decoder order, into p
  _blend(frame, weight, p) {
    const a = this._frame(frame);
    if (weight > 0 && frame + 1 < this.stream.frameCount) {
      const b = this._frame(frame + 1), u = 1 - weight;
      for (let i = 0; i < p.length; i++) p[i] = u * a[i] + weight * b[i];
    } else p.set(a);
    return p;
  }

  // the segments' textures, the adjacency for the normals, one box of every frame
  _gpuSetup() {
    const a = this.animation, V = a.vertexCount, box = new Box3();
    const segments = a.segments.map((seg) => gpuSegment(seg, V, box));
    const adj = packAdjacency(a.indices, V);
    this.dmcUniforms.dmcAdjacency.value = floatTexture(adj.data, TEX_WIDTH, adj.height);
    this._gpu = { segments, box, sphere: box.getBoundingSphere(new Sphere()) };
  }

  _start() {
    if (this.frame >= 0) return;
    if (!this.cpu && !this._gpu) this._gpuSetup();
    for (const k of this.targets) {
      if (!k.object) continue;
      if (!k.streamMesh) k.streamMesh = this.cpu ? cpuStreamMesh(k) : gpuStreamMesh(k, this);
      this.add(k.streamMesh);
      k.savedLayers = k.object.layers.mask;
      k.object.layers.disableAll();
    }
  }

  _show(frame, weight) {
    if (!(weight > 0 && frame + 1 < this.stream.frameCount)) weight = 0;
    if (this.cpu) this._showCpu(frame, weight); else this._showGpu(frame, weight);
    this.frame = frame;
    this.weight = weight;
  }

  // the GPU's frame: uniforms only (a FAMC frame is uploaded into its texture)
  _showGpu(frame, weight) {
    const u = this.dmcUniforms, V = this.animation.vertexCount;
    const at = (f) => this._gpu.segments.find((s) => f >= s.firstFrame && f < s.firstFrame + s.frameCount);
    bindFrame(u, at(frame), frame, V);
    if (weight > 0) bindFrame(u, at(frame + 1), frame + 1, V, '2');
    else for (const n of ['Features', 'Basis', 'Texels', 'Row', 'Direct']) u['dmc' + n + '2'].value = u['dmc' + n].value; // unread, but bound
    u.dmcWeight.value = weight;
  }

  // the CPU's frame: positions and welded normals gathered into each target's attributes
  _showCpu(frame, weight) {
    const p = this._blend(frame, weight, this._positions);
    vertexNormals(p, this.animation.indices, this._normals);
    const src = this.animation.vertexMap.source, n = this._normals;
    for (const k of this.targets) {
      const m = k.streamMesh;
      if (!m) continue;
      const pos = m.geometry.getAttribute('position'), nrm = m.geometry.getAttribute('normal');
      const P = pos.array, N = nrm.array;
      for (let v = 0; v < k.vertexCount; v++) {
        const s = src[k.firstVertex + v] * 3;
        P[3 * v] = p[s]; P[3 * v + 1] = p[s + 1]; P[3 * v + 2] = p[s + 2];
        N[3 * v] = n[s]; N[3 * v + 1] = n[s + 1]; N[3 * v + 2] = n[s + 2];
      }
      pos.needsUpdate = true;
      nrm.needsUpdate = true;
      m.geometry.computeBoundingBox();
      m.geometry.computeBoundingSphere();
    }
  }

  /** Frees the decoded stream, the stream meshes' geometries, materials
   * (the clones of the GPU path) and the textures. */
  dispose() {
    this.stop();
    for (const k of this.targets) {
      const m = k.streamMesh;
      if (!m) continue;
      m.geometry.dispose();
      if (!this.cpu) {
        for (const x of [m.material, m.customDepthMaterial, m.customDistanceMaterial].flat()) x.dispose();
      }
    }
    if (this._gpu) {
      for (const s of this._gpu.segments) disposeGpuSegment(s);
      this.dmcUniforms.dmcAdjacency.value.dispose();
      this._gpu = null;
    }
    this.animation.dispose();
    this._cache.clear();
  }
}

// The geometry of a target's stream mesh: the primitive's attributes but
// `skip`, no morph targets, indices turned for a mirrored node (counter-
// clockwise in world space: three takes the front face from the model
// matrix's determinant, positive here, and has no per-material setting).
function streamGeometry(k, skip) {
  const src = k.object.geometry, g = new BufferGeometry();
  for (const [name, attr] of Object.entries(src.attributes)) if (!skip.includes(name)) g.setAttribute(name, attr);
  let index = src.index ? src.index.array : null;
  if (k.mirrored) {
    const n = index ? index.length : k.vertexCount, turned = new Uint32Array(n);
    for (let i = 0; i + 2 < n; i += 3) {
      turned[i] = index ? index[i] : i;
      turned[i + 1] = index ? index[i + 2] : i + 2;
      turned[i + 2] = index ? index[i + 1] : i + 1;
    }
    g.setIndex(new BufferAttribute(turned, 1));
  } else if (src.index) g.setIndex(src.index);
  for (const group of src.groups) g.addGroup(group.start, group.count, group.materialIndex);
  g.drawRange = { ...src.drawRange };
  return g;
}

function streamMeshOf(k, g, material) {
  const m = new Mesh(g, material);
  m.name = (k.object.name || 'mesh') + '_dmc';
  m.castShadow = k.object.castShadow;
  m.receiveShadow = k.object.receiveShadow;
  m.renderOrder = k.object.renderOrder;
  m.userData.dmcTarget = k;
  return m;
}

// CPU path: the glTF's material itself, own position and normal attributes
// (written by _showCpu), no tangents (the rest pose's would be wrong: three
// derives the tangent frame from screen-space derivatives instead)
function cpuStreamMesh(k) {
  const g = streamGeometry(k, ['position', 'normal', 'tangent']);
  g.setAttribute('position', new BufferAttribute(new Float32Array(k.vertexCount * 3), 3));
  g.setAttribute('normal', new BufferAttribute(new Float32Array(k.vertexCount * 3), 3));
  return streamMeshOf(k, g, k.object.material);
}

// A clone of a glTF material (same textures) patched to draw `owner`: the
// glTF's object keeps the unpatched one, which it draws again on stop (three
// keys a program by material, not by object, so one material cannot be both).
const SOURCE_VERSION = Symbol('dmcSourceVersion');
function streamMaterial(material, owner) {
  const c = material.clone();
  if (Object.hasOwn(material, 'onBeforeCompile')) c.onBeforeCompile = material.onBeforeCompile;
  if (Object.hasOwn(material, 'customProgramCacheKey')) c.customProgramCacheKey = material.customProgramCacheKey;
  c[SOURCE_VERSION] = material.version;
  return patchShader(c, owner);
}

// Before each draw the clones copy their glTF materials again (Material.copy
// leaves the patch alone), so that a change the page makes to the glTF's
// material (a colour, a map) shows while the stream plays too; a material
// the page put on the stream mesh instead is patched, and left as it is.
function followMaterials(mesh, sources, owner) {
  const clones = [mesh.material].flat(), src = [sources].flat();
  for (let i = 0; i < clones.length; i++) {
    const c = clones[i], m = src[i];
    if (!(SOURCE_VERSION in c)) { patchShader(c, owner); continue; }
    if (!m || m.type !== c.type) continue;
    c.copy(m);
    if (c[SOURCE_VERSION] !== m.version) { c[SOURCE_VERSION] = m.version; c.needsUpdate = true; }
  }
}

// GPU path: the glTF's position and normal attributes stay as placeholders
// (three takes the vertex count from position and shades smooth with a
// normal; the shader reads neither), dmcSource maps each vertex to the
// stream's decoder-order vertex, the box holds every frame of the stream
function gpuStreamMesh(k, owner) {
  const g = streamGeometry(k, ['tangent']), src = owner.animation.vertexMap.source;
  const source = new Float32Array(k.vertexCount);
  for (let v = 0; v < k.vertexCount; v++) source[v] = src[k.firstVertex + v];
  g.setAttribute('dmcSource', new BufferAttribute(source, 1));
  g.boundingBox = owner._gpu.box.clone();
  g.boundingSphere = owner._gpu.sphere.clone();
  const material = k.object.material, m = streamMeshOf(k, g, Array.isArray(material)
    ? material.map((x) => streamMaterial(x, owner)) : streamMaterial(material, owner));
  m.customDepthMaterial = patchShader(new MeshDepthMaterial(), owner);
  m.customDistanceMaterial = patchShader(new MeshDistanceMaterial(), owner);
  m.raycast = () => {}; // its attributes are not what is drawn: stream.positionsAt(t) is
  m.onBeforeRender = () => followMaterials(m, k.object.material, owner);
  return m;
}

/**
 * A GLTFLoader plugin: `loader.register((parser) => new DMCGLTFPlugin(parser, { decoder }))`
 * (or registerDMC(loader, options)). For a glTF with DMC_vertex_animation it
 * decodes each stream (its buffer view, through the parser) and, after the
 * scene is built, adds a DMCStream per stream to gltf.scene and to
 * gltf.userData.dmcStreams, and its clip (a NumberKeyframeTrack `.time`
 * from startTime to endTime) to gltf.animations: appended to the glTF
 * animation named by the stream's `animation` when there is one (which then
 * plays both), else a new AnimationClip named after the stream.
 */
export class DMCGLTFPlugin {
  constructor(parser, options = {}) {
    this.name = DMC_EXTENSION;
    this.parser = parser;
    this.options = options;
  }

  _decoder() {
    const o = this.options;
    if (!o.decoder) o.decoder = createDecoder();
    return Promise.resolve(o.decoder);
  }

  async afterRoot(gltf) {
    const parser = this.parser, json = parser.json;
    const ext = json.extensions && json.extensions[DMC_EXTENSION];
    if (!ext || !Array.isArray(ext.streams) || !(json.extensionsUsed || []).includes(DMC_EXTENSION)) return;
    // the objects of (node, primitive) in the default scene
    const objects = new Map();
    gltf.scene.traverse((o) => {
      const a = parser.associations.get(o);
      if (!o.isMesh || !a || a.primitives === undefined) return;
      let n = o;
      while (n && !(parser.associations.get(n) && parser.associations.get(n).nodes !== undefined)) n = n.parent;
      if (n) objects.set(parser.associations.get(n).nodes + '/' + a.primitives, o);
    });
    const decoder = await this._decoder();
    const streams = [];
    for (const s of ext.streams) {
      let animation = null;
      try {
        const bytes = new Uint8Array(await parser.getDependency('bufferView', s.bufferView));
        for await (const e of decoder.stream(bytes)) if (e.type === 'header') animation = e.animation;
        const map = animation.vertexMap;
        if (!map || !map.originalOrder || map.vertexCount !== s.vertexCount)
          throw new Error(`its vertex map does not give the ${s.vertexCount} glTF-order vertices`);
      } catch (e) {
        if (animation) animation.dispose();
        console.warn(`DMCGLTFPlugin: stream "${s.name}" (buffer view ${s.bufferView}) is left out: ${e && e.message || e}`);
        continue;
      }
      const targets = [];
      for (const t of s.targets) {
        let object = objects.get(t.node + '/' + t.primitive) || null;
        if (!object) console.warn(`DMCGLTFPlugin: stream "${s.name}": node ${t.node} primitive ${t.primitive} is not in the scene`);
        else if (object.geometry.getAttribute('position').count !== t.vertexCount ||
                 t.firstVertex + t.vertexCount > s.vertexCount) {
          console.warn(`DMCGLTFPlugin: stream "${s.name}": node ${t.node} primitive ${t.primitive} has ` +
                       `${object.geometry.getAttribute('position').count} vertices, the target ${t.vertexCount} from ${t.firstVertex}: not driven`);
          object = null;
        }
        targets.push({ node: t.node, mesh: t.mesh, primitive: t.primitive, firstVertex: t.firstVertex,
                       vertexCount: t.vertexCount, mirrored: t.mirrored === true, object, streamMesh: null });
      }
      const player = new DMCStream(s, animation, targets, this.options);
      const track = new NumberKeyframeTrack(player.uuid + '.time', [s.startTime, s.endTime], [s.startTime, s.endTime]);
      let clip = Number.isInteger(s.animation) ? gltf.animations[s.animation] : null;
      if (clip) {
        clip.tracks.push(track);
        clip.resetDuration();
      } else {
        clip = new AnimationClip(s.name, -1, [track]);
        gltf.animations.push(clip);
      }
      player.clip = clip;
      gltf.scene.add(player);
      streams.push(player);
    }
    gltf.userData.dmcStreams = streams;
  }
}

/** Registers DMCGLTFPlugin on a GLTFLoader (one decoder, made when first
 * needed, for all its loads unless options.decoder is given). Returns the loader. */
export function registerDMC(loader, options = {}) {
  const shared = { ...options };
  return loader.register((parser) => new DMCGLTFPlugin(parser, shared));
}
