// three.js's skinned bounding box of a GLB at given times, as the independent reference for
// sinew's retargeting tests (feet on the ground): loads FILE with GLTFLoader, plays clip
// CLIP (LoopOnce, clamped) to each time with AnimationMixer.setTime, and prints one JSON
// object {"three", "frames": [{"t", "min": [x, y, z], "max": [x, y, z]}]}: the world-space
// bounds of every vertex of every mesh, each from Mesh.getVertexPosition (morphs, then the
// bones for skinned meshes) times the mesh's world matrix.
// Usage: node bounds.mjs FILE.glb CLIP T1 [T2 ...]   (CLIP: index, or -1 for the rest pose)
import { readFileSync } from "node:fs";
import * as THREE from "three";
import { GLTFLoader } from "three/examples/jsm/loaders/GLTFLoader.js";

const [file, clipArg, ...times] = process.argv.slice(2);
const bytes = readFileSync(file);
const ab = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength);

// No image decoding in Node: every texture load resolves to an empty texture (bounds do
// not depend on textures).
THREE.TextureLoader.prototype.load = function (url, onLoad) {
  const texture = new THREE.Texture();
  if (onLoad) setTimeout(() => onLoad(texture), 0);
  return texture;
};
globalThis.self = globalThis;
delete globalThis.createImageBitmap;

const gltf = await new Promise((resolve, reject) => new GLTFLoader().parse(ab, "", resolve, reject));
const scene = gltf.scene;
const mixer = new THREE.AnimationMixer(scene);
const clip = Number(clipArg);
if (clip >= 0) {
  const action = mixer.clipAction(gltf.animations[clip]);
  action.setLoop(THREE.LoopOnce, 1);
  action.clampWhenFinished = true;
  action.play();
}
const meshes = [];
scene.traverse((o) => { if (o.isMesh) meshes.push(o); });
const frames = [];
for (const ts of times.length ? times : ["0"]) {
  const t = Number(ts);
  mixer.setTime(t);
  scene.updateMatrixWorld(true);
  const box = new THREE.Box3();
  const v = new THREE.Vector3();
  for (const m of meshes) {
    const n = m.geometry.attributes.position.count;
    for (let i = 0; i < n; i++) {
      m.getVertexPosition(i, v);
      box.expandByPoint(v.applyMatrix4(m.matrixWorld));
    }
  }
  frames.push({ t, min: box.min.toArray(), max: box.max.toArray() });
}
console.log(JSON.stringify({ three: THREE.REVISION, frames }));
