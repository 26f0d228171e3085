// Loads a .glb with three.js's GLTFLoader under node (no browser) and checks its morph targets.
// Usage: node load_glb_three.mjs FILE.glb EXPECTED_MORPH_TARGET_COUNT [T1,T2,…]
// Prints the head mesh's vertex count, morph target count and names (mesh.extras.targetNames ->
// morphTargetDictionary) and the base colour texture's size, then the head parts (mouth, teeth, eyes, hole
// patches: one mesh each, node names = part names) with theirs; exits 1 when loading fails or a count
// differs from the expected one (every part has the head's morph targets), 2 on bad usage. With times:
// plays animations[0] with an AnimationMixer and prints `load_glb_three: weights at T: w1 w2 …` (the head's
// morphTargetInfluences) for each time, and fails when a part's influences differ from the head's (exit 1
// also when the file has no animation).
//
// Shims, because node has no DOM: `self` (GLTFLoader reads self.URL), and ImageLoader.load, which in a
// browser makes an <img>. Ours reads the blob URL that GLTFLoader creates for the embedded image, checks
// the PNG signature and takes the size from its IHDR chunk, so the texture's presence is still checked.
import fs from 'node:fs';
import { resolveObjectURL } from 'node:buffer';

globalThis.self = globalThis;
const THREE = await import('three');
const { GLTFLoader } = await import('three/examples/jsm/loaders/GLTFLoader.js');

THREE.ImageLoader.prototype.load = function (url, onLoad, onProgress, onError) {
  const fail = (why) => { if (onError) onError(new Error(`image ${url}: ${why}`)); };
  const blob = url.startsWith('blob:') ? resolveObjectURL(url) : undefined;
  if (!blob) { fail('not an embedded image (expected a blob URL)'); return; }
  blob.arrayBuffer().then((buffer) => {
    const b = new Uint8Array(buffer);
    const png = [0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a];
    if (b.length < 24 || !png.every((v, i) => b[i] === v)) { fail('not a PNG'); return; }
    const view = new DataView(buffer);
    onLoad({ width: view.getUint32(16), height: view.getUint32(20), bytes: b.length });
  }, (e) => fail(e));
  return {};
};

const [file, expectedText, timesText] = process.argv.slice(2);
const expected = Number(expectedText);
if (!file || !Number.isInteger(expected)) {
  console.error('usage: node load_glb_three.mjs FILE.glb EXPECTED_MORPH_TARGET_COUNT');
  process.exit(2);
}

const data = fs.readFileSync(file);
const buffer = data.buffer.slice(data.byteOffset, data.byteOffset + data.byteLength);
let gltf;
try {
  gltf = await new Promise((resolve, reject) => new GLTFLoader().parse(buffer, '', resolve, reject));
} catch (e) {
  console.error(`load_glb_three: ${file}: GLTFLoader failed: ${e?.message ?? e}`);
  process.exit(1);
}

const meshes = [];
gltf.scene.traverse((o) => { if (o.isMesh) meshes.push(o); });
const mesh = meshes.find((m) => m.name === 'head') ?? (meshes.length === 1 ? meshes[0] : undefined);
if (!mesh) {
  console.error(`load_glb_three: ${file}: ${meshes.length} meshes and none named 'head'`);
  process.exit(1);
}
const parts = meshes.filter((m) => m !== mesh);
const geometry = mesh.geometry;
const vertices = geometry.attributes.position.count;
const morphs = geometry.morphAttributes.position ?? [];
const morphNormals = geometry.morphAttributes.normal ?? [];
const names = Object.keys(mesh.morphTargetDictionary ?? {});
const texture = mesh.material.map;
console.log(`load_glb_three: ${file}: ${vertices} vertices, ${geometry.index ? geometry.index.count / 3 : 0} triangles, ` +
            `${morphs.length} morph targets (${morphNormals.length} with normals), ` +
            `influences ${JSON.stringify(mesh.morphTargetInfluences)}`);
console.log(`load_glb_three: morph target names: ${names.join(' ')}`);
console.log(`load_glb_three: base colour texture: ${texture ? `${texture.image.width}x${texture.image.height} PNG` : 'none'}`);
let ok = morphs.length === expected && names.length === expected;
for (const m of morphs) ok = ok && m.count === vertices;
for (const part of parts) {
  const partMorphs = part.geometry.morphAttributes.position ?? [];
  const colours = part.geometry.attributes.color ? 'vertex colours' : part.material.map ? 'the skin texture' : 'no colour';
  console.log(`load_glb_three: part ${part.name}: ${part.geometry.attributes.position.count} vertices, ` +
              `${partMorphs.length} morph targets, ${colours}`);
  if (partMorphs.length !== expected) {
    console.error(`load_glb_three: ${file}: part ${part.name} has ${partMorphs.length} morph targets, expected ${expected}`);
    ok = false;
  }
}
console.log(`load_glb_three: ${parts.length} head part(s)`);
if (!ok) {
  console.error(`load_glb_three: ${file}: ${morphs.length} morph targets (${names.length} names), expected ${expected}`);
  process.exit(1);
}
console.log(`load_glb_three: OK, ${expected} morph targets`);
if (timesText) {
  if (gltf.animations.length === 0) {
    console.error(`load_glb_three: ${file}: no animation to play`);
    process.exit(1);
  }
  const clip = gltf.animations[0];
  console.log(`load_glb_three: animation "${clip.name}", ${clip.duration} s, ${clip.tracks.length} track(s)`);
  const mixer = new THREE.AnimationMixer(gltf.scene);
  mixer.clipAction(clip).play();
  for (const t of timesText.split(',').map(Number)) {
    mixer.setTime(t);
    console.log(`load_glb_three: weights at ${t}: ${mesh.morphTargetInfluences.map((w) => w.toPrecision(9)).join(' ')}`);
    for (const part of parts) {
      if (part.morphTargetInfluences.some((w, k) => w !== mesh.morphTargetInfluences[k])) {
        console.error(`load_glb_three: ${file}: part ${part.name}'s weights at ${t} differ from the head's`);
        process.exit(1);
      }
    }
  }
}
