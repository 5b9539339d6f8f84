// A stature x weight grid: every combination of statures (cm) and body weights, each body
// reached by the constrained mapping (stature: girths pinned) and then the annotation or the
// mass. Writes the bodies, a CSV of targets against what was reached, and a sheet.
//
//   populace run scripts/grid.rhai -- DB OUT_DIR
//

if args.len() < 2 { throw "usage: populace run scripts/grid.rhai -- DB OUT_DIR"; }
let db = load_db(args[0]);
let out = args[1];
mkdir(out);

let mean = measure_y(db, []);
let statures = [mean.stature - 10.0, mean.stature, mean.stature + 10.0];
// The `weight` annotation (0 thin .. 1 heavy) through the artistic mapping when the examples
// were annotated; otherwise the body mass in kg around the mean body's.
let annotated = db.parameters.contains("weight");
let weights = if annotated { [0.2, 0.5, 0.8] } else { [mean.mass - 8.0, mean.mass, mean.mass + 8.0] };
let key = if annotated { "weight" } else { "mass" };
let csv = `name,stature_target,stature_cm,${key},mass_kg,waist_cm,converged` + "\n";
let bodies = [];
let i = 0;
for s in statures {
    for w in weights {
        let params = #{stature: s};
        params[key] = w;
        let p = db.solve(params);
        // Stature and an annotation can pull against each other (short and heavy bodies are
        // rare in the data): then take the annotation's body and reach the stature from it,
        // its girths pinned, so the weight is kept as well as the data allows.
        if !p.converged {
            p = db.solve(#{stature: s}, #{from: p.y, max_steps: 40});
        }
        let name = `stature_${s.round()}_${key}_${w}`;
        let body = synthesize_y(db, p.y, name);
        let m = measure(body);
        csv += `${name},${s},${m.stature},${w},${m.mass},${m.waist},${p.converged}` + "\n";
        export(body, `${out}/${name}.glb`);
        bodies.push(body);
        i += 1;
        progress(i, statures.len() * weights.len());
    }
}
write_text(`${out}/grid.csv`, csv);
sheet(bodies, `${out}/grid.png`, #{width: 1500, height: 1500, cols: 3});
print(`wrote ${bodies.len()} grid bodies to ${out} (grid.csv, grid.png)`);
