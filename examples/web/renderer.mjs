// renderer.mjs - draws a dmc animation with WebGL2, reconstructing every
// vertex position on the GPU from the decoded segment (js/src/index.d.ts,
// "Segment"):
//
//   p[a] = mean[a F + t] + sum_j features[j V + v] * basis[(a F + t) B + j]
//
// Per segment, two RGBA32F textures (read with texelFetch only, so no
// filtering and no OES_texture_float_linear are needed; SwiftShader and
// every WebGL2 implementation can sample them in a vertex shader):
//
//   features: vertex v's B features as T = ceil(B / 4) texels at v T .. v T + T - 1,
//             laid out row-major in a texture of width TEX_WIDTH;
//   basis:    one row per frame t of the segment: T texels of x coefficients,
//             T of y, T of z, then one texel (mean x, mean y, mean z, 0).
//
// A frame costs one integer uniform (the row); the position needs no vertex
// attribute: gl_VertexID is the vertex index. A FAMC segment (mode 2) has
// no PCA: its positions themselves (segment.positions) go up a frame at a
// time into an RGB32F texture of the vertices (rows of TEX_WIDTH texels),
// which reconstruct() reads as it is (uDirect), bit for bit. The one attribute is the
// vertex normal of the frame, which the player computes on the CPU
// (setNormals; until then, or with ?shading=flat, the fragment shader takes
// face normals from screen-space derivatives). The same shader
// with transform feedback reads the reconstructed positions back
// (readPositions), which is how tests/browser compares the GPU with the CPU.

export const TEX_WIDTH = 2048; // texels per row of the features texture (WebGL2 guarantees 2048)

export const RECONSTRUCT_GLSL = `
uniform highp sampler2D uFeatures;
uniform highp sampler2D uBasis;
uniform int uTexels;   // T = ceil(B / 4)
uniform int uRow;      // frame within the segment
uniform int uWidth;    // width of the features texture
uniform int uDirect;   // FAMC: uFeatures holds the frame's positions

vec3 reconstruct(int v) {
  if (uDirect != 0) return texelFetch(uFeatures, ivec2(v % uWidth, v / uWidth), 0).xyz;
  vec3 p = texelFetch(uBasis, ivec2(3 * uTexels, uRow), 0).xyz;
  int base = v * uTexels;
  for (int k = 0; k < uTexels; k++) {
    int i = base + k;
    vec4 f = texelFetch(uFeatures, ivec2(i % uWidth, i / uWidth), 0);
    p.x += dot(f, texelFetch(uBasis, ivec2(k, uRow), 0));
    p.y += dot(f, texelFetch(uBasis, ivec2(uTexels + k, uRow), 0));
    p.z += dot(f, texelFetch(uBasis, ivec2(2 * uTexels + k, uRow), 0));
  }
  return p;
}
`;

const DRAW_VS = `#version 300 es
precision highp float;
precision highp int;
${RECONSTRUCT_GLSL}
uniform mat4 uView;
uniform mat4 uProj;
uniform int uMapped;   // drawing the vertex map's vertices: aSource is the coded vertex
layout(location = 0) in vec3 aNormal;
layout(location = 1) in uint aSource;
layout(location = 2) in vec2 aUV;
out vec3 vViewPos;
out vec3 vNormal;
out vec2 vUV;
void main() {
  vec4 q = uView * vec4(reconstruct(uMapped != 0 ? int(aSource) : gl_VertexID), 1.0);
  vViewPos = q.xyz;
  vUV = aUV;
  vNormal = mat3(uView) * aNormal; // the orbit camera's view is a rotation and a translation
  gl_Position = uProj * q;
}
`;

