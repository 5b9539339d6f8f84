//! Mappings on a database of the 24 normalized MakeHuman bodies.

use crate::common::database_low;
use populace::mapping::constrained::{self, Request, SolveConfig};
use populace::mapping::store::{self, Mappings};
use std::collections::BTreeMap;

#[test]
fn constrained_requests_reach_targets_and_hold_pins() {
    let Some(db) = database_low() else { return };
    let maps = Mappings::learn(&db).unwrap();
    let space = store::space(&db, maps.measurements.clone()).unwrap();
    let ys = store::example_coords(&db);
    let mut worst = BTreeMap::new();
    for (name, delta, allowance) in [
        ("stature", 5.0, 0.4),
        ("waist", 8.0, 0.9),
        ("arm_length", -3.0, 0.4),
    ] {
        let mut miss: f64 = 0.0;
        let mut drift: f64 = 0.0;
        let mut steps = 0;
        for y in &ys {
            let now = space.measure(y).get(name).unwrap();
            let targets = BTreeMap::from([(name.to_string(), now + delta)]);
            let req = Request {
                pinned: constrained::default_pins(&space, &targets),
                targets,
            };
            let bound: f64 = std::env::var("BOUND")
                .ok()
                .and_then(|b| b.parse().ok())
                .unwrap_or(3.0);
            let steps_max: usize = std::env::var("STEPS")
                .ok()
                .and_then(|b| b.parse().ok())
                .unwrap_or(12);
            let s = maps
                .constrained
                .solve(
                    &space,
                    y,
                    &req,
                    &SolveConfig {
                        bound,
                        max_steps: steps_max,
                        ..Default::default()
                    },
                )
                .unwrap();
            if std::env::var("DBGM").is_ok() {
                eprintln!(
                    "  {name}: miss {:.3} drift {:.3} clamped {} steps {} conv {}",
                    s.target_error(),
                    s.pinned_drift(),
                    s.clamped.len(),
                    s.steps,
                    s.converged
                );
            }
            miss = miss.max(s.target_error());
            drift = drift.max(s.pinned_drift());
            steps = steps.max(s.steps);
        }
        eprintln!(
            "{name} {delta:+} cm: worst miss {miss:.3} cm, worst pinned drift {drift:.3} cm, steps <= {steps}"
        );
        worst.insert(name, (miss, drift, allowance));
    }
    for (name, (miss, drift, allowance)) in worst {
        assert!(miss <= allowance, "{name}: miss {miss} cm > {allowance} cm");
        assert!(drift <= 0.2, "{name}: pinned drift {drift} cm");
    }
}

#[test]
#[ignore]
fn dbg_one() {
    let Some(db) = database_low() else { return };
    let maps = Mappings::learn(&db).unwrap();
    let space = store::space(&db, maps.measurements.clone()).unwrap();
    let ys = store::example_coords(&db);
    let y = &ys[0];
    let now = space.measure(y).get("stature").unwrap();
    let targets = BTreeMap::from([("stature".to_string(), now + 5.0)]);
    let req = Request {
        pinned: constrained::default_pins(&space, &targets),
        targets,
    };
    eprintln!("sigma {:?}", space.sigma());
    eprintln!(
        "z0 {:?}",
        y.iter()
            .zip(space.sigma())
            .map(|(a, s)| a / s)
            .collect::<Vec<_>>()
    );
    let s = maps
        .constrained
        .solve(&space, y, &req, &SolveConfig::default())
        .unwrap();
    for (n, a, b) in &s.measurements {
        eprintln!("{n}: {a:.2} -> {b:.2}");
    }
    // Jacobian sanity: compare FD at y with stored at mean for stature row.
    let k = space.dim();
    let si = space.measurement_index("stature").unwrap();
    let row: Vec<f64> = (0..k)
        .map(|i| maps.constrained.jacobian[si * k + i])
        .collect();
    eprintln!("J stature {:?}", row);
    eprintln!("R stature {:?}", maps.constrained.regression.gradient(si));
}
