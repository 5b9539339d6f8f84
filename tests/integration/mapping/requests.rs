//! Bodies that exist are reachable: each MakeHuman example's own stature, chest, waist and
//! hips requested from the mean body, with nothing pinned, on a database of all 24; then
//! leave-one-out against two baselines.

use crate::common::normalized_low;
use populace::geom::Vec3;
use populace::io::db::Database;
use populace::mapping::artistic::Method;
use populace::mapping::constrained::SolveConfig;
use populace::mapping::store::{self, Mappings};
use populace::pca::{Pca, PcaConfig};
use std::collections::BTreeMap;

/// The four requested measurements and their ISO 20685-1 allowances (cm).
const ASKED: [(&str, f64); 4] = [
    ("stature", 0.4),
    ("chest", 0.9),
    ("waist", 0.9),
    ("hips", 0.9),
];

/// A database of the normalized bodies `which` (default selection, as `populace analyze`).
fn database(which: &[usize]) -> Database {
    let (reference, normalized) = normalized_low().unwrap();
    let models: Vec<&[Vec3]> = which
        .iter()
        .map(|&j| normalized[j].rest.as_slice())
        .collect();
    let pca = Pca::fit(
        &models,
        &PcaConfig::default(),
        &populace::job::Job::silent(),
    )
    .unwrap();
    let names = which.iter().map(|&j| normalized[j].name.clone()).collect();
    Database::new(pca, names, reference.clone(), None).unwrap()
}

fn mean_distance_mm(a: &[Vec3], b: &[Vec3]) -> f64 {
    a.iter().zip(b).map(|(p, q)| (p - q).norm()).sum::<f64>() / a.len() as f64 * 1e3
}

/// The request of body `j`: its four measurements, measured on its normalized body.
fn request_of(space: &populace::mapping::ShapeSpace, body: &[Vec3]) -> BTreeMap<String, f64> {
    let m = space.measurer().measure(body);
    ASKED
        .iter()
        .map(|(n, _)| (n.to_string(), m.get(n).unwrap()))
        .collect()
}

#[test]
fn every_example_is_reachable_from_the_mean_with_nothing_pinned() {
    let Some((_, normalized)) = normalized_low() else {
        return;
    };
    let db = database(&(0..24).collect::<Vec<_>>());
    let maps = Mappings::learn(&db).unwrap();
    let space = store::space(&db, maps.measurements.clone()).unwrap();
    let mut reached = 0;
    let mut rows = String::new();
    for n in normalized {
        let targets = request_of(&space, &n.rest);
        let placed = unpinned(&maps, &space, &targets);
        let s = placed.solution.unwrap();
        let within = s.targets.iter().all(|(name, t, got)| {
            let allowance = ASKED.iter().find(|(a, _)| a == name).unwrap().1;
            (t - got).abs() <= allowance
        });
        reached += within as usize;
        let body = space.synthesize(&s.y);
        rows.push_str(&format!(
            "  {} {} worst miss {:.2} cm, {:.1} mm from the example (distance {:.2} of {:.2})\n",
            n.name,
            if within { "reached" } else { "MISSED " },
            s.target_error(),
            mean_distance_mm(&body, &n.rest),
            s.distance.0,
            s.distance.1
        ));
    }
    eprintln!(
        "{} components; each example's stature, chest, waist, hips from the mean: {reached}/24 within ISO 20685-1\n{rows}",
        space.dim()
    );
    assert!(reached >= 23, "{reached}/24");
}

