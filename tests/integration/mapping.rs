//! Mappings on a database of the 24 normalized MakeHuman bodies.

mod requests;

use crate::common::database_low;
use populace::job::Job;
use populace::mapping::artistic::Method;
use populace::mapping::constrained::{self, Request, SolveConfig};
use populace::mapping::ga::{self, GaConfig};
use populace::mapping::store::{self, Mappings};
use std::collections::BTreeMap;

/// Each request on each of the 24 bodies: (reached within the ISO 20685-1 allowance with every
/// pinned measurement within 2 mm, worst miss cm, worst drift cm, missed at the bound).
type RequestRow = (&'static str, f64, usize, f64, f64, usize);

/// The workstation slider's requests (one measurement moved from each example, every measurement
/// of the other kind pinned) under the plausibility bound `bound`.
fn requests(bound: f64) -> Option<Vec<RequestRow>> {
    let db = database_low()?;
    let maps = Mappings::learn(&db).unwrap();
    let space = store::space(&db, maps.measurements.clone()).unwrap();
    let ys = store::example_coords(&db);
    let mut rows = Vec::new();
    // ISO 20685-1: 4 mm for stature and lengths, 9 mm for large girths.
    for (name, delta, allowance) in [
        ("stature", 5.0, 0.4),
        ("waist", 8.0, 0.9),
        ("arm_length", -3.0, 0.4),
    ] {
        let (mut ok, mut miss, mut drift, mut at_bound) = (0, 0.0f64, 0.0f64, 0);
        for y in &ys {
            let now = space.measure(y).get(name).unwrap();
            let targets = BTreeMap::from([(name.to_string(), now + delta)]);
            let req = Request {
                pinned: constrained::default_pins(&space, &targets),
                targets,
            };
            let s = maps
                .constrained
                .solve(
                    &space,
                    y,
                    &req,
                    &SolveConfig {
                        bound,
                        ..SolveConfig::default()
                    },
                )
                .unwrap();
            if s.target_error() <= allowance && s.pinned_drift() <= 0.2 {
                ok += 1;
            } else if s.at_bound {
                at_bound += 1;
            }
            miss = miss.max(s.target_error());
            drift = drift.max(s.pinned_drift());
        }
        eprintln!(
            "bound {bound}: {name} {delta:+} cm: {ok}/24 within {allowance} cm with pins within 2 mm, {at_bound} missed at the bound; worst miss {miss:.3} cm, worst drift {drift:.3} cm"
        );
        rows.push((name, delta, ok, miss, drift, at_bound));
    }
    Some(rows)
}

#[test]
fn a_dragged_slider_carries_its_jacobian_and_still_lands_on_each_target() {
    let Some(db) = database_low() else { return };
    let maps = Mappings::learn(&db).unwrap();
    let space = store::space(&db, maps.measurements.clone()).unwrap();
    let ys = store::example_coords(&db);
    for y0 in [&ys[0], &ys[7]] {
        let mut warm = constrained::Warm::default();
        let mut y = y0.clone();
        let start = space.measure(&y).get("stature").unwrap();
        // Eight 1 cm moves up, as a held key does in the workstation.
        for i in 1..=8 {
            let targets = BTreeMap::from([("stature".to_string(), start + i as f64)]);
            let req = Request {
                pinned: constrained::default_pins(&space, &targets),
                targets,
            };
            let s = maps
                .constrained
                .solve_warm(&space, &y, &req, &SolveConfig::default(), &mut warm)
                .unwrap();
            assert!(
                s.target_error() <= 0.4 && s.pinned_drift() <= 0.2,
                "move {i}: miss {} cm, drift {} cm",
                s.target_error(),
                s.pinned_drift()
            );
            y = s.y;
        }
        assert!(warm.is_set(), "the last solve left its Jacobian");
    }
}

#[test]
fn constrained_requests_reach_targets_and_hold_pins() {
    // Pinning every measurement of the other kind makes unusual bodies: the solver must still
    // meet them when the bound lets it (8 sigma, about the old box of 3 per component at its
    // corners), and at the default bound each miss must be one the bound explains.
    let Some(rows) = requests(8.0) else { return };
    for (name, _, ok, _, _, _) in rows {
        // Arm length reached 22 of 24 while a thigh's tape could jump to both legs when its
        // plane passed the crotch (+43 cm): the solves stalled at that step.
        assert_eq!(ok, 24, "{name}: only {ok}/24");
    }
    let Some(rows) = requests(SolveConfig::default().bound) else {
        return;
    };
    for (name, _, ok, _, _, at_bound) in rows {
        assert_eq!(
            ok + at_bound,
            24,
            "{name}: {ok}/24 met, {at_bound} at the bound"
        );
    }
}

#[test]
fn ga_follows_the_thesis_and_records_its_convergence() {
    let Some(db) = database_low() else { return };
    let maps = Mappings::learn(&db).unwrap();
    let space = store::space(&db, maps.measurements.clone()).unwrap();
    let y = store::example_coords(&db)[3].clone();
    let cfg = GaConfig {
        iterations: 30,
        population: 300,
        crossovers: 30,
        randoms: 30,
        ..Default::default()
    };
    let a = ga::run(&space, &y, "stature", &cfg, &Job::silent()).unwrap();
    let b = ga::run(&space, &y, "stature", &cfg, &Job::silent()).unwrap();
    assert_eq!(
        a,
        b.clone().with_seconds(&a.seconds),
        "same seed, same result"
    );
    eprintln!("GA best fitness {:?}", a.best_fitness);
    assert_eq!(a.best_fitness.len(), 30);
    assert!(
        a.best_fitness.windows(2).all(|w| w[1] <= w[0]),
        "elitism: {:?}",
        a.best_fitness
    );
    // Unmutated survivors keep their scores: each generation scores only the new and the
    // mutated, and the best specimen's kept score is its fitness measured afresh (eq. 3.19
    // over the thesis's three measurements).
    assert!(
        a.scored.iter().all(|&n| n > 0 && n < cfg.population),
        "{:?}",
        a.scored
    );
    let value = |n: &str| a.measurements.iter().find(|m| m.0 == n).unwrap();
    let fresh = (a.target - value("stature").2).abs()
        + ["arm_length", "waist"]
            .iter()
            .map(|n| (value(n).1 - value(n).2).abs())
            .sum::<f64>();
    let kept = *a.best_fitness.last().unwrap();
    assert!((fresh - kept).abs() < 1e-6, "kept {kept}, afresh {fresh}");
    assert!((a.target - a.start * 1.2).abs() < 1e-9);
    // The learned body is taller than the example; the crosstalk is reported, not hidden.
    let got = a.measurements.iter().find(|m| m.0 == "stature").unwrap().2;
    assert!(got > a.start, "stature {} -> {got}", a.start);
    assert!(a.crosstalk_cm() > 0.0);
}

#[test]
fn artistic_mapping_learns_makehuman_annotations() {
    let Some(db) = database_low() else { return };
    let maps = Mappings::learn(&db).unwrap();
    let art = maps
        .artistic
        .as_ref()
        .expect("the MakeHuman examples are annotated");
    for n in ["weight", "muscle", "height", "gender", "age", "proportions"] {
        assert!(
            art.names.iter().any(|a| a == n),
            "{n} missing from {:?}",
            art.names
        );
    }
    let poly = art.loo_poly_mm.expect("the polynomial map is learned");
    eprintln!(
        "artistic LOO: linear {:.2} mm, RBF {:.2} mm, polynomial {poly:.2} mm (ridges {:?})",
        art.loo_linear_mm,
        art.loo_rbf_mm,
        art.poly.as_ref().map(|p| p.ridge)
    );
    assert!(art.loo_linear_mm.is_finite() && art.loo_rbf_mm.is_finite());
    // Issue #27's bar: MakeHuman mixes its targets by products of piecewise-linear weights,
    // which the polynomial map follows (each fold's ridges chosen on its own 23 examples).
    assert!(
        poly < 20.0 && poly < art.loo_rbf_mm.min(art.loo_linear_mm),
        "{poly}"
    );
    assert_eq!(art.best(), Method::Polynomial);
    // Moving "weight" up makes a heavier body; "height" a taller one, by every method.
    let space = store::space(&db, maps.measurements.clone()).unwrap();
    for method in [Method::Linear, Method::Rbf, Method::Polynomial] {
        let at = |name: &str, v: f64| {
            let (y, _) = art.coords(&BTreeMap::from([(name.to_string(), v)]), method);
            space.measure(&y)
        };
        assert!(
            at("weight", 0.9).get("mass").unwrap() > at("weight", 0.1).get("mass").unwrap(),
            "{method:?}"
        );
        assert!(
            at("height", 0.9).get("stature").unwrap()
                > at("height", 0.1).get("stature").unwrap() + 5.0,
            "{method:?}"
        );
    }
    // A database mapped before the polynomial map (mappings version 1) still reads, and
    // maps annotations by the better of the other two.
    let mut v = serde_json::to_value(&maps).unwrap();
    let o = v.as_object_mut().unwrap();
    o.remove("version");
    let a = o["artistic"].as_object_mut().unwrap();
    a.remove("poly");
    a.remove("loo_poly_mm");
    let old: Mappings = serde_json::from_value(v).unwrap();
    assert_eq!(old.version, 1);
    let old_art = old.artistic.as_ref().unwrap();
    assert_ne!(old_art.best(), Method::Polynomial);
    let (y_old, _) = old_art.coords(&BTreeMap::from([("age".into(), 0.4)]), Method::Polynomial);
    let (y_lin, _) = art.coords(&BTreeMap::from([("age".into(), 0.4)]), Method::Linear);
    assert_eq!(y_old, y_lin);
    // Parameters combine: an annotation sets the start, a measurement is then reached.
    let p = maps
        .coords(
            &space,
            &BTreeMap::from([("muscle".to_string(), 0.8), ("stature".to_string(), 180.0)]),
            &[],
            Method::Linear,
            &SolveConfig::default(),
        )
        .unwrap();
    let s = p.solution.as_ref().unwrap();
    eprintln!(
        "muscle 0.8 + stature 180: {:?} at bound {} steps {} conv {}",
        s.targets, s.at_bound, s.steps, s.converged
    );
    assert!((space.measure(&p.y).get("stature").unwrap() - 180.0).abs() < 0.4);
    let e = maps
        .coords(
            &space,
            &BTreeMap::from([("hat".to_string(), 1.0)]),
            &[],
            Method::Linear,
            &SolveConfig::default(),
        )
        .unwrap_err();
    assert!(e.to_string().contains("known: stature"), "{e}");
}

#[test]
fn mappings_persist_in_the_database() {
    let Some(mut db) = database_low() else { return };
    let maps = Mappings::learn(&db).unwrap();
    maps.store(&mut db);
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("m.safetensors");
    db.save(&p).unwrap();
    let back = populace::io::db::Database::load(&p).unwrap();
    assert_eq!(Mappings::load(&back).unwrap().unwrap(), maps);
}

#[test]
fn a_selection_measured_from_its_support_alone_equals_the_whole_body() {
    // The searches synthesize only the vertices a selection reads; every measurement that can
    // be measured so must come out as on the whole body, at the examples and far from them.
    let Some(db) = database_low() else { return };
    let maps = Mappings::learn(&db).unwrap();
    let space = store::space(&db, maps.measurements.clone()).unwrap();
    let defs = space.measurer().definitions().to_vec();
    let mut ys: Vec<Vec<f64>> = store::example_coords(&db).into_iter().step_by(6).collect();
    ys.push(space.sigma().iter().map(|s| 3.0 * s).collect());
    ys.push(space.sigma().iter().map(|s| -2.5 * s).collect());
    let mut sparse = 0;
    for (i, d) in defs.iter().enumerate() {
        let mut which = vec![false; defs.len()];
        which[i] = true;
        // With a girth, as the GA asks (stature, arm length and one more).
        for j in ["stature", "arm_length"] {
            which[space.measurement_index(j).unwrap()] = true;
        }
        if space.measurer().support(Some(&which)).is_some() {
            sparse += 1;
        }
        for y in &ys {
            let whole = space.measure(y);
            let part = space.measure_selected(y, &which);
            for k in (0..defs.len()).filter(|&k| which[k]) {
                let (a, b) = (whole.values[k], part.values[k]);
                assert!(
                    (a - b).abs() <= 1e-9 || (a.is_nan() && b.is_nan()),
                    "{} with {}: whole {a}, from the support {b}",
                    defs[k].name,
                    d.name
                );
            }
        }
    }
    // Only volume, mass and BMI need the whole mesh.
    assert!(
        sparse + 3 >= defs.len(),
        "{sparse} of {} sparse",
        defs.len()
    );
}
