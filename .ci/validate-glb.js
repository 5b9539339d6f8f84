// Runs the Khronos glTF validator on each GLB given; prints a summary line per file and
// exits 1 if any file has an error.
const fs = require('fs');
const path = require('path');
const validator = require(path.join(__dirname, 'node', 'node_modules', 'gltf-validator'));
(async () => {
  let failed = false;
  for (const f of process.argv.slice(2)) {
    const data = new Uint8Array(fs.readFileSync(f));
    const r = await validator.validateBytes(data, { maxIssues: 50 });
    const i = r.issues;
    console.log(`${path.basename(f)}: ${i.numErrors} errors, ${i.numWarnings} warnings, ${i.numInfos} infos`);
    for (const m of i.messages) {
      if (m.severity <= 1) console.log(`  ${m.severity === 0 ? 'ERROR' : 'warning'} ${m.code} ${m.pointer || ''}: ${m.message}`);
    }
    if (i.numErrors > 0) failed = true;
  }
  process.exit(failed ? 1 : 0);
})();
