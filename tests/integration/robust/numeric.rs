//! Numeric edge cases: PCA of identical models, of one model, of a model with NaN and of
//! models that differ by rounding only; the GA with a population of 1; a mapping request far
//! outside the examples' range.

use crate::common::root;
use populace::geom::Vec3;
use populace::io::db::Database;
use populace::job::Job;
use populace::mapping::artistic::Method;
use populace::mapping::constrained::SolveConfig;
use populace::mapping::ga::{self, GaConfig};
use populace::mapping::store::{self, Mappings};
use populace::model::Model;
use populace::pca::{Pca, PcaConfig};
use std::collections::BTreeMap;

fn reference() -> Model {
    populace::io::load(root().join("samples/reference.glb")).unwrap()
}

/// The reference's walk at three times: three models of one topology that differ in shape.
fn walk(reference: &Model) -> Vec<Vec<Vec3>> {
    [0.0, 0.3, 0.6]
        .iter()
        .map(|&t| reference.animated_mesh("walk", t).unwrap().positions)
        .collect()
}

fn pca_error(models: &[Vec<Vec3>]) -> String {
    let refs: Vec<&[Vec3]> = models.iter().map(Vec::as_slice).collect();
    let e = Pca::fit(&refs, &PcaConfig::default(), &Job::silent()).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("what to do:"), "{msg}");
    msg
}

#[test]
fn pca_refuses_identical_single_and_nan_inputs_by_name() {
    let r = reference();
    let p = r.mesh.positions.clone();
    let msg = pca_error(&[p.clone(), p.clone(), p.clone()]);
    assert!(
        msg.contains("the examples are identical: there is no variance to analyze"),
        "{msg}"
    );
    let msg = pca_error(std::slice::from_ref(&p));
    assert!(msg.contains("1 model(s); a PCA needs at least 2"), "{msg}");
    let mut nan = walk(&r);
    nan[2][17].y = f64::NAN;
    let msg = pca_error(&nan);
    assert!(
        msg.contains("PCA input model 2: vertex 17 has a non-finite coordinate"),
        "{msg}"
    );

    // Models equal up to rounding: either refused as without variance or analyzed with finite,
    // non-negative eigenvalues; never NaN components.
    let mut close = [p.clone(), p.clone(), p];
    close[1][5].x += 1e-13;
    let refs: Vec<&[Vec3]> = close.iter().map(Vec::as_slice).collect();
    match Pca::fit(&refs, &PcaConfig::default(), &Job::silent()) {
        Ok(m) => {
            assert!(m.eigenvalues().iter().all(|e| e.is_finite() && *e >= 0.0));
            assert!(m.components().iter().all(|c| c.is_finite()));
        }
        Err(e) => assert!(e.to_string().contains("what to do:"), "{e}"),
    }
}

fn database() -> Database {
    let r = reference();
    let models = walk(&r);
    let refs: Vec<&[Vec3]> = models.iter().map(Vec::as_slice).collect();
    let pca = Pca::fit(&refs, &PcaConfig::default(), &Job::silent()).unwrap();
    let names = (0..models.len()).map(|i| format!("walk_{i}")).collect();
    Database::new(pca, names, r, None).unwrap()
}

#[test]
fn ga_with_a_population_of_one_runs_or_names_the_cause() {
    let db = database();
    let maps = Mappings::learn(&db).unwrap();
    let space = store::space(&db, maps.measurements.clone()).unwrap();
    let y = store::example_coords(&db)[0].clone();
    let cfg = GaConfig {
        population: 1,
        iterations: 5,
        ..Default::default()
    };
    let got = ga::run(&space, &y, "stature", &cfg, &Job::silent()).unwrap();
    assert_eq!(got.best_fitness.len(), 5);
    assert!(got.best_fitness.iter().all(|f| f.is_finite()));
    assert!(
        got.best_fitness.windows(2).all(|w| w[1] <= w[0]),
        "{:?}",
        got.best_fitness
    );
    let e = ga::run(
        &space,
        &y,
        "stature",
        &GaConfig {
            population: 0,
            ..cfg
        },
        &Job::silent(),
    )
    .unwrap_err();
    assert!(e.to_string().contains("population of 0"), "{e}");
}

#[test]
fn a_mapping_request_outside_the_range_is_clamped_and_reported() {
    let db = database();
    let maps = Mappings::learn(&db).unwrap();
    let space = store::space(&db, maps.measurements.clone()).unwrap();
    let cfg = SolveConfig::default();
    let params = BTreeMap::from([("stature".to_string(), 1000.0)]);
    let placed = maps
        .coords(&space, &params, &[], Method::Linear, &cfg)
        .unwrap();
    let s = placed.solution.as_ref().unwrap();
    assert!(!s.converged, "a 10 m body cannot be reached");
    assert!(s.at_bound, "not reported at the bound");
    let why = placed.why.as_deref().unwrap_or_default();
    assert!(
        why.contains("stature") && why.contains("plausibility bound") && why.contains("--bound"),
        "{why}"
    );
    let inside = |y: &[f64]| {
        let d = y
            .iter()
            .zip(space.sigma())
            .map(|(a, s)| (a / s).powi(2))
            .sum::<f64>()
            .sqrt();
        y.iter().all(|v| v.is_finite())
            && d <= populace::mapping::constrained::mahalanobis_radius(cfg.bound, space.dim())
                * (1.0 + 1e-9)
    };
    assert!(inside(&placed.y), "{:?}", placed.y);
    let (_, target, reached) = &s.targets[0];
    assert_eq!(*target, 1000.0);
    assert!(*reached < 400.0, "reached {reached} cm");
    // A negative stature: not reached, reported, and the body stays inside the bound.
    let params = BTreeMap::from([("stature".to_string(), -50.0)]);
    let placed = maps
        .coords(&space, &params, &[], Method::Linear, &cfg)
        .unwrap();
    let s = placed.solution.as_ref().unwrap();
    assert!(!s.converged, "{:?}", s.targets);
    assert!(s.targets[0].2 > 0.0, "{:?}", s.targets);
    assert!(inside(&placed.y));
}
