// The three.js side of the peer benchmark: what a web developer's talking head does (GLTFLoader, the mesh's
// morph targets, MeshStandardMaterial from the glTF material, WebGLRenderer with antialias = MSAA), with
// our camera (camera.json) and our weights per frame (α_k = 1.5 sin(0.13 f (k+1) + k), as bench_peer_ours).
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';

const camera_json = await (await fetch('/camera.json')).json();
const { width, height } = camera_json;

const antialias = new URLSearchParams(location.search).get('msaa') !== '1';  // antialias: the canvas's 4x MSAA
const renderer = new THREE.WebGLRenderer({ antialias, alpha: true, preserveDrawingBuffer: false });
renderer.setPixelRatio(1);
renderer.setSize(width, height);
renderer.setClearColor(0x000000, 0);
document.body.appendChild(renderer.domElement);
const gl = renderer.getContext();

const scene = new THREE.Scene();
scene.add(new THREE.HemisphereLight(0xffffff, 0x404040, 1.0));
const key = new THREE.DirectionalLight(0xffffff, 2.0);
key.position.set(0.3, 0.4, 1.0);
scene.add(key);

const camera = new THREE.PerspectiveCamera();
camera.matrixAutoUpdate = false;
const view = new THREE.Matrix4().fromArray(camera_json.view);
camera.matrix.copy(view).invert();
camera.matrixWorld.copy(camera.matrix);
camera.matrixWorldInverse.copy(view);
camera.projectionMatrix.fromArray(camera_json.projection_gl);
camera.projectionMatrixInverse.copy(camera.projectionMatrix).invert();

const gltf = await new GLTFLoader().loadAsync('/model.glb');
scene.add(gltf.scene);
let face = null;
gltf.scene.traverse((o) => { if (o.isMesh && o.morphTargetInfluences && !face) face = o; });
if (!face) throw new Error('model.glb: no mesh with morph targets');

const pixels = new Uint8Array(width * height * 4), one_pixel = new Uint8Array(4);

function render_frame(f, readback) {
  const w = face.morphTargetInfluences;
  for (let k = 0; k < w.length; ++k) w[k] = 1.5 * Math.sin(0.13 * f * (k + 1) + k);
  renderer.render(scene, camera);
  // Without readback, one pixel is read: the frame done, as ours waits for its fence (Chromium's gl.finish
  // returns at once: 0.2 ms a frame).
  if (readback) gl.readPixels(0, 0, width, height, gl.RGBA, gl.UNSIGNED_BYTE, pixels);
  else gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, one_pixel);
}

function median(v) {
  const s = [...v].sort((a, b) => a - b);
  return s[Math.floor(s.length / 2)];
}

// Median interval between consecutive frames (ms), like bench_peer_ours.
window.run_frames = (frames, readback) => {
  const intervals = [];
  let last = performance.now();
  for (let f = 0; f < frames; ++f) {
    render_frame(f, readback);
    const now = performance.now();
    if (f > 0) intervals.push(now - last);
    last = now;
  }
  return median(intervals);
};

// Share of the pixels the face covers (alpha > 0) and what renders it.
window.coverage = () => {
  render_frame(0, true);
  let covered = 0;
  for (let i = 3; i < pixels.length; i += 4) covered += pixels[i] > 0;
  const info = gl.getExtension('WEBGL_debug_renderer_info');
  return {
    coverage: covered / (width * height),
    samples: gl.getParameter(gl.SAMPLES),
    renderer: info ? gl.getParameter(info.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER),
    morph_targets: face.morphTargetInfluences.length,
    vertices: face.geometry.attributes.position.count,
    material: face.material.type,
  };
};

for (let f = 0; f < 3; ++f) render_frame(f, false);  // warm-up (shader compile)
window.peer_ready = true;
