// The Khronos glTF validator on files given as arguments: one JSON line per
// file with its counts of errors, warnings, infos and hints, and the
// messages of the errors and warnings. tests/gltf_clients.rs reads the lines.
//
//   node tests/js/validate_gltf.mjs a.glb b.gltf ...
import { readFile } from 'node:fs/promises';
import validator from 'gltf-validator';

for (const file of process.argv.slice(2)) {
  const bytes = new Uint8Array(await readFile(file));
  const report = await validator.validateBytes(bytes, {
    uri: file,
    maxIssues: 0,
    externalResourceFunction: (uri) => Promise.reject(new Error(`external resource ${uri}: none expected`)),
  });
  const issues = report.issues;
  const serious = issues.messages
    .filter((m) => m.severity <= 1)
    .slice(0, 20)
    .map((m) => `${m.severity === 0 ? 'error' : 'warning'} ${m.code} ${m.pointer ?? ''}: ${m.message}`);
  console.log(JSON.stringify({
    file,
    validator: report.validatorVersion,
    errors: issues.numErrors,
    warnings: issues.numWarnings,
    infos: issues.numInfos,
    hints: issues.numHints,
    messages: serious,
    info: issues.messages.filter((m) => m.severity >= 2).slice(0, 5).map((m) => `${m.code}: ${m.message}`),
  }));
}
