//! Unit tests of the normalizer's fallback on the built-in samples: their rigged reference
//! (about 1.2k vertices) and one example of another topology.

use super::*;
use crate::geom::{Real, Vec3};
use crate::samples::{self, SampleOptions, SampleSet};
use std::collections::BTreeMap;

fn set() -> SampleSet {
    samples::generate(&SampleOptions { count: 1, seed: 1 }, &Job::silent()).unwrap()
}

/// `model` under another name, without its landmarks.
fn bare(model: &Model, name: &str) -> Model {
    let mut m = model.clone();
    m.name = name.into();
    m.landmarks = None;
    m
}

#[test]
fn an_example_with_landmarks_is_left_alone_and_nothing_is_learned() {
    let set = set();
    let fb = Fallback::new(&set.reference.model);
    assert!(fb.detect(&set.examples[0].model).unwrap().is_none());
    assert!(fb.detect(&set.reference.model).unwrap().is_none());
    assert!(fb.config.get().is_none(), "learned with no need");
}

#[test]
fn an_example_of_the_references_topology_gets_its_landmarks_by_index() {
    let set = set();
    let r = &set.reference.model;
    let mut example = bare(r, "copy");
    for p in &mut example.mesh.positions {
        *p = Vec3::new(-p.x, p.y, -p.z) * 1.1;
    }
    let fb = Fallback::new(r);
    let d = fb.detect(&example).unwrap().expect("no landmarks: carried");
    assert_eq!(d.method, "same topology");
    let given = r.landmarks.as_ref().unwrap();
    assert_eq!(d.landmarks.landmarks, given.landmarks);
    assert_eq!(d.landmarks.contours, given.contours);
    assert!(fb.config.get().is_none(), "learned with no need");
}

/// An example of another topology is detected with the convention learned from the reference:
/// its landmarks are the reference's and land near the example's own (the samples' truth).
#[test]
fn an_example_of_another_topology_is_detected_with_the_references_convention() {
    let set = set();
    let r = &set.reference.model;
    let truth = &set.examples[0].model;
    let example = bare(truth, "example");
    let fb = Fallback::new(r);
    let d = fb
        .detect(&example)
        .unwrap()
        .expect("no landmarks: detected");
    assert_eq!(d.method, "detected");
    let cfg = fb.config().unwrap();
    assert_eq!(cfg.convention.source, r.name);
    let given = r.landmarks.as_ref().unwrap();
    let names = |m: &BTreeMap<String, _>| m.keys().cloned().collect::<Vec<String>>();
    assert_eq!(names(&d.landmarks.landmarks), names(&given.landmarks));
    assert_eq!(
        d.landmarks.extra["automatic"]["convention"],
        r.name.as_str()
    );
    let want = truth.landmarks.as_ref().unwrap();
    let pos = &truth.mesh.positions;
    let mut off: Vec<(Real, &String)> = Vec::new();
    for name in want.landmarks.keys() {
        let got = d.landmarks.point(name, pos).unwrap();
        let w = want.point(name, pos).unwrap();
        off.push(((got - w).norm() / d.height, name));
    }
    off.sort_by(|a, b| a.0.total_cmp(&b.0));
    // Fractions of the height (1.75 m): median within 1.75 cm, every one within 4.4 cm
    // (0.76% and 1.8%, the left ankle, when written).
    let median = off[off.len() / 2].0;
    assert!(median < 0.01, "median {median}: {off:?}");
    assert!(off[off.len() - 1].0 < 0.025, "{off:?}");
}

#[test]
fn a_reference_without_landmarks_fails_naming_the_example_and_the_reference() {
    let set = set();
    let r = bare(&set.reference.model, "plain");
    let fb = Fallback::new(&r);
    let e1 = fb.config().unwrap_err().to_string();
    assert!(e1.contains("plain"), "{e1}");
    assert_eq!(fb.config().unwrap_err().to_string(), e1);
    let example = bare(&set.examples[0].model, "ex_7");
    let e = fb.detect(&example).unwrap_err().to_string();
    assert!(e.contains("ex_7 has no landmarks sidecar"), "{e}");
    assert!(e.contains("plain"), "{e}");
    // With a sidecar the example needs nothing learned and normalizes as given.
    assert!(fb.detect(&set.examples[0].model).unwrap().is_none());
}

/// The report says where the landmarks came from and flags what the detection flagged.
#[test]
fn normalizing_reports_the_landmarks_source() {
    let set = set();
    let r = &set.reference.model;
    let fb = Fallback::new(r);
    let (cfg, job) = (FitConfig::default(), Job::silent());
    let given = &set.examples[0].model;
    let n = fb.normalize(given, &cfg, &job).unwrap();
    assert_eq!(n.report.landmark_source, "sidecar");
    assert!(n.report.low_confidence.is_empty());
    let example = bare(given, "example");
    let d = fb.detect(&example).unwrap().unwrap();
    let n = fb.normalize(&example, &cfg, &job).unwrap();
    assert_eq!(n.report.landmark_source, "automatic");
    assert_eq!(n.report.low_confidence, d.low);
    assert_eq!(n.rest.len(), r.mesh.positions.len());
    let copy = bare(r, "copy");
    let n = fb.normalize(&copy, &cfg, &job).unwrap();
    assert_eq!(n.report.landmark_source, "same topology");
    assert!(n.report.low_confidence.is_empty());
    // The reference onto itself comes back at rest where it was (to 2e-11 m when written).
    let worst = n
        .rest
        .iter()
        .zip(&r.mesh.positions)
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, Real::max);
    assert!(worst < 1e-6, "{worst}");
}
