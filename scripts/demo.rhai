// The whole pipeline from a script: normalize the examples onto the rigged reference,
// analyze them into a database, map and synthesize new bodies, export, render, plot.
//
//   populace run scripts/demo.rhai -- [REFERENCE.glb] [EXAMPLES_DIR] [OUT_DIR]
//
// Defaults: the built-in samples (samples/reference.glb, samples/*.obj) into demo_out/.

let reference_path = if args.len() > 0 { args[0] } else { "samples/reference.glb" };
let examples_dir = if args.len() > 1 { args[1] } else { "samples" };
let out = if args.len() > 2 { args[2] } else { "demo_out" };
mkdir(out);

let reference = load_reference(reference_path);
print(`reference: ${reference}`);
let paths = files(examples_dir, "obj");
if paths.is_empty() { throw `no .obj examples in ${examples_dir}`; }

// 1. Normalize: every example in the reference's topology and rest pose.
let n = normalize(reference, paths);
let worst = 0.0;
for r in n.reports {
    if r.landmark_rms_mm > worst { worst = r.landmark_rms_mm; }
}
print(`normalized ${n.models.len()} examples; worst landmark RMS ${worst.to_string()} mm`);

// 2. Analyze: PCA keeping every component that moves the surface by at least 1 mm (the
//    thesis's 99% energy is one flag away: #{energy: 0.99}).
let db = analyze(n.models);
print(db);
db.save(`${out}/demo.db`);
plot_energy(db, `${out}/energy.png`);

// 3. Map and synthesize: from the mean body, taller, shorter, and fuller at the waist, the
//    other girths (or lengths) pinned and everything else following the data.
let mean = measure_y(db, []);
print(`mean body: stature ${mean.stature} cm, waist ${mean.waist} cm`);
let tall = synthesize(db, #{stature: mean.stature + 10.0}, "tall");
let short = synthesize(db, #{stature: mean.stature - 10.0}, "short");
let fuller = synthesize(db, #{waist: mean.waist + 8.0}, "fuller");
for m in [tall, short, fuller] {
    let s = measure(m);
    print(`${m.name}: stature ${s.stature} cm, waist ${s.waist} cm, mass ${s.mass} kg`);
    export(m, `${out}/${m.name}.glb`);
}

// 4. Pictures: one body, and a sheet of the examples beside the new ones.
render(tall, `${out}/tall.png`, #{view: "three-quarter", width: 360, height: 480});
let cast = [];
for i in 0..4 { cast.push(n.models[i]); }
cast += [tall, short, fuller];
sheet(cast, `${out}/sheet.png`, #{width: 1400, height: 600});
print(`wrote ${out}/demo.db, energy.png, tall.png, sheet.png and three GLBs`);
