// A random batch: N bodies drawn from the database's distribution (each coordinate normal with
// its component's variance, truncated at 2.5 sigma), written as rigged GLBs with a manifest of
// their measurements and a contact sheet of the first ones.
//
//   populace run scripts/random_batch.rhai -- DB OUT_DIR [N=100] [SEED=7]

if args.len() < 2 { throw "usage: populace run scripts/random_batch.rhai -- DB OUT_DIR [N] [SEED]"; }
let db = load_db(args[0]);
let out = args[1];
let n = if args.len() > 2 { parse_int(args[2]) } else { 100 };
let seed = if args.len() > 3 { parse_int(args[3]) } else { 7 };
mkdir(out);

let ys = sample(db, n, seed, #{min_distance: 0.0});
// Synthesis and export run in parallel inside batch_export.
let paths = batch_export(db, ys, out);
let csv = "name,stature_cm,waist_cm,hips_cm,mass_kg\n";
let first = [];
for i in 0..n {
    let m = measure_y(db, ys[i]);
    let name = paths[i].split_rev("/", 2)[0].split(".")[0];
    csv += `${name},${m.stature},${m.waist},${m.hips},${m.mass}` + "\n";
    if i < 12 { first.push(load(paths[i])); }
    progress(i + 1, n);
}
write_text(`${out}/manifest.csv`, csv);
sheet(first, `${out}/sheet.png`, #{width: 1600, height: 900});
print(`wrote ${n} bodies to ${out} (manifest.csv, sheet.png)`);
