//! The ISO 20685-1 table: each mapping request on every example body of a database, by the
//! constrained mapping and by the thesis's GA (same request, same pins), with miss, crosstalk
//! and time.

use super::Stats;
use populace::io::db::Database;
use populace::job::Job;
use populace::mapping::constrained::{self, Request, SolveConfig};
use populace::mapping::ga::{self, GaConfig};
use populace::mapping::store::{self, Mappings};
use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

/// The requests of issue 7 with their ISO 20685-1 allowances (cm): 4 mm for stature and
/// lengths, 9 mm for large girths.
const REQUESTS: [(&str, f64, f64); 3] = [
    ("stature", 5.0, 0.4),
    ("waist", 8.0, 0.9),
    ("arm_length", -3.0, 0.4),
];

/// Largest drift (cm) a pinned measurement may show.
const PIN_ALLOWANCE: f64 = 0.2;

/// One row per request and method on the database `db`; the GA runs `generations` generations
/// of the thesis's population (Table 4.5) per body.
pub fn run(db: &Path, generations: usize) -> anyhow::Result<Vec<Stats>> {
    let db = Database::load(db)?;
    let maps = Mappings::of(&db)?;
    let space = store::space(&db, maps.measurements.clone())?;
    let ys = store::example_coords(&db);
    let mut out = Vec::new();
    for (name, delta, allowance) in REQUESTS {
        let mut rows = [Row::default(), Row::default()];
        for (b, y) in ys.iter().enumerate() {
            let before = space.measure(y);
            let now = before.get(name).unwrap_or(f64::NAN);
            let targets = BTreeMap::from([(name.to_string(), now + delta)]);
            let pinned = constrained::default_pins(&space, &targets);
            let drift_of = |after: &populace::measure::Measurements| {
                pinned
                    .iter()
                    .filter_map(|p| Some((after.get(p)? - before.get(p)?).abs()))
                    .fold(0.0, f64::max)
            };
            let t = Instant::now();
            let req = Request {
                targets: targets.clone(),
                pinned: pinned.clone(),
            };
            let s = maps
                .constrained
                .solve(&space, y, &req, &SolveConfig::default())?;
            let after = space.measure(&s.y);
            rows[0].add(
                t.elapsed().as_secs_f64(),
                (after.get(name).unwrap_or(f64::NAN) - now - delta).abs(),
                drift_of(&after),
                allowance,
            );
            let cfg = GaConfig {
                iterations: generations,
                target_factor: (now + delta) / now,
                others: pinned.clone(),
                seed: 7 + b as u64,
                ..Default::default()
            };
            let t = Instant::now();
            let r = ga::run(&space, y, name, &cfg, &Job::silent())?;
            let after = space.measure(&r.coords);
            rows[1].add(
                t.elapsed().as_secs_f64(),
                (after.get(name).unwrap_or(f64::NAN) - now - delta).abs(),
                drift_of(&after),
                allowance,
            );
        }
        for (method, row) in [
            "constrained (default pins)",
            &format!("GA, {generations} generations x 1000"),
        ]
        .iter()
        .zip(rows)
        {
            out.push(row.stats(&format!("{name} {delta:+} cm, {method}"), allowance));
        }
    }
    Ok(out)
}

/// Per-body results of one request and method.
#[derive(Default)]
struct Row {
    seconds: Vec<f64>,
    miss: Vec<f64>,
    drift: Vec<f64>,
    ok: usize,
}

impl Row {
    fn add(&mut self, s: f64, miss: f64, drift: f64, allowance: f64) {
        if miss <= allowance && drift <= PIN_ALLOWANCE {
            self.ok += 1;
        }
        self.seconds.push(s);
        self.miss.push(miss);
        self.drift.push(drift);
    }

    fn stats(mut self, case: &str, allowance: f64) -> Stats {
        let n = self.seconds.len();
        for v in [&mut self.seconds, &mut self.miss, &mut self.drift] {
            v.sort_by(f64::total_cmp);
        }
        let med = |v: &[f64]| v[v.len() / 2];
        Stats {
            case: case.into(),
            median_s: med(&self.seconds),
            min_s: self.seconds[0],
            max_s: self.seconds[n - 1],
            runs: n,
            extra: serde_json::json!({
                "within_iso": format!("{}/{n}", self.ok),
                "allowance_cm": allowance,
                "miss_cm_median": med(&self.miss),
                "miss_cm_worst": self.miss[n - 1],
                "pinned_drift_cm_median": med(&self.drift),
                "pinned_drift_cm_worst": self.drift[n - 1],
            }),
        }
    }
}