// Smooth shading from the frame's vertex normals; without them, face
// normals from the screen-space derivatives of the view-space position.
const DRAW_FS = `#version 300 es
precision highp float;
in vec3 vViewPos;
in vec3 vNormal;
in vec2 vUV;
uniform vec3 uColor;
uniform int uSmooth;
uniform int uTextured;
uniform sampler2D uTexture;
out vec4 outColor;
void main() {
  vec3 n = uSmooth != 0 && dot(vNormal, vNormal) > 0.0 ? normalize(vNormal)
                                                       : normalize(cross(dFdx(vViewPos), dFdy(vViewPos)));
  vec3 toEye = normalize(-vViewPos);
  if (dot(n, toEye) < 0.0) n = -n; // both sides lit
  vec3 key = normalize(vec3(0.4, 0.7, 0.6));
  float diffuse = max(dot(n, key), 0.0);
  float fill = 0.2 * max(dot(n, toEye), 0.0);
  float sky = 0.5 + 0.5 * n.y;
  vec3 h = normalize(key + toEye);
  float spec = pow(max(dot(n, h), 0.0), 40.0) * 0.2;
  vec3 albedo = uTextured != 0 ? pow(texture(uTexture, vUV).rgb, vec3(2.2)) : uColor; // sRGB texels, linear light
  vec3 c = albedo * (0.08 + 0.1 * sky + 0.6 * diffuse + fill) + vec3(spec);
  outColor = vec4(pow(c, vec3(1.0 / 2.2)), 1.0);
}
`;

const FEEDBACK_VS = `#version 300 es
precision highp float;
precision highp int;
${RECONSTRUCT_GLSL}
out vec3 vPosition;
void main() {
  vPosition = reconstruct(gl_VertexID);
  gl_Position = vec4(0.0);
}
`;

const FEEDBACK_FS = `#version 300 es
precision highp float;
out vec4 outColor;
void main() { outColor = vec4(0.0); }
`;

function compile(gl, type, source) {
  const s = gl.createShader(type);
  gl.shaderSource(s, source);
  gl.compileShader(s);
  if (!gl.getShaderParameter(s, gl.COMPILE_STATUS))
    throw new Error('WebGL2 shader does not compile: ' + gl.getShaderInfoLog(s));
  return s;
}

function program(gl, vs, fs, feedback) {
  const p = gl.createProgram();
  gl.attachShader(p, compile(gl, gl.VERTEX_SHADER, vs));
  gl.attachShader(p, compile(gl, gl.FRAGMENT_SHADER, fs));
  if (feedback) gl.transformFeedbackVaryings(p, feedback, gl.SEPARATE_ATTRIBS);
  gl.linkProgram(p);
  if (!gl.getProgramParameter(p, gl.LINK_STATUS))
    throw new Error('WebGL2 program does not link: ' + gl.getProgramInfoLog(p));
  const u = {};
  for (const name of ['uFeatures', 'uBasis', 'uTexels', 'uRow', 'uWidth', 'uDirect', 'uView', 'uProj', 'uColor', 'uSmooth',
                      'uMapped', 'uTextured', 'uTexture'])
    u[name] = gl.getUniformLocation(p, name);
  return { p, u };
}

function floatTexture(gl, width, height, data) {
  const t = gl.createTexture();
  gl.bindTexture(gl.TEXTURE_2D, t);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.NEAREST);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.NEAREST);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE);
  gl.pixelStorei(gl.UNPACK_ALIGNMENT, 1);
  gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGBA32F, width, height, 0, gl.RGBA, gl.FLOAT, data);
  return t;
}

