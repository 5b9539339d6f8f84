//! Conventions learned from several annotated bodies (`Convention::from_models`,
//! `populace landmarks --learn-from`): each MakeHuman example detected with the convention of
//! the other 23 (its own sidecar stays hidden), and the command's errors.

use super::Errors;
use crate::common::{makehuman, populace, root, text};
use populace::io;
use populace::landmarks::auto::{self, AutoConfig, convention::Convention};
use populace::model::Model;
use rayon::prelude::*;
use std::path::Path;

/// Detects each example of `dir` with the convention merged from the other 23 examples'.
fn leave_one_out(mh: &Path, dir: &str) -> Errors {
    let examples: Vec<Model> = (0..24)
        .map(|i| io::load(mh.join(format!("{dir}/body_{i:03}.obj"))).unwrap())
        .collect();
    let learned: Vec<Convention> = examples
        .par_iter()
        .map(|m| Convention::from_model(m).unwrap())
        .collect();
    let found: Vec<_> = (0..24)
        .into_par_iter()
        .map(|i| {
            let others: Vec<Convention> = (0..24)
                .filter(|&j| j != i)
                .map(|j| learned[j].clone())
                .collect();
            let cfg = AutoConfig {
                convention: Convention::merge(&others, "the other 23").unwrap(),
                ..AutoConfig::default()
            };
            auto::detect(&examples[i].mesh, &cfg).unwrap()
        })
        .collect();
    let mut e = Errors::default();
    for (d, ex) in found.iter().zip(&examples) {
        e.add(d, ex.landmarks.as_ref().unwrap(), &ex.mesh.positions);
        let off = e.add_girths(d, ex);
        if !off.is_empty() {
            eprintln!("{dir} {}: girths over 1.5 cm: {}", ex.name, off.join(", "));
        }
    }
    e
}

/// Learned from 23 annotated bodies, the convention places the contours nearer the given ones
/// than the reference's alone does (measured: 99.2% full, 95.5% low within 20 mm and 15°,
/// against 81.8% and 79.5% from the reference; BENCHMARKS.md, `## Automatic landmarks`).
/// Every contour but the low chest: its five points in a shallow V fix a line, not a plane,
/// so it is learned and cut across the trunk (level, as the set's README has it), while the
/// given points' own least-squares plane, which this compares with, stands 67 degrees (median)
/// off that cut (0 of the 24 low chests within the bar; every other low contour 24 of 24).
#[test]
fn a_convention_learned_from_annotated_bodies_places_contours_nearer() {
    let Some(mh) = makehuman() else { return };
    // Girths through the contours (issue 28's bar, 95%): 96.2% full (the chest 19 of 24, its
    // height above the fold a line against the fold's sharpness; 12 with the mean height, the
    // reference's own 16), 97.3% low; asserted as reached, with a little margin.
    for (dir, label, bar, girth_bar) in [
        ("examples", "loo full", 0.98, 0.955),
        ("examples-low", "loo low", 0.95, 0.96),
    ] {
        let e = leave_one_out(&mh, dir);
        let (within, med, contours) = e.report(label);
        let girths = e.girth_report(label);
        assert!(girths >= girth_bar, "{label}: {girths}");
        assert!(within >= 0.95, "{label}: {within}");
        assert!(med < 8.0, "{label}: {med}");
        assert!(contours >= bar, "{label}: {contours}");
    }
}

#[test]
fn learning_from_annotated_models_by_command() {
    let Some(mh) = makehuman() else { return };
    let dir = tempfile::tempdir().unwrap();
    let low = mh.join("examples-low");
    let annotated: Vec<String> = (1..4)
        .map(|i| low.join(format!("body_{i:03}.obj")).display().to_string())
        .collect();
    // Of the other topology: one of the annotated bodies' own would get the first one's
    // landmarks by vertex index (`same_topology.rs`).
    let example = mh.join("examples/body_000.obj").display().to_string();
    let mut args = vec!["landmarks", &example, "--out", "b0.json", "--json"];
    args.push("--learn-from");
    args.extend(annotated.iter().map(String::as_str));
    let o = populace(dir.path(), &args);
    let (stdout, stderr) = text(&o);
    assert!(o.status.success(), "{stdout}\n{stderr}");
    let rep: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(rep["landmarks"], 22);
    let written: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("b0.json")).unwrap())
            .unwrap();
    assert_eq!(
        written["automatic"]["convention"],
        "3 bodies: body_001, body_002, body_003"
    );

    // A model without a sidecar cannot teach a convention: exit 2, named, nothing written.
    std::fs::copy(low.join("body_004.obj"), dir.path().join("bare.obj")).unwrap();
    let o = populace(
        dir.path(),
        &[
            "landmarks",
            &example,
            "--learn-from",
            &annotated[0],
            "bare.obj",
            "--out",
            "b1.json",
        ],
    );
    let (stdout, stderr) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{stdout}\n{stderr}");
    assert!(
        stderr.contains("bare.obj") && stderr.contains("has no landmarks"),
        "{stderr}"
    );
    assert!(!dir.path().join("b1.json").exists());
}

