// three.js's CPU path for morph targets and skinning, as the independent reference for
// sinew's tests: loads a GLB with GLTFLoader, plays clip CLIP (LoopOnce, clamped) to each
// time with AnimationMixer.setTime, and prints one JSON object:
// {"three", "frames": [{"t", "meshes": [{"node", "mesh", "primitive", "weights",
//   "positions": [x, y, z, ...]}]}]}
// Positions come from Mesh.getVertexPosition (morphs, then the bone transform for skinned
// meshes), in the mesh object's local space (the glTF node's space). Textures are not
// decoded (Node has no image decoder; positions do not depend on them).
// Usage: node morph.mjs FILE.glb CLIP T1 [T2 ...] [--set NODE=W0,W1,...]
//   CLIP: index, or -1 for no clip; --set overrides the weights of the meshes of glTF node
//   NODE after the clip is applied (repeatable).
import { readFileSync } from "node:fs";
import * as THREE from "three";
import { GLTFLoader } from "three/examples/jsm/loaders/GLTFLoader.js";

const [file, clipArg, ...rest] = process.argv.slice(2);
const timeArgs = [];
const overrides = new Map();
for (let i = 0; i < rest.length; i++) {
  if (rest[i] === "--set") {
    const [node, ws] = rest[++i].split("=");
    overrides.set(Number(node), ws.split(",").map(Number));
  } else {
    timeArgs.push(rest[i]);
  }
}
const bytes = readFileSync(file);
const ab = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength);

// No image decoding in Node: every texture load resolves to an empty texture.
THREE.TextureLoader.prototype.load = function () { return new THREE.Texture(); };
globalThis.self = globalThis;
delete globalThis.createImageBitmap;

const loader = new GLTFLoader();
const gltf = await new Promise((resolve, reject) => loader.parse(ab, "", resolve, reject));
const scene = gltf.scene;
const parser = gltf.parser;
const clip = Number(clipArg);
const mixer = new THREE.AnimationMixer(scene);
if (clip >= 0) {
  const action = mixer.clipAction(gltf.animations[clip]);
  action.setLoop(THREE.LoopOnce, 1);
  action.clampWhenFinished = true;
  action.play();
}

// The glTF (node, mesh, primitive) of a three mesh object.
function source(obj) {
  const a = parser.associations.get(obj) ?? {};
  let node = a.nodes;
  if (node === undefined && obj.parent) node = parser.associations.get(obj.parent)?.nodes;
  return { node, mesh: a.meshes, primitive: a.primitives ?? 0 };
}

const meshes = [];
scene.traverse((o) => { if (o.isMesh) meshes.push(o); });
const frames = [];
for (const ts of timeArgs) {
  const t = Number(ts);
  mixer.setTime(t);
  scene.updateMatrixWorld(true);
  const out = [];
  for (const m of meshes) {
    const src = source(m);
    if (overrides.has(src.node) && m.morphTargetInfluences) {
      overrides.get(src.node).forEach((w, i) => { m.morphTargetInfluences[i] = w; });
    }
    const n = m.geometry.attributes.position.count;
    const v = new THREE.Vector3();
    const positions = new Array(3 * n);
    for (let i = 0; i < n; i++) {
      m.getVertexPosition(i, v);
      positions[3 * i] = v.x; positions[3 * i + 1] = v.y; positions[3 * i + 2] = v.z;
    }
    out.push({ ...src, weights: m.morphTargetInfluences ? [...m.morphTargetInfluences] : [], positions });
  }
  frames.push({ t, meshes: out });
}
console.log(JSON.stringify({ three: THREE.REVISION, frames }));
