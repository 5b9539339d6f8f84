// Should the database grow? Normalize new example models onto the reference and measure how
// well the database's space explains each (the mean per-vertex reconstruction error against
// the database's growth threshold, the worst body region). Writes expansion.csv.
//
//   populace run scripts/expansion.rhai -- DB REFERENCE.glb OUT_DIR EXAMPLE...

if args.len() < 4 { throw "usage: populace run scripts/expansion.rhai -- DB REFERENCE.glb OUT_DIR EXAMPLE..."; }
let db = load_db(args[0]);
let reference = load_reference(args[1]);
let out = args[2];
mkdir(out);
let examples = [];
for i in 3..args.len() { examples.push(args[i]); }

let n = normalize(reference, examples);
let csv = "name,mean_mm,max_mm,threshold_mm,should_grow,worst_region\n";
let grow = 0;
for m in n.models {
    let e = db.expansion(m);
    let worst = if e.regions.is_empty() { "" } else { e.regions[0].name };
    csv += `${m.name},${e.mean_mm},${e.max_mm},${e.threshold_mm},${e.should_grow},${worst}` + "\n";
    if e.should_grow { grow += 1; }
    print(`${m.name}: ${e.reason}`);
}
write_text(`${out}/expansion.csv`, csv);
print(`${grow} of ${n.models.len()} new models should be added to the database`);
