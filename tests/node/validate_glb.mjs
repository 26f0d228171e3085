// Validates a .glb with the Khronos glTF validator (npm gltf-validator, its JS API).
// Usage: node validate_glb.mjs FILE.glb [FILE.glb …]
// Prints, per file, the counts of errors/warnings/infos/hints and every issue; exits 1 when any file has
// an error (or the validator cannot read it), 2 on bad usage.
import fs from 'node:fs';
import path from 'node:path';
import validator from 'gltf-validator';

const files = process.argv.slice(2);
if (files.length === 0) {
  console.error('usage: node validate_glb.mjs FILE.glb [FILE.glb …]');
  process.exit(2);
}

const severity = ['error', 'warning', 'info', 'hint'];
let failed = false;
for (const file of files) {
  let report;
  try {
    const bytes = fs.readFileSync(file);
    report = await validator.validateBytes(new Uint8Array(bytes), {
      uri: path.basename(file),
      format: 'glb',
      maxIssues: 0,  // 0 = no limit
      externalResourceFunction: (uri) =>
        Promise.reject(new Error(`model.glb must be self-contained, it references '${uri}'`)),
    });
  } catch (e) {
    console.error(`validate_glb: ${file}: the validator could not read it: ${e}`);
    failed = true;
    continue;
  }
  const issues = report.issues;
  console.log(`validate_glb: ${file}: validator ${report.validatorVersion}: ` +
              `${issues.numErrors} errors, ${issues.numWarnings} warnings, ` +
              `${issues.numInfos} infos, ${issues.numHints} hints`);
  for (const m of issues.messages) {
    console.log(`  ${severity[m.severity] ?? m.severity} ${m.code} at ${m.pointer ?? m.offset ?? '?'}: ${m.message}`);
  }
  if (report.info) {
    const i = report.info;
    console.log(`  info: ${i.drawCallCount} draw calls, ${i.totalVertexCount} vertices, ` +
                `${i.totalTriangleCount} triangles, morph targets: ${i.hasMorphTargets}, textures: ${i.hasTextures}`);
  }
  if (issues.numErrors > 0) failed = true;
}
process.exit(failed ? 1 : 0);
