#!/usr/bin/env node
// Validates glTF 2.0 files with the Khronos glTF validator (npm gltf-validator, installed by
// scripts/install-deps.sh into .tools/node_modules). Usage: validate-gltf.mjs FILE.glb [...]
// Prints one summary line per file (and each error); exits 1 when any file has errors, 2 when
// the validator itself is missing.
import { readFile } from 'node:fs/promises';
import { createRequire } from 'node:module';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
const require = createRequire(import.meta.url);
let validator;
for (const dir of [process.env.GLTF_VALIDATOR_DIR, path.join(here, '..', '.tools', 'node_modules', 'gltf-validator')]) {
  if (!dir) continue;
  try { validator = require(dir); break; } catch (e) { /* next candidate */ }
}
if (!validator) {
  console.error('validate-gltf: gltf-validator not found (run scripts/install-deps.sh)');
  process.exit(2);
}

const files = process.argv.slice(2);
if (files.length === 0) {
  console.error('usage: validate-gltf.mjs FILE.glb [FILE.glb ...]');
  process.exit(2);
}
let failed = false;
for (const file of files) {
  let report;
  try {
    const bytes = new Uint8Array(await readFile(file));
    report = await validator.validateBytes(bytes, {
      uri: file,
      maxIssues: 0,  // report everything
      // Resources referenced by .gltf files are read beside them.
      externalResourceFunction: (uri) => readFile(path.resolve(path.dirname(file), decodeURIComponent(uri)))
        .then((b) => new Uint8Array(b)),
    });
  } catch (e) {
    console.log(`${file}: validator failed: ${e}`);
    failed = true;
    continue;
  }
  const i = report.issues;
  console.log(`${file}: ${i.numErrors} errors, ${i.numWarnings} warnings, ${i.numInfos} infos, ${i.numHints} hints`);
  for (const m of i.messages) {
    if (m.severity === 0) console.log(`  error ${m.code} at ${m.pointer ?? ''}: ${m.message}`);
  }
  if (i.numErrors > 0) failed = true;
}
process.exit(failed ? 1 : 0);