/// A merged cut goes to the mean of its placements along the axis: its offset past its
/// anchor, fractions of the way between two features, or both; a placement whose features the
/// body lacks is left out.
#[test]
fn a_cut_goes_to_the_mean_of_its_placements() {
    use populace::landmarks::auto::body::{Body, Feature, Part};
    use populace::landmarks::auto::convention::{Along, Between};
    let reference = io::load(root().join("samples/reference.glb")).unwrap();
    let body = Body::analyze(&reference.mesh).unwrap();
    let mut cut = Convention::from_model(&reference).unwrap().contours["l_calf"].clone();
    let axis = body.axis(Part::LeftLeg);
    let (ankle, knee) = (
        axis.feature(Feature::Ankle).unwrap(),
        axis.feature(Feature::Knee).unwrap(),
    );
    let h = body.surface.height();
    let past = axis.feature(cut.anchor).unwrap() + cut.offset * h;
    assert!(
        cut.along.is_empty(),
        "a single body's cut is placed by its offset"
    );
    assert_eq!(body.cut_at(&cut), past);
    let quarter = Along::Between(Between {
        from: Feature::Ankle,
        to: Feature::Knee,
        at: 0.25,
    });
    cut.along = vec![quarter];
    let at_quarter = ankle + 0.25 * (knee - ankle);
    assert!((body.cut_at(&cut) - at_quarter).abs() < 1e-12);
    cut.along = vec![quarter, Along::Offset];
    assert!((body.cut_at(&cut) - (at_quarter + past) / 2.0).abs() < 1e-12);
    // The leg has no neck: that placement is left out.
    let neck = Along::Between(Between {
        from: Feature::Neck,
        to: Feature::Knee,
        at: 0.5,
    });
    cut.along = vec![neck, Along::Offset];
    assert_eq!(body.cut_at(&cut), past);
    // The ring is cut there.
    cut.along = vec![quarter];
    let (ring, _) = body.cut(&cut, 24).unwrap();
    let centre = ring.iter().sum::<populace::geom::Vec3>() / ring.len() as populace::geom::Real;
    let (s, _) = body.nearest_on(Part::LeftLeg, &centre);
    assert!((s - at_quarter).abs() < 0.03 * h, "{s} vs {at_quarter}");
}

/// The build a merge learns trends from does not depend on where the body stands or which way
/// it faces, and only its stature depends on its scale: the same measurements come out of the
/// turned, scaled and moved body, and every one of them is there (each feature's place, the
/// torso's depth and shape at ten levels, the stature).
#[test]
fn a_body_measures_the_same_turned_scaled_and_moved() {
    use populace::geom::{Mat3, Real, Vec3};
    use populace::landmarks::auto::body::Body;
    use populace::landmarks::auto::convention::Measure;
    let ex = io::load(root().join("samples/example_004.obj")).unwrap();
    let body = Body::analyze(&ex.mesh).unwrap();
    let base = body.build();
    let places: usize = populace::landmarks::auto::convention::PARTS
        .iter()
        .map(|&p| body.axis(p).features.len())
        .sum();
    assert_eq!(base.len(), places + 21, "{base:?}");
    for (deg, scale) in [(90.0, 1.0), (-135.0, 0.01), (170.0, 25.0)] {
        let a: Real = deg * std::f64::consts::PI / 180.0;
        let rot = Mat3::new(a.cos(), 0.0, a.sin(), 0.0, 1.0, 0.0, -a.sin(), 0.0, a.cos());
        let mut m = ex.mesh.clone();
        m.positions = m
            .positions
            .iter()
            .map(|p| rot * p * scale + Vec3::new(3.0, -1.0, 2.0))
            .collect();
        let moved = Body::analyze(&m).unwrap().build();
        assert_eq!(moved.len(), base.len());
        for (p, q) in base.iter().zip(&moved) {
            assert_eq!(p.of, q.of);
            let (want, tol) = match p.of {
                Measure::Stature => (p.value * scale, 1e-3 * p.value * scale),
                _ => (p.value, 2e-3),
            };
            assert!(
                (want - q.value).abs() < tol,
                "{deg} x{scale}: {p:?} vs {q:?}"
            );
        }
    }
}
