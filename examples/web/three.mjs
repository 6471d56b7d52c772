// three.mjs - a dmc animation in three.js: a BufferGeometry holding only the
// triangles, and a MeshStandardMaterial patched (onBeforeCompile) so that
// its vertex shader reconstructs each position from the segment textures
// of renderer.mjs, exactly as the plain WebGL2 player does. Lighting,
// tone mapping and the rest stay three.js's; flatShading takes the normals
// from screen-space derivatives. three.html?src=URL
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { createDecoder } from 'dmc-decoder';
import { RECONSTRUCT_GLSL, TEX_WIDTH, packSegment } from './renderer.mjs';

const info = document.getElementById('info');
const src = new URLSearchParams(location.search).get('src');
const state = { animation: null, frame: 0, framesDrawn: 0, complete: false, error: null };
window.dmcThree = state;

const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(devicePixelRatio);
renderer.setSize(innerWidth, innerHeight);
document.body.appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0x1c1f24);
scene.add(new THREE.HemisphereLight(0xddeeff, 0x302520, 1.2));
const sun = new THREE.DirectionalLight(0xffffff, 2.5);
sun.position.set(1, 2, 1.5);
scene.add(sun);
const camera = new THREE.PerspectiveCamera(43, innerWidth / innerHeight, 0.01, 100);
const controls = new OrbitControls(camera, renderer.domElement);
addEventListener('resize', () => {
  camera.aspect = innerWidth / innerHeight;
  camera.updateProjectionMatrix();
  renderer.setSize(innerWidth, innerHeight);
});

// the uniforms the patched shader reads; textures swapped per segment
const uniforms = {
  uFeatures: { value: null }, uBasis: { value: null },
  uTexels: { value: 1 }, uRow: { value: 0 }, uWidth: { value: TEX_WIDTH },
};
const material = new THREE.MeshStandardMaterial({ color: 0xc07040, roughness: 0.6, metalness: 0.0, flatShading: true, side: THREE.DoubleSide });
material.onBeforeCompile = (shader) => {
  Object.assign(shader.uniforms, uniforms);
  shader.vertexShader = shader.vertexShader
    .replace('void main() {', RECONSTRUCT_GLSL + '\nvoid main() {')
    .replace('#include <begin_vertex>', 'vec3 transformed = reconstruct(gl_VertexID);');
};

function texture(data, width, height) {
  const t = new THREE.DataTexture(data, width, height, THREE.RGBAFormat, THREE.FloatType);
  t.minFilter = t.magFilter = THREE.NearestFilter;
  t.generateMipmaps = false;
  t.needsUpdate = true;
  return t;
}

const segments = [];
let mesh = null, startMs = 0;

function onHeader(a) {
  const geometry = new THREE.BufferGeometry();
  geometry.setIndex(new THREE.BufferAttribute(a.indices, 1));
  // three draws by the index; the position attribute only sets the vertex count (the shader ignores it)
  geometry.setAttribute('position', new THREE.BufferAttribute(new Float32Array(a.vertexCount * 3), 3));
  mesh = new THREE.Mesh(geometry, material);
  mesh.frustumCulled = false; // the attribute's bounds are not the animation's
  scene.add(mesh);
}

function onSegment(a, seg) {
  const p = packSegment(seg, a.vertexCount);
  segments[seg.index] = { first: seg.firstFrame, count: seg.frameCount, T: p.T,
    features: texture(p.features, TEX_WIDTH, p.featureHeight), basis: texture(p.basis, p.basisWidth, p.frames) };
  if (seg.index === 0) {
    // frame where it moves: the first segment's first, middle and last frames
    const box = new THREE.Box3(), last = seg.firstFrame + seg.frameCount - 1;
    for (const f of [seg.firstFrame, (seg.firstFrame + last) >> 1, last])
      box.union(new THREE.Box3().setFromArray(a.positionsAt(f)));
    const size = box.getSize(new THREE.Vector3()).length(), center = box.getCenter(new THREE.Vector3());
    controls.target.copy(center);
    camera.position.copy(center).add(new THREE.Vector3(0.5, 0.2, 1).normalize().multiplyScalar(size * 1.4));
    camera.near = size / 100;
    camera.far = size * 10;
    camera.updateProjectionMatrix();
    startMs = performance.now();
  }
  a.releaseSegment(seg.index);
}

function show(frame) {
  const s = segments.find((x) => x && frame >= x.first && frame < x.first + x.count);
  if (!s) return false;
  uniforms.uFeatures.value = s.features;
  uniforms.uBasis.value = s.basis;
  uniforms.uTexels.value = s.T;
  uniforms.uRow.value = frame - s.first;
  state.frame = frame;
  return true;
}

renderer.setAnimationLoop(() => {
  const a = state.animation;
  controls.update();
  if (a && a.framesDecoded > 0) {
    const f = Math.floor((performance.now() - startMs) / 1000 * a.fps) % a.frameCount;
    if (show(Math.min(f, a.framesDecoded - 1))) state.framesDrawn++;
    info.textContent = `${a.vertexCount} vertices, frame ${state.frame} / ${a.frameCount - 1}, ${a.framesDecoded} decoded`;
  }
  renderer.render(scene, camera);
});

async function main() {
  if (!src) return;
  const decoder = await createDecoder();
  const response = await fetch(src);
  if (!response.ok) throw new Error('cannot load ' + src + ': HTTP ' + response.status);
  for await (const ev of decoder.stream(response)) {
    state.animation = ev.animation;
    if (ev.type === 'header') onHeader(ev.animation);
    else if (ev.type === 'segment') onSegment(ev.animation, ev.segment);
    else state.complete = true;
  }
}
main().catch((e) => {
  state.error = e.message;
  info.textContent = 'Cannot play ' + src + ':\n' + e.message;
  info.className = 'error';
});
