// Validates each .glb named on the command line with the Khronos glTF-Validator (npm
// `gltf-validator`) and prints one JSON line per file: its path, the validator's version and its
// counts of errors, warnings, infos and hints, with the first messages. Exits 1 when any file has
// an error or a warning (infos and hints are printed, not counted as failures), 2 on bad use.
import { readFile } from "node:fs/promises";
import validator from "gltf-validator";

const files = process.argv.slice(2);
if (files.length === 0) {
  console.error("usage: node validate.mjs FILE.glb...");
  process.exit(2);
}
let failed = false;
for (const path of files) {
  const bytes = new Uint8Array(await readFile(path));
  const report = await validator.validateBytes(bytes, {
    uri: path,
    maxIssues: 50,
    // A .glb holds everything: no external resource to load.
    externalResourceFunction: (uri) => Promise.reject(new Error(`no external resource: ${uri}`)),
  });
  const i = report.issues;
  const out = {
    path,
    validator: report.validatorVersion,
    errors: i.numErrors,
    warnings: i.numWarnings,
    infos: i.numInfos,
    hints: i.numHints,
    nodes: report.info?.nodeCount ?? null,
    animations: report.info?.animationCount ?? null,
    messages: i.messages.slice(0, 10).map((m) => `${m.code} ${m.pointer ?? ""}: ${m.message}`),
  };
  console.log(JSON.stringify(out));
  if (i.numErrors > 0 || i.numWarnings > 0) failed = true;
}
process.exit(failed ? 1 : 0);