// The two textures' contents for one segment (see the top of this file).
export function packSegment(segment, vertexCount) {
  const F = segment.frameCount, B = segment.basisCount, V = vertexCount;
  const T = Math.max(1, Math.ceil(B / 4));
  const texels = V * T;
  const height = Math.max(1, Math.ceil(texels / TEX_WIDTH));
  const features = new Float32Array(TEX_WIDTH * height * 4);
  for (let j = 0; j < B; j++) {
    const src = segment.features.subarray(j * V, (j + 1) * V);
    const k = j >> 2, c = j & 3;
    for (let v = 0; v < V; v++) features[(v * T + k) * 4 + c] = src[v];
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

export class Renderer {
  constructor(canvas) {
    const gl = canvas.getContext('webgl2', { antialias: true, preserveDrawingBuffer: true });
    if (!gl) throw new Error('this browser has no WebGL2');
    this.gl = gl;
    this.canvas = canvas;
    this.draw = program(gl, DRAW_VS, DRAW_FS, null);
    this.feedback = program(gl, FEEDBACK_VS, FEEDBACK_FS, ['vPosition']);
    // aSource's value when no vertex map feeds it: WebGL2 wants an integer
    // generic value for an integer attribute
    gl.vertexAttribI4ui(1, 0, 0, 0, 0);
    this.vao = gl.createVertexArray();
    this.indexBuffer = null;
    this.normalBuffer = null;
    this.smooth = false; // setNormals was called for the mesh
    this.indexCount = 0;
    this.vertexCount = 0;
    this.segments = [];
    this.color = [0.75, 0.45, 0.25];
    this.maxTextureSize = gl.getParameter(gl.MAX_TEXTURE_SIZE);
    this.info = {
      renderer: gl.getParameter(gl.RENDERER),
      vendor: gl.getParameter(gl.VENDOR),
      colorBufferFloat: !!gl.getExtension('EXT_color_buffer_float'),
    };
    const dbg = gl.getExtension('WEBGL_debug_renderer_info');
    if (dbg) this.info.unmasked = gl.getParameter(dbg.UNMASKED_RENDERER_WEBGL);
    this.warmUp();
  }

  // One draw with a dummy segment while the file is still downloading:
  // drivers (SwiftShader among them) finish compiling a program at its
  // first use, which would otherwise delay the first frame.
  warmUp() {
    const gl = this.gl, zero = new Float32Array(4);
    const tex = [floatTexture(gl, 1, 1, zero), floatTexture(gl, 1, 1, zero)];
    gl.useProgram(this.draw.p);
    gl.activeTexture(gl.TEXTURE0);
    gl.bindTexture(gl.TEXTURE_2D, tex[0]);
    gl.activeTexture(gl.TEXTURE1);
    gl.bindTexture(gl.TEXTURE_2D, tex[1]);
    gl.uniform1i(this.draw.u.uFeatures, 0);
    gl.uniform1i(this.draw.u.uBasis, 1);
    gl.uniform1i(this.draw.u.uTexels, 0);
    gl.uniform1i(this.draw.u.uRow, 0);
    gl.uniform1i(this.draw.u.uWidth, 1);
    gl.bindVertexArray(this.vao);
    gl.drawArrays(gl.TRIANGLES, 0, 3);
    gl.bindVertexArray(null);
    gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
    gl.deleteTexture(tex[0]);
    gl.deleteTexture(tex[1]);
  }

  // after the header: the triangles (decoder order, as the features are);
  // with a vertex map (map: {source, indices, uvs}), its vertices and
  // triangles instead, each drawing the position of its source vertex
  setMesh(indices, vertexCount, map = null) {
    const gl = this.gl;
    this.dispose();
    this.vertexCount = vertexCount;
    this.mapped = !!map;
    const drawn = map ? map.source.length : vertexCount;
    this.indexCount = (map ? map.indices : indices).length;
    gl.bindVertexArray(this.vao);
    this.indexBuffer = gl.createBuffer();
    gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, this.indexBuffer);
    gl.bufferData(gl.ELEMENT_ARRAY_BUFFER, map ? map.indices : indices, gl.STATIC_DRAW);
    this.normalBuffer = gl.createBuffer();
    gl.bindBuffer(gl.ARRAY_BUFFER, this.normalBuffer);
    gl.bufferData(gl.ARRAY_BUFFER, drawn * 12, gl.DYNAMIC_DRAW);
    gl.enableVertexAttribArray(0);
    gl.vertexAttribPointer(0, 3, gl.FLOAT, false, 0, 0);
    if (map) {
      this.mapBuffers = [gl.createBuffer(), gl.createBuffer()];
      gl.bindBuffer(gl.ARRAY_BUFFER, this.mapBuffers[0]);
      gl.bufferData(gl.ARRAY_BUFFER, map.source, gl.STATIC_DRAW);
      gl.enableVertexAttribArray(1);
      gl.vertexAttribIPointer(1, 1, gl.UNSIGNED_INT, 0, 0);
      gl.bindBuffer(gl.ARRAY_BUFFER, this.mapBuffers[1]);
      gl.bufferData(gl.ARRAY_BUFFER, map.uvs || new Float32Array(drawn * 2), gl.STATIC_DRAW);
      gl.enableVertexAttribArray(2);
      gl.vertexAttribPointer(2, 2, gl.FLOAT, false, 0, 0);
    }
    gl.bindVertexArray(null);
    gl.bindBuffer(gl.ARRAY_BUFFER, null);
  }

  // the texture the vertex map's UVs address (an image, canvas or bitmap)
  setTexture(image) {
    const gl = this.gl;
    if (this.texture) gl.deleteTexture(this.texture);
    this.texture = gl.createTexture();
    gl.bindTexture(gl.TEXTURE_2D, this.texture);
    gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGBA, gl.RGBA, gl.UNSIGNED_BYTE, image);
    gl.generateMipmap(gl.TEXTURE_2D);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.LINEAR_MIPMAP_LINEAR);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_S, gl.REPEAT);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_T, gl.REPEAT);
  }

  // the vertex normals of the frame about to be drawn (3 floats a drawn vertex)
  setNormals(normals) {
    const gl = this.gl;
    gl.bindBuffer(gl.ARRAY_BUFFER, this.normalBuffer);
    gl.bufferSubData(gl.ARRAY_BUFFER, 0, normals);
    gl.bindBuffer(gl.ARRAY_BUFFER, null);
    this.smooth = true;
  }

  // uploads one decoded segment (or a preview of it, which a later call
  // replaces); its JS arrays may be dropped afterwards, but for a FAMC
  // segment's positions, which go up when one of its frames is drawn
  addSegment(segment) {
    if (segment.positions) return this.addPositions(segment);
    const gl = this.gl, s = packSegment(segment, this.vertexCount), old = this.segments[segment.index];
    if (s.featureHeight > this.maxTextureSize || s.frames > this.maxTextureSize)
      throw new Error('segment ' + segment.index + ' is too large for this GPU\'s textures (' +
                      this.maxTextureSize + ' texels a side)');
    if (old) {
      gl.deleteTexture(old.features);
      gl.deleteTexture(old.basis);
    }
    this.segments[segment.index] = {
      firstFrame: segment.firstFrame,
      frameCount: segment.frameCount,
      T: s.T,
      features: floatTexture(gl, TEX_WIDTH, s.featureHeight, s.features),
      basis: floatTexture(gl, s.basisWidth, s.frames, s.basis),
    };
  }

  // a FAMC segment: a texture for one frame's positions (filled by bind)
  addPositions(segment) {
    const gl = this.gl, rows = Math.ceil(this.vertexCount / TEX_WIDTH);
    if (rows > this.maxTextureSize) throw new Error('the mesh is too large for this GPU\'s textures');
    const t = gl.createTexture();
    gl.bindTexture(gl.TEXTURE_2D, t);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.NEAREST);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.NEAREST);
    gl.texStorage2D(gl.TEXTURE_2D, 1, gl.RGB32F, TEX_WIDTH, rows);
    this.segments[segment.index] = { firstFrame: segment.firstFrame, frameCount: segment.frameCount, T: 0,
                                     positions: segment.positions, shown: -1, features: t, basis: null };
  }

  segmentOf(frame) {
    for (const s of this.segments)
      if (s && frame >= s.firstFrame && frame < s.firstFrame + s.frameCount) return s;
    return null;
  }

  bind(prog, frame) {
    const gl = this.gl, s = this.segmentOf(frame);
    if (!s) return false;
    gl.useProgram(prog.p);
    gl.activeTexture(gl.TEXTURE0);
    gl.bindTexture(gl.TEXTURE_2D, s.features);
    gl.activeTexture(gl.TEXTURE1);
    gl.bindTexture(gl.TEXTURE_2D, s.basis);
    gl.uniform1i(prog.u.uFeatures, 0);
    gl.uniform1i(prog.u.uBasis, 1);
    gl.uniform1i(prog.u.uTexels, s.T);
    gl.uniform1i(prog.u.uRow, frame - s.firstFrame);
    gl.uniform1i(prog.u.uWidth, TEX_WIDTH);
    gl.uniform1i(prog.u.uDirect, s.positions ? 1 : 0);
    if (s.positions && s.shown !== frame) {
      // this frame's positions, x y z a texel, straight from the decoder's array
      const V = this.vertexCount, full = Math.floor(V / TEX_WIDTH), at = (frame - s.firstFrame) * V * 3;
      gl.activeTexture(gl.TEXTURE0);
      gl.bindTexture(gl.TEXTURE_2D, s.features);
      gl.pixelStorei(gl.UNPACK_ALIGNMENT, 1);
      if (full) gl.texSubImage2D(gl.TEXTURE_2D, 0, 0, 0, TEX_WIDTH, full, gl.RGB, gl.FLOAT, s.positions, at);
      if (V > full * TEX_WIDTH)
        gl.texSubImage2D(gl.TEXTURE_2D, 0, 0, full, V - full * TEX_WIDTH, 1, gl.RGB, gl.FLOAT, s.positions, at + full * TEX_WIDTH * 3);
      s.shown = frame;
    }
    return true;
  }

  // Draws `frame` with the camera's view and projection (column-major
  // Float32Array(16) each). Returns false when the frame has not arrived.
  render(frame, view, proj) {
    const gl = this.gl, c = this.canvas;
    const w = c.clientWidth * (window.devicePixelRatio || 1) | 0;
    const h = c.clientHeight * (window.devicePixelRatio || 1) | 0;
    if (w > 0 && h > 0 && (c.width !== w || c.height !== h)) { c.width = w; c.height = h; }
    gl.viewport(0, 0, c.width, c.height);
    gl.clearColor(0.11, 0.12, 0.14, 1);
    gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
    if (!this.indexCount || !this.bind(this.draw, frame)) return false;
    gl.enable(gl.DEPTH_TEST);
    gl.uniformMatrix4fv(this.draw.u.uView, false, view);
    gl.uniformMatrix4fv(this.draw.u.uProj, false, proj);
    gl.uniform3fv(this.draw.u.uColor, this.color);
    gl.uniform1i(this.draw.u.uSmooth, this.smooth ? 1 : 0);
    gl.uniform1i(this.draw.u.uMapped, this.mapped ? 1 : 0);
    const textured = this.mapped && !!this.texture;
    gl.uniform1i(this.draw.u.uTextured, textured ? 1 : 0);
    gl.activeTexture(gl.TEXTURE2);
    gl.bindTexture(gl.TEXTURE_2D, textured ? this.texture : null);
    gl.uniform1i(this.draw.u.uTexture, 2);
    gl.bindVertexArray(this.vao);
    gl.drawElements(gl.TRIANGLES, this.indexCount, gl.UNSIGNED_INT, 0);
    gl.bindVertexArray(null);
    return true;
  }

  // The GPU's positions of `frame` (vertexCount * 3 floats, decoder order),
  // by transform feedback of the same reconstruction the drawing uses.
  readPositions(frame) {
    const gl = this.gl, n = this.vertexCount * 3;
    if (!this.bind(this.feedback, frame)) throw new Error('frame ' + frame + ' has not arrived');
    const buf = gl.createBuffer();
    gl.bindBuffer(gl.TRANSFORM_FEEDBACK_BUFFER, buf);
    gl.bufferData(gl.TRANSFORM_FEEDBACK_BUFFER, n * 4, gl.STREAM_READ);
    const tf = gl.createTransformFeedback();
    gl.bindTransformFeedback(gl.TRANSFORM_FEEDBACK, tf);
    gl.bindBufferBase(gl.TRANSFORM_FEEDBACK_BUFFER, 0, buf);
    gl.enable(gl.RASTERIZER_DISCARD);
    gl.bindVertexArray(this.vao);
    gl.beginTransformFeedback(gl.POINTS);
    gl.drawArrays(gl.POINTS, 0, this.vertexCount);
    gl.endTransformFeedback();
    gl.bindVertexArray(null);
    gl.disable(gl.RASTERIZER_DISCARD);
    gl.bindBufferBase(gl.TRANSFORM_FEEDBACK_BUFFER, 0, null);
    gl.bindTransformFeedback(gl.TRANSFORM_FEEDBACK, null);
    const out = new Float32Array(n);
    gl.bindBuffer(gl.TRANSFORM_FEEDBACK_BUFFER, buf);
    gl.getBufferSubData(gl.TRANSFORM_FEEDBACK_BUFFER, 0, out);
    gl.bindBuffer(gl.TRANSFORM_FEEDBACK_BUFFER, null);
    gl.deleteTransformFeedback(tf);
    gl.deleteBuffer(buf);
    return out;
  }

  dispose() {
    const gl = this.gl;
    for (const s of this.segments) if (s) { gl.deleteTexture(s.features); gl.deleteTexture(s.basis); }
    this.segments = [];
    if (this.indexBuffer) gl.deleteBuffer(this.indexBuffer);
    if (this.normalBuffer) gl.deleteBuffer(this.normalBuffer);
    for (const b of this.mapBuffers || []) gl.deleteBuffer(b);
    this.mapBuffers = null;
    this.mapped = false;
    this.indexBuffer = this.normalBuffer = null;
    this.smooth = false;
    this.indexCount = 0;
  }
}