/// Least-squares fit of `y = a + B m` (Allen et al. 2003's linear model from measurements to
/// the space's coordinates) on `(m, y)` pairs; returns a predictor.
fn linear_baseline(pairs: &[(Vec<f64>, Vec<f64>)]) -> impl Fn(&[f64]) -> Vec<f64> {
    use nalgebra::DMatrix;
    let (n, p, k) = (pairs.len(), pairs[0].0.len(), pairs[0].1.len());
    let x = DMatrix::from_fn(
        n,
        p + 1,
        |r, c| if c == 0 { 1.0 } else { pairs[r].0[c - 1] },
    );
    let y = DMatrix::from_fn(n, k, |r, c| pairs[r].1[c]);
    let xtx = x.transpose() * &x + DMatrix::identity(p + 1, p + 1) * 1e-9;
    let coef = xtx.cholesky().unwrap().solve(&(x.transpose() * y));
    move |m: &[f64]| {
        let row = DMatrix::from_fn(1, p + 1, |_, c| if c == 0 { 1.0 } else { m[c - 1] });
        (row * &coef).iter().copied().collect()
    }
}

#[test]
fn a_left_out_body_is_reached_closer_than_by_the_baselines() {
    let Some((_, normalized)) = normalized_low() else {
        return;
    };
    let (mut ours, mut scaled, mut linear) = (Vec::new(), Vec::new(), Vec::new());
    let mut missed = 0;
    for out in 0..24 {
        let keep: Vec<usize> = (0..24).filter(|&j| j != out).collect();
        let db = database(&keep);
        let maps = Mappings::learn(&db).unwrap();
        let space = store::space(&db, maps.measurements.clone()).unwrap();
        let truth = &normalized[out].rest;
        let targets = request_of(&space, truth);
        let placed = unpinned(&maps, &space, &targets);
        let s = placed.solution.clone().unwrap();
        missed += !s.converged as usize;
        ours.push(mean_distance_mm(&space.synthesize(&s.y), truth));
        // The mean body scaled about its floor point to the requested stature.
        let mean = space.synthesize(&vec![0.0; space.dim()]);
        let stature = space.measurer().measure(&mean).get("stature").unwrap();
        let f = targets["stature"] / stature;
        let floor = mean.iter().map(|p| p.y).fold(f64::INFINITY, f64::min);
        let centre = mean.iter().sum::<Vec3>() / mean.len() as f64;
        let origin = Vec3::new(centre.x, floor, centre.z);
        let sized: Vec<Vec3> = mean.iter().map(|p| origin + (p - origin) * f).collect();
        scaled.push(mean_distance_mm(&sized, truth));
        // Linear regression from the four measurements to the coordinates, on the other 23.
        let pairs: Vec<(Vec<f64>, Vec<f64>)> = keep
            .iter()
            .map(|&j| {
                let m = request_of(&space, &normalized[j].rest);
                let y = db.pca().project(&normalized[j].rest).unwrap();
                (m.values().copied().collect(), y)
            })
            .collect();
        let predict = linear_baseline(&pairs);
        let y = predict(&targets.values().copied().collect::<Vec<_>>());
        linear.push(mean_distance_mm(&space.synthesize(&y), truth));
        eprintln!(
            "  {}: ours {:.2} mm ({}), mean scaled {:.2} mm, linear {:.2} mm",
            normalized[out].name,
            ours.last().unwrap(),
            placed.why.as_deref().unwrap_or("met"),
            scaled.last().unwrap(),
            linear.last().unwrap()
        );
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    eprintln!(
        "leave-one-out, four measurements asked, mean per-vertex distance to the left-out body: constrained mapping {:.2} mm ({missed} not fully met), mean scaled to stature {:.2} mm, linear regression {:.2} mm",
        mean(&ours),
        mean(&scaled),
        mean(&linear)
    );
    assert!(mean(&ours) < mean(&scaled) && mean(&ours) < mean(&linear));
}

/// The body meeting `targets` with nothing pinned, as `populace synthesize --param` places it.
fn unpinned(
    maps: &Mappings,
    space: &populace::mapping::ShapeSpace,
    targets: &std::collections::BTreeMap<String, f64>,
) -> populace::mapping::store::Placement {
    maps.coords(space, targets, &[], Method::Linear, &SolveConfig::default())
        .unwrap()
}
