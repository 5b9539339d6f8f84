//! The normalizer on the MakeHuman set.

use crate::common::makehuman;
use populace::fit::{self, FitConfig};
use populace::io;
use populace::job::Job;

#[test]
fn skeleton_fit_reaches_the_landmarks() {
    let Some(mh) = makehuman() else { return };
    let reference = io::load(mh.join("reference-low.glb")).unwrap();
    for i in [0, 5, 11, 17, 23] {
        let ex = io::load(mh.join(format!("examples/body_{i:03}.obj"))).unwrap();
        let t = std::time::Instant::now();
        let f = fit::fit_pose(&reference, &ex, &FitConfig::default(), &Job::silent()).unwrap();
        eprintln!(
            "body_{i:03}: errors {:?} in {:?}, yaw {:.1}",
            f.errors
                .iter()
                .map(|e| (e * 1000.0).round())
                .collect::<Vec<_>>(),
            t.elapsed(),
            f.similarity.yaw_degrees()
        );
        assert!(*f.errors.last().unwrap() < 0.03);
    }
}

#[test]
fn skeleton_only_correspondence() {
    let Some(mh) = makehuman() else { return };
    let reference = io::load(mh.join("reference-low.glb")).unwrap();
    let rig = reference.rig.as_ref().unwrap();
    let mut all = Vec::new();
    for i in 0..24 {
        let name = format!("body_{i:03}");
        let ex = io::load(mh.join(format!("examples/{name}.obj"))).unwrap();
        let f = fit::fit_pose(&reference, &ex, &FitConfig::default(), &Job::silent()).unwrap();
        let mut rest = fit::unpose::unpose(rig, &f.posed, &f.pose);
        let lm = reference.landmarks.as_ref().unwrap();
        let feet: Vec<u32> = ["l_heel", "r_heel", "l_toe", "r_toe"]
            .iter()
            .filter_map(|n| match lm.landmarks.get(*n) {
                Some(populace::landmarks::Anchor::Vertex(v)) => Some(*v),
                _ => None,
            })
            .collect();
        let g = fit::unpose::ground_height(&reference.mesh.positions, &feet);
        fit::unpose::stand_on(&mut rest, &feet, g);
        let truth = crate::common::obj_vertices(&mh.join(format!("truth/{name}.rest-low.obj")));
        let d: Vec<f64> = rest
            .iter()
            .zip(&truth)
            .map(|(a, t)| {
                ((a.x - t[0]).powi(2) + (a.y - t[1]).powi(2) + (a.z - t[2]).powi(2)).sqrt()
            })
            .collect();
        let mean = d.iter().sum::<f64>() / d.len() as f64;
        let off: Vec<f64> = (0..3)
            .map(|k| {
                rest.iter()
                    .zip(&truth)
                    .map(|(a, t)| a[k] - t[k])
                    .sum::<f64>()
                    / truth.len() as f64
            })
            .collect();
        let ymin_t = truth.iter().map(|t| t[1]).fold(f64::INFINITY, f64::min);
        let ymax_t = truth.iter().map(|t| t[1]).fold(f64::NEG_INFINITY, f64::max);
        let ymin = rest.iter().map(|t| t[1]).fold(f64::INFINITY, f64::min);
        let ymax = rest.iter().map(|t| t[1]).fold(f64::NEG_INFINITY, f64::max);
        eprintln!(
            "{name}: skeleton-only correspondence mean {:.1} mm, max {:.1} mm, offset {:?} mm, y truth {ymin_t:.3}..{ymax_t:.3} ours {ymin:.3}..{ymax:.3}",
            mean * 1e3,
            d.iter().fold(0.0f64, |a, &b| a.max(b)) * 1e3,
            off.iter().map(|x| (x * 1e3).round()).collect::<Vec<_>>()
        );
        all.push(mean);
    }
    eprintln!(
        "mean over bodies {:.1} mm",
        all.iter().sum::<f64>() / all.len() as f64 * 1e3
    );
}
