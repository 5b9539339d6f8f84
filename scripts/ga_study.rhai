// A GA convergence study (thesis 3.3.1, Table 4.5): run the genetic algorithm for one
// measurement with several population sizes and seeds, and record best fitness per
// generation, the reached value and the crosstalk (how much the other mapped measurements
// moved). Writes ga.csv and a convergence plot; the mapping of the last run is stored in the
// database copy written to OUT_DIR/ga.db.
//
//   populace run scripts/ga_study.rhai -- DB OUT_DIR [MEASUREMENT=stature] [GENERATIONS=30]

if args.len() < 2 { throw "usage: populace run scripts/ga_study.rhai -- DB OUT_DIR [MEASUREMENT] [GENERATIONS]"; }
let db = load_db(args[0]);
let out = args[1];
let what = if args.len() > 2 { args[2] } else { "stature" };
let generations = if args.len() > 3 { parse_int(args[3]) } else { 30 };
mkdir(out);

let csv = "population,seed,generation,best_fitness\n";
let summary = "population,seed,start,target,reached,crosstalk_cm,seconds\n";
let curves = #{};
for population in [50, 200] {
    for seed in [1, 2] {
        let r = db.map_ga(what, #{
            population: population,
            crossovers: population / 10,
            randoms: population / 10,
            iterations: generations,
            seed: seed,
        });
        for g in 0..r.best_fitness.len() {
            csv += `${population},${seed},${g},${r.best_fitness[g]}` + "\n";
        }
        let secs = 0.0;
        for s in r.seconds { secs += s; }
        let reached = r.measurements[what].best;
        summary += `${population},${seed},${r.start},${r.target},${reached},${r.crosstalk_cm},${secs}` + "\n";
        curves[`population ${population}, seed ${seed}`] = r.best_fitness;
        print(`population ${population} seed ${seed}: ${what} ${r.start} -> ${reached} (target ${r.target}), crosstalk ${r.crosstalk_cm} cm`);
    }
}
write_text(`${out}/ga.csv`, csv);
write_text(`${out}/ga_summary.csv`, summary);
plot_series(`${out}/ga.png`, `GA convergence: ${what}`, curves, #{y_label: "best fitness (cm)"});
db.save(`${out}/ga.db`);
print(`wrote ${out}/ga.csv, ga_summary.csv, ga.png and ga.db`);
