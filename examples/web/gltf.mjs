// gltf.mjs - plays a glTF morph-target animation (e.g. one written by
// tests/bench/pc2_to_morph_glb.mjs and compressed by gltfpack) with
// three.js, timing each step; the other side of the web benchmark
// (tests/bench/web_first_frame.mjs). gltf.html?src=URL
//
// Timeline, in ms from the start of the request (window.gltfTiming):
//   downloaded   the last byte is in
//   meshopt      + decoding every EXT_meshopt_compression buffer view alone
//                (the minimal loader: what any player must do before frame 0)
//   firstFrame   downloaded + three.js GLTFLoader.parse (which decodes them
//                itself) + the first render, finished (gl.finish)
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { MeshoptDecoder } from 'meshoptimizer/decoder';

const info = document.getElementById('info');
const src = new URLSearchParams(location.search).get('src');
const timing = { bytes: 0, renderFps: 0, error: null };
window.gltfTiming = timing;

// Decodes every compressed buffer view of a GLB (the minimal loader's work).
async function meshoptDecodeAll(glb) {
  const dv = new DataView(glb);
  const jsonLength = dv.getUint32(12, true);
  const json = JSON.parse(new TextDecoder().decode(new Uint8Array(glb, 20, jsonLength)));
  const binStart = 20 + jsonLength + 8;
  await MeshoptDecoder.ready;
  let bytes = 0;
  for (const view of json.bufferViews) {
    const ext = view.extensions && view.extensions.EXT_meshopt_compression;
    if (!ext) continue;
    const source = new Uint8Array(glb, binStart + (ext.byteOffset || 0), ext.byteLength);
    const target = new Uint8Array(ext.count * ext.byteStride);
    MeshoptDecoder.decodeGltfBuffer(target, ext.count, ext.byteStride, source, ext.mode, ext.filter || 'NONE');
    bytes += target.length;
  }
  return bytes;
}

async function main() {
  const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  renderer.setSize(innerWidth, innerHeight);
  document.body.appendChild(renderer.domElement);
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0x1c1f24);
  scene.add(new THREE.HemisphereLight(0xffffff, 0x333333, 1.5));
  const light = new THREE.DirectionalLight(0xffffff, 2);
  light.position.set(1, 2, 1.5);
  scene.add(light);
  const camera = new THREE.PerspectiveCamera(43, innerWidth / innerHeight, 0.01, 1000);
  await MeshoptDecoder.ready;

  const t0 = performance.now();
  const response = await fetch(src, { cache: 'no-store' });
  if (!response.ok) throw new Error('HTTP ' + response.status);
  const glb = await response.arrayBuffer();
  timing.bytes = glb.byteLength;
  timing.downloaded = performance.now() - t0;
  let t = performance.now();
  timing.decodedBytes = await meshoptDecodeAll(glb);
  timing.meshoptMs = performance.now() - t;
  timing.meshopt = timing.downloaded + timing.meshoptMs;

  t = performance.now();
  const loader = new GLTFLoader().setMeshoptDecoder(MeshoptDecoder);
  const gltf = await loader.parseAsync(glb, '');
  timing.parseMs = performance.now() - t;
  scene.add(gltf.scene);
  // framed like the dmc player (the bounds of frames 0, 20 and 40, not of
  // every morph target), so that both fill the screen alike
  gltf.scene.updateMatrixWorld(true);
  const box = new THREE.Box3(), v = new THREE.Vector3(), d = new THREE.Vector3();
  gltf.scene.traverse((o) => {
    if (!o.isMesh) return;
    const pos = o.geometry.attributes.position, morphs = o.geometry.morphAttributes.position || [];
    for (const f of [0, 20, 40]) {
      const m = f > 0 ? morphs[f - 1] : null;
      for (let i = 0; i < pos.count; i++) {
        v.fromBufferAttribute(pos, i);
        if (m) v.add(d.fromBufferAttribute(m, i));
        box.expandByPoint(v.applyMatrix4(o.matrixWorld));
      }
    }
  });
  const size = box.getSize(new THREE.Vector3()).length(), center = box.getCenter(new THREE.Vector3());
  camera.position.copy(center).add(new THREE.Vector3(0.3, 0.15, 1).normalize().multiplyScalar(size * 1.3));
  camera.near = size / 100;
  camera.far = size * 10;
  camera.updateProjectionMatrix();
  camera.lookAt(center);
  const mixer = new THREE.AnimationMixer(gltf.scene);
  if (gltf.animations[0]) mixer.clipAction(gltf.animations[0]).play();
  mixer.update(0);
  t = performance.now();
  renderer.render(scene, camera);
  renderer.getContext().finish();
  timing.renderMs = performance.now() - t;
  // without the extra meshopt pass above: what three.js alone takes
  timing.firstFrame = timing.downloaded + timing.parseMs + timing.renderMs;
  console.log('gltf:first-frame ' + JSON.stringify(timing));

  let last = performance.now(), count = 0, start = last;
  renderer.setAnimationLoop((now) => {
    mixer.update(Math.min(0.25, (now - last) / 1000));
    last = now;
    renderer.render(scene, camera);
    count++;
    if (now - start >= 1000) { timing.renderFps = count * 1000 / (now - start); count = 0; start = now; }
    info.textContent = `${(timing.bytes / 1024).toFixed(0)} KiB, downloaded ${timing.downloaded.toFixed(0)} ms, ` +
      `meshopt ${timing.meshoptMs.toFixed(1)} ms, three.js parse ${timing.parseMs.toFixed(0)} ms, ` +
      `first frame ${timing.firstFrame.toFixed(0)} ms, ${timing.renderFps.toFixed(1)} fps`;
  });
}

main().catch((e) => {
  timing.error = String(e && e.message || e);
  info.textContent = 'error: ' + timing.error;
  console.log('gltf:error ' + timing.error);
});
