//! Unit tests of carrying a rigged reference's landmarks over: the built-in samples' reference
//! (about 1.2k vertices) onto a turned copy of itself and onto an example.

use super::*;
use crate::geom::Mat3;
use crate::samples::{self, SampleOptions, SampleSet};

fn set() -> SampleSet {
    samples::generate(&SampleOptions { count: 1, seed: 1 }, &Job::silent()).unwrap()
}

/// The mean of a contour's points.
fn centre(pts: &[Vec3]) -> Vec3 {
    pts.iter().sum::<Vec3>() / pts.len() as Real
}

/// Onto itself turned a quarter about +Y, scaled and moved, every landmark and contour of the
/// reference comes back where the move took it (the fit is rough: landmarks within 0.09% of
/// the height when written, contour centres within 0.72%, the waist, as the resampled cut
/// and the given ring differ).
#[test]
fn the_references_landmarks_come_back_on_a_moved_copy_of_itself() {
    let set = set();
    let r = &set.reference.model;
    let (s, c) = 90f64.to_radians().sin_cos();
    let turn = Mat3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c);
    let moved = |p: &Vec3| turn * p * 1.3 + Vec3::new(0.5, 0.1, -2.0);
    let mut mesh = r.mesh.clone();
    for p in &mut mesh.positions {
        *p = moved(p);
    }
    let cfg = AutoConfig::from_reference(r).unwrap();
    let d = transfer(r, &mesh, &cfg, &Job::silent()).unwrap();
    assert_eq!(d.method, "transferred");
    let rough = format!("{} (rough fit)", r.name);
    assert_eq!(d.landmarks.extra["automatic"]["convention"], rough.as_str());
    assert!((d.yaw_degrees() - 90.0).abs() < 5.0, "{}", d.yaw_degrees());
    let given = r.landmarks.as_ref().unwrap();
    let h = d.height;
    assert_eq!(
        d.landmarks.landmarks.keys().collect::<Vec<_>>(),
        given.landmarks.keys().collect::<Vec<_>>()
    );
    for name in given.landmarks.keys() {
        let want = moved(&given.point(name, &r.mesh.positions).unwrap());
        let got = d.landmarks.point(name, &[]).unwrap();
        let off = (got - want).norm() / h;
        assert!(off < 0.002, "{name}: {off} of the height");
        let c = d.confidence[name];
        assert!((0.0..=1.0).contains(&c), "{name}: {c}");
    }
    for name in given.contours.keys() {
        let want: Vec<Vec3> = given
            .contour_points(name, &r.mesh.positions)
            .unwrap()
            .iter()
            .map(moved)
            .collect();
        let got = d.landmarks.contour_points(name, &[]).unwrap();
        assert_eq!(got.len(), cfg.contour_points, "{name}");
        let off = (centre(&got) - centre(&want)).norm() / h;
        assert!(off < 0.012, "{name}: centre {off} of the height off");
        // The carried ring lies on the copy's surface.
        let b = crate::bvh::Bvh::new(&mesh.positions, &mesh.triangles).unwrap();
        for p in &got {
            assert!(b.closest(p).distance() < 1e-3 * h, "{name}: {p:?}");
        }
    }
}

/// A carried landmark's confidence is the detected one, at most halved where the two
/// disagree; a landmark the convention does not detect gets one half.
#[test]
fn confidences_are_the_detections_lowered_by_disagreement() {
    let set = set();
    let r = &set.reference.model;
    let mesh = &set.examples[0].model.mesh;
    let mut cfg = AutoConfig::from_reference(r).unwrap();
    cfg.convention.landmarks.remove("nape");
    let detected = super::super::detect(mesh, &cfg).unwrap();
    let d = transfer(r, mesh, &cfg, &Job::silent()).unwrap();
    assert_eq!(d.confidence["nape"], 0.5);
    assert!(d.landmarks.landmarks.contains_key("nape"));
    for (name, c) in &d.confidence {
        let Some(&c0) = detected.confidence.get(name) else {
            continue;
        };
        assert!(
            *c <= c0 + 1e-12 && *c >= 0.5 * c0 - 1e-12,
            "{name}: {c} of {c0}"
        );
    }
    // The carried landmarks land near the example's own (the samples' truth; median 0.7%,
    // worst 1.8% of the height when written).
    let truth = set.examples[0].model.landmarks.as_ref().unwrap();
    let mut off: Vec<Real> = truth
        .landmarks
        .keys()
        .map(|n| {
            let got = d.landmarks.point(n, &[]).unwrap();
            (got - truth.point(n, &mesh.positions).unwrap()).norm() / d.height
        })
        .collect();
    off.sort_by(Real::total_cmp);
    assert!(off[off.len() / 2] < 0.01, "{off:?}");
    assert!(off[off.len() - 1] < 0.025, "{off:?}");
    let flagged: Vec<&String> = d
        .confidence
        .iter()
        .filter(|c| *c.1 < 0.5)
        .map(|c| c.0)
        .collect();
    assert!(flagged.iter().all(|n| d.low.contains(n)), "{:?}", d.low);
}

#[test]
fn a_reference_without_a_rig_or_landmarks_is_refused() {
    let set = set();
    let mesh = &set.examples[0].model.mesh;
    let cfg = AutoConfig::default();
    let mut unrigged = set.reference.model.clone();
    unrigged.rig = None;
    assert!(transfer(&unrigged, mesh, &cfg, &Job::silent()).is_err());
    let mut plain = set.reference.model.clone();
    plain.landmarks = None;
    assert!(transfer(&plain, mesh, &cfg, &Job::silent()).is_err());
}
