// Automatic landmarks for a folder of new models: the ones that have a sidecar (annotated by
// hand) teach the convention, the others get their landmarks and contours detected with it
// and are written to OUT_DIR with their sidecars, plus landmarks.csv listing what to check by
// hand. With REFERENCE.glb its convention is learned too; with no annotated model and no
// reference, the built-in MakeHuman convention is used.
//
//   populace run scripts/landmark_folder.rhai -- IN_DIR OUT_DIR [REFERENCE.glb]

if args.len() < 2 { throw "usage: populace run scripts/landmark_folder.rhai -- IN_DIR OUT_DIR [REFERENCE.glb]"; }
let out = args[1];
mkdir(out);
let annotated = [];
let bare = [];
for path in files(args[0], "obj") {
    let m = load(path);
    if m.landmarks.len() > 0 { annotated.push(m); } else { bare.push(m); }
}
let options = #{learn_from: annotated};
if args.len() > 2 { options.reference = load(args[2]); }
if annotated.is_empty() && args.len() <= 2 { options = #{}; }
let csv = "name,convention,low_confidence\n";
// One call: the convention is learned once and the models are detected in parallel.
let found = detect_landmarks(bare, options);
for d in found {
    let m = d.model;
    export(m, `${out}/${m.name}.obj`);
    let flags = "";
    for n in d.low_confidence { flags += if flags == "" { n } else { " " + n }; }
    csv += `${m.name},"${d.convention}",${flags}` + "\n";
    print(`${m.name}: ${m.landmarks.len()} landmarks, check by hand: ${if flags == "" { "nothing" } else { flags }}`);
}
write_text(`${out}/landmarks.csv`, csv);
print(`${bare.len()} models placed, learned from ${annotated.len()} annotated`);
