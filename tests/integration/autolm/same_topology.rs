//! Examples that have the reference's topology (the MakeHuman bodies: each folder shares
//! its reference's vertices and faces) get the reference's landmarks and contours by vertex
//! index: exactly the given ones, which is what their sidecars hold.

use crate::common::{makehuman, populace, text};
use populace::fit::FitConfig;
use populace::io;
use populace::job::Job;
use populace::landmarks::auto::{self, Fallback};
use populace::landmarks::{CONTOUR_NAMES, LANDMARK_NAMES, Plane};
use rayon::prelude::*;

#[test]
fn makehuman_examples_get_the_references_landmarks_by_index() {
    let Some(mh) = makehuman() else { return };
    for (reference, dir, other) in [
        ("reference.glb", "examples", "examples-low"),
        ("reference-low.glb", "examples-low", "examples"),
    ] {
        let r = io::load(mh.join(reference)).unwrap();
        (0..24).into_par_iter().for_each(|i| {
            let ex = io::load(mh.join(format!("{dir}/body_{i:03}.obj"))).unwrap();
            let d = auto::by_index(&r, &ex.mesh).expect("same topology");
            assert_eq!(d.method, "same topology");
            let (given, p) = (ex.landmarks.as_ref().unwrap(), &ex.mesh.positions);
            for name in LANDMARK_NAMES {
                let e = d.landmarks.point(name, p).unwrap() - given.point(name, p).unwrap();
                assert!(e.norm() < 1e-5, "{dir} {i} {name}: {e:?}");
            }
            for name in CONTOUR_NAMES {
                let ours = Plane::fit(&d.landmarks.contour_points(name, p).unwrap()).unwrap();
                let theirs = Plane::fit(&given.contour_points(name, p).unwrap()).unwrap();
                assert!(
                    (ours.point - theirs.point).norm() < 1e-5,
                    "{dir} {i} {name}"
                );
                assert!(ours.normal.dot(&theirs.normal).abs() > 1.0 - 1e-6);
            }
            // The same body in the other topology is not matched.
            let low = io::load(mh.join(format!("{other}/body_{i:03}.obj"))).unwrap();
            assert!(auto::by_index(&r, &low.mesh).is_none(), "{other} {i}");
        });
    }
}

#[test]
fn the_command_and_the_normalizer_carry_landmarks_by_index() {
    let Some(mh) = makehuman() else { return };
    let dir = tempfile::tempdir().unwrap();
    // The example without its sidecar.
    let ex = dir.path().join("b.obj");
    std::fs::copy(mh.join("examples-low/body_005.obj"), &ex).unwrap();
    let reference = mh.join("reference-low.glb");
    let (ex_s, ref_s) = (ex.to_str().unwrap(), reference.to_str().unwrap());
    let base = [
        "landmarks",
        ex_s,
        "--reference",
        ref_s,
        "--out",
        "b.landmarks.json",
    ];
    let o = populace(dir.path(), &base);
    let (stdout, stderr) = text(&o);
    assert!(o.status.success(), "{stdout}\n{stderr}");
    assert!(stdout.contains("(same topology)"), "{stdout}");
    assert!(stdout.contains("--by-shape"), "{stdout}");
    let m = io::load(&ex).unwrap();
    let lm = m.landmarks.as_ref().unwrap();
    assert!(lm.missing_standard().is_empty());
    assert_eq!(lm.extra["automatic"]["method"], "same topology");
    let given = io::load(mh.join("examples-low/body_005.obj")).unwrap();
    let truth = given.landmarks.as_ref().unwrap();
    let e = lm.point("l_knee", &m.mesh.positions).unwrap()
        - truth.point("l_knee", &given.mesh.positions).unwrap();
    assert!(e.norm() < 1e-5, "{e:?}");
    // An annotated body of the same mesh does the same without a reference: its sidecar's
    // points sit on its vertices, so they land on the same vertices of the example.
    let other = mh.join("examples-low/body_006.obj");
    let o = populace(
        dir.path(),
        &[
            "landmarks",
            ex_s,
            "--learn-from",
            other.to_str().unwrap(),
            "--out",
            "c.json",
        ],
    );
    let (stdout, stderr) = text(&o);
    assert!(o.status.success(), "{stdout}\n{stderr}");
    assert!(stdout.contains("topology of body_006"), "{stdout}");
    let c = io::sidecar::read(&dir.path().join("c.json")).unwrap();
    let e = c.point("l_knee", &m.mesh.positions).unwrap()
        - truth.point("l_knee", &given.mesh.positions).unwrap();
    assert!(e.norm() < 1e-5, "{e:?}");
    // --by-shape detects from the shape instead.
    let mut args = base.to_vec();
    args.extend(["--by-shape", "--json"]);
    let o = populace(dir.path(), &args);
    let (stdout, stderr) = text(&o);
    assert!(o.status.success(), "{stdout}\n{stderr}");
    let rep: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(rep["method"], "detected");
    // The normalizer, for an example without a sidecar.
    let r = io::load(&reference).unwrap();
    let mut bare = given.clone();
    bare.landmarks = None;
    let fb = Fallback::new(&r);
    let n = fb
        .normalize(&bare, &FitConfig::default(), &Job::silent())
        .unwrap();
    assert_eq!(n.report.landmark_source, "same topology");
    assert!(n.report.low_confidence.is_empty());
    assert!(n.report.to_string().contains("(same topology)"));
}
