#!/usr/bin/env node
// Runs the Khronos glTF-Validator (npm gltf-validator) on glTF/GLB/VRM files and prints one JSON line
// per file: {"file", "errors", "warnings", "infos", "hints", "messages": [{code, severity, pointer, message}]}.
// External resources are read from the file's own folder, as a viewer would.
// Exit status: 0 when every file has zero errors (and zero warnings with --strict), 1 otherwise, 2 on misuse.
import fs from 'node:fs';
import path from 'node:path';
import { createRequire } from 'node:module';
const require = createRequire(import.meta.url);
const validator = require('gltf-validator');

const args = process.argv.slice(2);
const strict = args.includes('--strict');
const files = args.filter((a) => !a.startsWith('--'));
if (files.length === 0) {
  console.error('usage: validate-gltf.mjs [--strict] FILE...');
  process.exit(2);
}

let failed = false;
for (const file of files) {
  const bytes = new Uint8Array(fs.readFileSync(file));
  const dir = path.dirname(file);
  const report = await validator.validateBytes(bytes, {
    uri: path.basename(file),
    maxIssues: 100000,
    externalResourceFunction: (uri) =>
      new Promise((resolve, reject) => {
        const p = path.resolve(dir, decodeURIComponent(uri));
        fs.readFile(p, (err, data) => (err ? reject(err.toString()) : resolve(new Uint8Array(data))));
      }),
  });
  const i = report.issues;
  const messages = i.messages.map((m) => ({ code: m.code, severity: m.severity, pointer: m.pointer ?? '', message: m.message }));
  console.log(JSON.stringify({ file, errors: i.numErrors, warnings: i.numWarnings, infos: i.numInfos, hints: i.numHints, messages }));
  if (i.numErrors > 0 || (strict && i.numWarnings > 0)) failed = true;
}
process.exitCode = failed ? 1 : 0;
