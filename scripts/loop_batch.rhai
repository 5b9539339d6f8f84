// A random batch written as a plain loop, one body at a time: draw N coordinate vectors,
// synthesize each, export it, record its measurements. The same bodies as random_batch.rhai
// (same draws for the same seed), without its parallel batch_export: the shape to start from
// when each body needs its own treatment (a pose, a rename, a check) before it is written.
//
//   populace run scripts/loop_batch.rhai -- DB OUT_DIR [N=100] [SEED=7]

if args.len() < 2 { throw "usage: populace run scripts/loop_batch.rhai -- DB OUT_DIR [N] [SEED]"; }
let db = load_db(args[0]);
let out = args[1];
let n = if args.len() > 2 { parse_int(args[2]) } else { 100 };
let seed = if args.len() > 3 { parse_int(args[3]) } else { 7 };
mkdir(out);

let ys = sample(db, n, seed, #{min_distance: 0.0});
let csv = "name,stature_cm,waist_cm,hips_cm,mass_kg\n";
for i in 0..n {
    let name = `body_${(i + 10000).to_string().sub_string(1)}`;
    let body = synthesize_y(db, ys[i], name);
    export(body, `${out}/${name}.glb`);
    let m = measure_y(db, ys[i]);
    csv += `${name},${m.stature},${m.waist},${m.hips},${m.mass}` + "\n";
    progress(i + 1, n);
}
write_text(`${out}/manifest.csv`, csv);
print(`wrote ${n} bodies to ${out} (manifest.csv)`);
