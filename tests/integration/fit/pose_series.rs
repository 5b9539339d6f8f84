//! Pose removal: one body in six poses normalizes to one body. The pose-removal issue's bars:
//! the six results at most 2.5 mm (mean) around their mean, and each posed one at most 4 mm
//! mean and 12 mm p95 from the unposed one's; both ways between the two topologies.

use crate::common::makehuman;
use populace::geom::Vec3;
use populace::job::Job;
use rayon::prelude::*;
use std::path::Path;

/// Per-vertex distances (mm) of each body's six normalized poses from their mean, and of
/// each posed one (p1-p5) from the unposed p0.
fn series(reference: &Path, dir: &Path, bodies: &[usize]) -> (Vec<f64>, Vec<f64>) {
    let reference = populace::io::load(reference).unwrap();
    let (mut spread, mut vs0) = (Vec::new(), Vec::new());
    for b in bodies {
        let rests: Vec<Vec<Vec3>> = (0..6)
            .into_par_iter()
            .map(|k| {
                let ex = populace::io::load(dir.join(format!("body_{b:03}.p{k}.obj"))).unwrap();
                populace::fit::normalize(&reference, &ex, &Default::default(), &Job::silent())
                    .unwrap()
                    .rest
            })
            .collect();
        let n = rests[0].len();
        let mean: Vec<Vec3> = (0..n)
            .map(|v| rests.iter().map(|r| r[v]).sum::<Vec3>() / 6.0)
            .collect();
        for r in &rests {
            spread.extend(r.iter().zip(&mean).map(|(p, q)| (p - q).norm() * 1e3));
        }
        for r in &rests[1..] {
            vs0.extend(r.iter().zip(&rests[0]).map(|(p, q)| (p - q).norm() * 1e3));
        }
    }
    (spread, vs0)
}

fn mean_p95(mut d: Vec<f64>) -> (f64, f64) {
    d.sort_by(f64::total_cmp);
    let m = d.iter().sum::<f64>() / d.len() as f64;
    (m, d[(d.len() as f64 * 0.95) as usize])
}

fn check(what: &str, (spread, vs0): (Vec<f64>, Vec<f64>)) {
    let ((s, sp), (v, vp)) = (mean_p95(spread), mean_p95(vs0));
    eprintln!("{what}: spread {s:.2} (p95 {sp:.1}) mm, posed vs p0 {v:.2} (p95 {vp:.1}) mm");
    assert!(s <= 2.5, "{what}: spread {s:.2} mm");
    assert!(
        v <= 4.0 && vp <= 12.0,
        "{what}: posed vs p0 {v:.2} / {vp:.1} mm"
    );
}

/// The low reference onto the four bodies of `pose-series/` (1.31 mm apart, 2.06 from p0,
/// on 2026-12-22), and the full reference onto the first of `pose-series-low/` (the four:
/// 2.31 and 3.36; one body here, its 13k fits being 20 times slower).
#[test]
fn one_body_in_six_poses_normalizes_to_one_body_both_ways() {
    let Some(mh) = makehuman() else { return };
    check(
        "reference-low.glb onto pose-series/",
        series(
            &mh.join("reference-low.glb"),
            &mh.join("pose-series"),
            &[0, 1, 2, 3],
        ),
    );
    check(
        "reference.glb onto pose-series-low/ body_000",
        series(&mh.join("reference.glb"), &mh.join("pose-series-low"), &[0]),
    );
}
