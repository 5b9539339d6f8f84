// Runs the Khronos glTF validator on each GLB given; prints a summary line per file and
// exits 1 if any file has an error.
const fs = require('fs');
const path = require('path');
const validator = require(path.join(__dirname, 'node', 'node_modules', 'gltf-validator'));
(async () => {
  let failed = false;
  for (const f of process.argv.slice(2)) {
    const data = new Uint8Array(fs.readFileSync(f));
    // External resources (a texture beside the GLB) are read from the GLB's folder, so a
    // missing or broken texture file is an error too.
    const externalResourceFunction = (uri) =>
      new Promise((resolve, reject) => {
        fs.readFile(path.join(path.dirname(f), decodeURIComponent(uri)), (err, d) =>
          err ? reject(err.toString()) : resolve(new Uint8Array(d)));
      });
    const r = await validator.validateBytes(data, { maxIssues: 50, externalResourceFunction });
    const i = r.issues;
    console.log(`${path.basename(f)}: ${i.numErrors} errors, ${i.numWarnings} warnings, ${i.numInfos} infos`);
    for (const m of i.messages) {
      if (m.severity <= 1) console.log(`  ${m.severity === 0 ? 'ERROR' : 'warning'} ${m.code} ${m.pointer || ''}: ${m.message}`);
    }
    if (i.numErrors > 0) failed = true;
  }
  process.exit(failed ? 1 : 0);
})();
