// Validates GLB/glTF files with the Khronos glTF Validator; prints one JSON line per file:
// {"file", "errors", "warnings", "messages": [first error codes and pointers],
//  "warning_codes": [each warning's code, once]}.
// Exit status 0 when every file was read (errors are reported, not the exit status).
import { readFile } from "node:fs/promises";
import { validateBytes } from "gltf-validator";

for (const file of process.argv.slice(2)) {
  const bytes = new Uint8Array(await readFile(file));
  const report = await validateBytes(bytes, { maxIssues: 50, externalResourceFunction: () => Promise.reject("external") });
  const errors = report.issues.messages.filter((m) => m.severity === 0);
  const warningCodes = [...new Set(report.issues.messages.filter((m) => m.severity === 1).map((m) => m.code))];
  console.log(JSON.stringify({
    file,
    errors: report.issues.numErrors,
    warnings: report.issues.numWarnings,
    messages: errors.slice(0, 10).map((m) => `${m.code} ${m.pointer ?? ""}: ${m.message}`),
    warning_codes: warningCodes,

  }));
}
