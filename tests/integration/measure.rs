//! Measurements on the MakeHuman truth bodies and from the command line.

use crate::common::{makehuman, populace, text};
use populace::io;
use populace::measure::{self, Measurer};

#[test]
fn stature_of_truth_bodies_matches_the_manifest() {
    let Some(mh) = makehuman() else { return };
    let man: serde_json::Value =
        serde_json::from_slice(&std::fs::read(mh.join("manifest.json")).unwrap()).unwrap();
    for (reference, suffix) in [("reference-low.glb", "rest-low"), ("reference.glb", "rest")] {
        let r = io::load(mh.join(reference)).unwrap();
        let m = Measurer::new(&r.mesh, r.landmarks.as_ref().unwrap(), measure::standard()).unwrap();
        let mut worst: f64 = 0.0;
        for b in man["bodies"].as_array().unwrap() {
            let name = b["name"].as_str().unwrap();
            let body = io::load(mh.join(format!("truth/{name}.{suffix}.obj"))).unwrap();
            let got = m.measure(&body.mesh.positions);
            let want = b["measurements"]["stature_m"].as_f64().unwrap() * 100.0;
            let d = (got.get("stature").unwrap() - want).abs();
            worst = worst.max(d);
            assert!(
                d < 0.5,
                "{name} ({suffix}): stature {} cm vs manifest {want} cm",
                got.get("stature").unwrap()
            );
            // Sane human figures.
            let waist = got.get("waist").unwrap();
            assert!((50.0..160.0).contains(&waist), "{name}: waist {waist}");
            let bmi = got.get("bmi").unwrap();
            assert!((10.0..60.0).contains(&bmi), "{name}: bmi {bmi}");
        }
        eprintln!("{reference}: worst stature error {worst:.3} cm");
    }
}

#[test]
fn fixed_topology_measurer_agrees_with_the_general_one() {
    let Some(mh) = makehuman() else { return };
    let r = io::load(mh.join("reference-low.glb")).unwrap();
    let defs = measure::standard();
    let fast = Measurer::new(&r.mesh, r.landmarks.as_ref().unwrap(), defs.clone())
        .unwrap()
        .measure(&r.mesh.positions);
    let slow = measure::measure_model(&r, &defs).unwrap();
    for (d, (a, b)) in defs.iter().zip(fast.values.iter().zip(&slow.values)) {
        assert!(
            (a - b).abs() < 1e-6 * a.abs().max(1.0),
            "{}: {a} vs {b}",
            d.name
        );
    }
}

#[test]
fn cli_measure_prints_units_and_json() {
    let Some(mh) = makehuman() else { return };
    let dir = tempfile::tempdir().unwrap();
    let ex = mh.join("examples/body_003.obj");
    let o = populace(dir.path(), &["measure", ex.to_str().unwrap()]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(
        out.contains("stature") && out.contains(" cm") && out.contains(" kg"),
        "{out}"
    );
    let o = populace(dir.path(), &["measure", ex.to_str().unwrap(), "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(v["stature"]["value"].as_f64().unwrap() > 100.0);
    assert_eq!(v["waist"]["unit"], "cm");
}
