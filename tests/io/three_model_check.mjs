// Loads fishmodel's .glb model files with three.js' GLTFLoader under node, as a web viewer or engine would, and
// checks what it sees: the root node "fish" under its own name (the scene is named apart, so three.js does not
// rename it "fish_1"), a mesh "body" and one per fin (and twin, and eye), every mesh with normals and UVs, and the
// viewer convention: +Y up, the snout towards +Z, the body's axis params.length_m long (default 0.3 m) from
// z = -L/2 to +L/2, a dorsal fin above the axis. three is pinned in package.json next to this script.
//
//   node tests/io/three_model_check.mjs FILE.glb|DIR [...]
// Exit status 0 when every file passes, 1 on a mismatch or load error, 2 when three is not installed.
import { readFile, readdir, stat } from 'node:fs/promises';
import path from 'node:path';

globalThis.self = globalThis;  // GLTFLoader reaches for `self` (see three_morph_check.mjs)
let GLTFLoader, THREE;
try {
  ({ GLTFLoader } = await import('three/examples/jsm/loaders/GLTFLoader.js'));
  THREE = await import('three');
} catch (e) {
  console.error(`three_model_check: the three package is missing (${e.code ?? e.message}); ` +
                'install it with: npm ci --prefix tests/io');
  process.exit(2);
}
const quietError = console.error, warn = console.warn;
console.error = (...a) => { if (!String(a[0] ?? '').includes('GLTFLoader')) quietError(...a); };
console.warn = (...a) => { if (!String(a[0] ?? '').includes('GLTFLoader')) warn(...a); };

const files = [];
for (const arg of process.argv.slice(2)) {
  if ((await stat(arg)).isDirectory())
    for (const n of (await readdir(arg)).sort()) { if (n.endsWith('.glb')) files.push(path.join(arg, n)); }
  else files.push(arg);
}
if (!files.length) {
  quietError('usage: node three_model_check.mjs FILE.glb|DIR [...]');
  process.exit(2);
}

let failed = 0;
for (const file of files) {
  const bytes = await readFile(file);
  const problems = [];
  // params.length_m from our own extras (absent: the default).
  const jsonLen = bytes.readUInt32LE(12);
  const doc = JSON.parse(bytes.subarray(20, 20 + jsonLen).toString('utf8'));
  const L = doc.asset?.extras?.fishmodel?.params?.length_m ?? 0.3;
  let gltf;
  try {
    const buffer = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength);
    gltf = await new Promise((resolve, reject) => new GLTFLoader().parse(buffer, '', resolve, reject));
  } catch (e) {
    quietError(`FAIL ${file}: GLTFLoader failed: ${e.message ?? e}`);
    failed++;
    continue;
  }
  const scene = gltf.scene;
  scene.updateMatrixWorld(true);
  if (!scene.getObjectByName('fish')) problems.push('no object named "fish" (renamed by the loader?)');
  const meshes = [];
  scene.traverse((o) => { if (o.isMesh) meshes.push(o); });
  const body = meshes.find((m) => m.name === 'body');
  if (!body) problems.push(`no mesh named "body" (meshes: ${meshes.map((m) => m.name).join(', ')})`);
  for (const m of meshes) {
    if (!m.geometry.attributes.normal) problems.push(`${m.name}: no normals`);
    if (!m.geometry.attributes.uv) problems.push(`${m.name}: no UVs`);
  }
  const names = new Set(meshes.map((m) => m.name));
  if (names.size !== meshes.length) problems.push('two meshes share a name');
  let figures = '';
  if (body) {
    const pos = body.geometry.attributes.position, v = new THREE.Vector3();
    let zlo = Infinity, zhi = -Infinity;
    for (let i = 0; i < pos.count; ++i) {
      v.fromBufferAttribute(pos, i).applyMatrix4(body.matrixWorld);
      zlo = Math.min(zlo, v.z);
      zhi = Math.max(zhi, v.z);
    }
    // The body mesh's last vertex is the snout apex, its first the tail apex (fish::bodyMesh).
    const snout = new THREE.Vector3().fromBufferAttribute(pos, pos.count - 1).applyMatrix4(body.matrixWorld);
    const tail = new THREE.Vector3().fromBufferAttribute(pos, 0).applyMatrix4(body.matrixWorld);
    figures = `body z ${zlo.toFixed(4)}..${zhi.toFixed(4)} m, snout at z ${snout.z.toFixed(4)}`;
    if (Math.abs(zhi - zlo - L) > 0.01 * L || Math.abs(zhi + zlo) > 0.01 * L)
      problems.push(`body spans z ${zlo.toFixed(4)}..${zhi.toFixed(4)}, expected +-${(L / 2).toFixed(4)}`);
    if (!(snout.z > 0.45 * L) || !(tail.z < -0.45 * L)) problems.push('the snout is not towards +Z');
  }
  const dorsal = meshes.find((m) => m.name === 'dorsal');
  if (dorsal) {
    const box = new THREE.Box3().setFromObject(dorsal), c = new THREE.Vector3();
    box.getCenter(c);
    if (!(c.y > 0)) problems.push(`the dorsal fin is below the axis (centre y ${c.y.toFixed(4)})`);
  }
  if (problems.length) {
    failed++;
    quietError(`FAIL ${file}: ${problems.join('; ')}`);
  } else {
    console.log(`PASS ${file}: ${meshes.length} meshes (${meshes.map((m) => m.name).join(', ')}), ${figures}`);
  }
}
process.exit(failed ? 1 : 0);
