// Loads a morph-target export (io::exportMorphTargets) with three.js' GLTFLoader under node and checks what a web
// viewer would see: one mesh with N morph targets, morphTargetDictionary from mesh.extras.targetNames, the weights.
// three is pinned in package.json next to this script (npm ci --prefix tests/io).
//
//   node tests/io/three_morph_check.mjs FILE.glb NAME1,NAME2,... W1,W2,...
// Exit status 0 when everything matches, 1 on a mismatch or load error, 2 when three is not installed.
import { readFile } from 'node:fs/promises';

// GLTFLoader reaches for a few browser globals: `self` (URL.createObjectURL for embedded images) and an image
// decoder. Node has URL and Blob; images are not decoded here (the texture is checked by the validator), so the
// texture loader's failure is expected and only logged by three.
globalThis.self = globalThis;

let GLTFLoader;
try {
  ({ GLTFLoader } = await import('three/examples/jsm/loaders/GLTFLoader.js'));
} catch (e) {
  console.error(`three_morph_check: the three package is missing (${e.code ?? e.message}); ` +
                'install it with: npm ci --prefix tests/io');
  process.exit(2);
}

const [file, namesArg, weightsArg] = process.argv.slice(2);
if (!file || namesArg === undefined || weightsArg === undefined) {
  console.error('usage: node three_morph_check.mjs FILE.glb NAME1,NAME2,... W1,W2,...');
  process.exit(2);
}
const names = namesArg.split(',');
const weights = weightsArg.split(',').map(Number);

// three logs "Couldn't load texture" for the image it cannot decode here; keep the output to our own lines.
const quietError = console.error;
console.error = (...args) => {
  if (String(args[0] ?? '').includes('GLTFLoader')) return;
  quietError(...args);
};
const warn = console.warn;
console.warn = (...args) => {
  if (String(args[0] ?? '').includes('GLTFLoader')) return;
  warn(...args);
};

const bytes = await readFile(file);
const buffer = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength);
let gltf;
try {
  gltf = await new Promise((resolve, reject) => new GLTFLoader().parse(buffer, '', resolve, reject));
} catch (e) {
  quietError(`${file}: GLTFLoader failed: ${e.message ?? e}`);
  process.exit(1);
}
console.error = quietError;

const meshes = [];
gltf.scene.traverse((o) => { if (o.isMesh) meshes.push(o); });
const problems = [];
if (meshes.length !== 1) problems.push(`${meshes.length} meshes, expected 1`);
const mesh = meshes[0];
if (mesh) {
  const targets = mesh.geometry.morphAttributes.position ?? [];
  if (targets.length !== names.length) problems.push(`${targets.length} morph targets, expected ${names.length}`);
  const count = mesh.geometry.attributes.position.count;
  for (const [i, t] of targets.entries())
    if (t.count !== count) problems.push(`target ${i} has ${t.count} vertices, the base ${count}`);
  // NORMAL per target: with target i at full weight, three.js shades with normalize(n + dn_i); those normals must
  // fit the morphed shape (within 3 degrees on average of the normals computed from the morphed positions), as the
  // base normals do not.
  const ntargets = mesh.geometry.morphAttributes.normal ?? [];
  if (ntargets.length !== names.length) problems.push(`${ntargets.length} NORMAL morph targets, expected ${names.length}`);
  const base = mesh.geometry.attributes.position, baseN = mesh.geometry.attributes.normal;
  const angle = (ax, ay, az, bx, by, bz) => {
    const la = Math.hypot(ax, ay, az), lb = Math.hypot(bx, by, bz);
    return Math.acos(Math.max(-1, Math.min(1, (ax * bx + ay * by + az * bz) / (la * lb)))) * 180 / Math.PI;
  };
  for (const [i, t] of targets.entries()) {
    const dn = ntargets[i];
    if (!dn || dn.count !== count) continue;
    const morphed = mesh.geometry.clone();
    for (const k of Object.keys(morphed.morphAttributes)) delete morphed.morphAttributes[k];
    const pos = morphed.attributes.position;
    for (let v = 0; v < count; ++v)
      pos.setXYZ(v, base.getX(v) + t.getX(v), base.getY(v) + t.getY(v), base.getZ(v) + t.getZ(v));
    morphed.computeVertexNormals();
    const geo = morphed.attributes.normal;
    let withDeltas = 0, baseOnly = 0;
    for (let v = 0; v < count; ++v) {
      withDeltas += angle(baseN.getX(v) + dn.getX(v), baseN.getY(v) + dn.getY(v), baseN.getZ(v) + dn.getZ(v),
                          geo.getX(v), geo.getY(v), geo.getZ(v));
      baseOnly += angle(baseN.getX(v), baseN.getY(v), baseN.getZ(v), geo.getX(v), geo.getY(v), geo.getZ(v));
    }
    withDeltas /= count;
    baseOnly /= count;
    console.log(`${file}: target ${names[i]}: mean normal error ${withDeltas.toFixed(2)} deg with its NORMAL deltas, ` +
                `${baseOnly.toFixed(2)} deg with the base normals`);
    if (!(withDeltas < 3)) problems.push(`target ${names[i]}: mean normal error ${withDeltas.toFixed(2)} deg`);
  }
  const dict = mesh.morphTargetDictionary ?? {};
  names.forEach((n, i) => {
    if (dict[n] !== i) problems.push(`morphTargetDictionary[${n}] = ${dict[n]}, expected ${i}`);
  });
  const infl = mesh.morphTargetInfluences ?? [];
  if (infl.length !== weights.length) problems.push(`${infl.length} influences, expected ${weights.length}`);
  weights.forEach((w, i) => {
    if (!(Math.abs((infl[i] ?? NaN) - w) < 1e-6)) problems.push(`influence ${i} = ${infl[i]}, expected ${w}`);
  });
}
if (problems.length) {
  for (const p of problems) quietError(`${file}: ${p}`);
  process.exit(1);
}
console.log(`${file}: three.js GLTFLoader: 1 mesh, ${names.length} morph targets (${names.join(', ')}), ` +
            `weights ${weights.join(', ')}`);
