// Runs the Khronos glTF validator (npm package gltf-validator, pinned in package.json next to this script) on each
// file named on the command line and prints a summary of its report: the issue counts and one line per issue.
// Exit status: 0 when no file has errors (warnings, infos and hints are printed but allowed; with --no-warnings a
// warning fails too), 1 when any file has errors (or warnings) or cannot be read, 2 when the validator itself is not
// installed (run `npm ci --prefix tests/io`).
//
//   node tests/io/gltf_validate.mjs [--no-warnings] MODEL.glb [MORE.glb ...]
import { readFile } from 'node:fs/promises';
import { createRequire } from 'node:module';

const require = createRequire(import.meta.url);
let validator;
try {
  validator = require('gltf-validator');
} catch (e) {
  console.error(`gltf_validate: the gltf-validator package is missing (${e.code ?? e.message}); ` +
                'install it with: npm ci --prefix tests/io');
  process.exit(2);
}

const noWarnings = process.argv.includes('--no-warnings');
const files = process.argv.slice(2).filter((a) => a !== '--no-warnings');
if (files.length === 0) {
  console.error('usage: node gltf_validate.mjs [--no-warnings] FILE.glb [FILE.glb ...]');
  process.exit(2);
}

const severityNames = ['error', 'warning', 'info', 'hint'];
let failed = false;
for (const file of files) {
  let bytes;
  try {
    bytes = new Uint8Array(await readFile(file));
  } catch (e) {
    console.error(`${file}: cannot read: ${e.message}`);
    failed = true;
    continue;
  }
  let report;
  try {
    // No externalResourceFunction: our files embed everything, so any external reference shows up as an issue.
    report = await validator.validateBytes(bytes, { uri: file, maxIssues: 0, writeTimestamp: false });
  } catch (e) {
    console.error(`${file}: the validator could not read it: ${e}`);
    failed = true;
    continue;
  }
  const s = report.issues;
  console.log(`${file}: gltf-validator ${report.validatorVersion}: ${s.numErrors} errors, ${s.numWarnings} warnings, ` +
              `${s.numInfos} infos, ${s.numHints} hints`);
  for (const m of s.messages) {
    console.log(`  ${severityNames[m.severity] ?? m.severity} ${m.code} at ${m.pointer ?? '-'}: ${m.message}`);
  }
  if (s.numErrors > 0 || (noWarnings && s.numWarnings > 0)) failed = true;
}
process.exit(failed ? 1 : 0);
