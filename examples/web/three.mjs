// three.mjs - a dmc animation in three.js through the package's three.js
// entry, dmc-decoder/three (docs/THREE.md): DMCLoader streams the file into
// a DMCMesh, whose MeshStandardMaterial reconstructs positions and vertex
// normals on the GPU; an AnimationMixer plays mesh.animations[0] like any
// glTF clip. three.html?src=URL[&flat=1][&loop=0]
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { DMCLoader } from 'dmc-decoder/three';

const info = document.getElementById('info');
const params = new URLSearchParams(location.search);
const src = params.get('src');
const state = { animation: null, mesh: null, frame: 0, framesDrawn: 0, complete: false, error: null };
window.dmcThree = state;

const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(devicePixelRatio);
renderer.setSize(innerWidth, innerHeight);
renderer.shadowMap.enabled = true;
document.body.appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0x1c1f24);
scene.add(new THREE.HemisphereLight(0xddeeff, 0x302520, 1.2));
const sun = new THREE.DirectionalLight(0xffffff, 2.5);
sun.castShadow = true;
sun.shadow.mapSize.set(1024, 1024);
scene.add(sun, sun.target);
const camera = new THREE.PerspectiveCamera(43, innerWidth / innerHeight, 0.01, 100);
const controls = new OrbitControls(camera, renderer.domElement);
addEventListener('resize', () => {
  camera.aspect = innerWidth / innerHeight;
  camera.updateProjectionMatrix();
  renderer.setSize(innerWidth, innerHeight);
});

const material = new THREE.MeshStandardMaterial({ color: 0xc07040, roughness: 0.6, metalness: 0.0,
  flatShading: params.get('flat') === '1', side: THREE.DoubleSide });
const timer = new THREE.Timer();
let mixer = null, action = null;

// Aims the camera (and the shadow) at where the first segment moves: its
// first, middle and last frames, on the CPU (mesh.positionsAt).
function aim(mesh, seg) {
  const box = new THREE.Box3(), last = seg.firstFrame + seg.frameCount - 1;
  for (const f of [seg.firstFrame, (seg.firstFrame + last) >> 1, last])
    box.union(new THREE.Box3().setFromArray(mesh.positionsAt(f)));
  const size = box.getSize(new THREE.Vector3()).length(), center = box.getCenter(new THREE.Vector3());
  controls.target.copy(center);
  camera.position.copy(center).add(new THREE.Vector3(0.5, 0.2, 1).normalize().multiplyScalar(size * 1.4));
  camera.near = size / 100;
  camera.far = size * 10;
  camera.updateProjectionMatrix();
  sun.target.position.copy(center);
  sun.position.copy(center).add(new THREE.Vector3(1, 2, 1.5).normalize().multiplyScalar(size));
  const s = sun.shadow.camera;
  s.left = s.bottom = -size; s.right = s.top = size; s.near = size / 100; s.far = size * 3;
  s.updateProjectionMatrix();
  const ground = new THREE.Mesh(new THREE.CircleGeometry(size, 48), new THREE.MeshStandardMaterial({ color: 0x3a3f48 }));
  ground.rotation.x = -Math.PI / 2;
  ground.position.set(center.x, box.min.y, center.z);
  ground.receiveShadow = true;
  scene.add(ground);
}

renderer.setAnimationLoop((now) => {
  timer.update(now);
  controls.update();
  const mesh = state.mesh;
  if (mixer) {
    mixer.update(Math.max(0, timer.getDelta())); // a rAF time may precede the timer's start
    state.frame = mesh.frame;
    state.framesDrawn++;
    info.textContent = `${mesh.animation.vertexCount} vertices, frame ${mesh.frame} / ${mesh.frameCount - 1}, ` +
      `${mesh.framesDecoded} decoded${mesh.frame === mesh.framesDecoded - 1 && !mesh.complete ? ' (buffering)' : ''}\n` +
      `space: ${action.paused ? 'play' : 'pause'}`;
  }
  renderer.render(scene, camera);
});

addEventListener('keydown', (e) => {
  if (e.code === 'Space' && action) { e.preventDefault(); action.paused = !action.paused; }
});

function fail(e) {
  state.error = e && e.message ? e.message : String(e);
  info.textContent = 'Cannot play ' + src + ':\n' + state.error;
  info.className = 'error';
}

if (src) {
  const loader = new DMCLoader().setMaterial(material);
  loader.load(src, (mesh) => {
    // the first segment is on the GPU; the rest streams in
    state.mesh = mesh;
    state.animation = mesh.animation;
    mesh.castShadow = true;
    aim(mesh, mesh.animation.segments[0]);
    mesh.addEventListener('complete', () => { state.complete = true; });
    mesh.addEventListener('error', (e) => fail(e.error));
    if (mesh.complete) state.complete = true;
    scene.add(mesh);
    mixer = new THREE.AnimationMixer(mesh);
    action = mixer.clipAction(mesh.animations[0]);
    if (params.get('loop') === '0') { action.setLoop(THREE.LoopOnce, 1); action.clampWhenFinished = true; }
    action.play();
  }, undefined, fail);
}
