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

/// ISO 8559's minimum ankle girth and the neck girth across the neck's axis, as the
/// regenerated MakeHuman contours cut them, by `populace measure` on the truth bodies with the
/// reference's sidecar beside them (the values are the perimeters of the convex hulls of the
/// dense meshes' exact sections by the contours' own least-squares planes, computed outside
/// populace).
#[test]
fn cli_measure_gives_the_iso_ankle_and_neck_girths() {
    let Some(mh) = makehuman() else { return };
    let dir = tempfile::tempdir().unwrap();
    for (name, ankle, neck) in [
        ("body_000", 23.4, 35.1),
        ("body_007", 18.4, 29.1),
        ("body_015", 17.8, 29.6),
    ] {
        let obj = dir.path().join(format!("{name}.obj"));
        std::fs::copy(mh.join(format!("truth/{name}.rest.obj")), &obj).unwrap();
        std::fs::copy(
            mh.join("reference.landmarks.json"),
            dir.path().join(format!("{name}.landmarks.json")),
        )
        .unwrap();
        let o = populace(dir.path(), &["measure", "--json", obj.to_str().unwrap()]);
        let (out, err) = text(&o);
        assert!(o.status.success(), "{err}");
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        let got = |g: &str| v[g]["value"].as_f64().unwrap();
        assert!(
            (got("ankle") - ankle).abs() <= 1.0,
            "{name} ankle {}",
            got("ankle")
        );
        assert!(
            (got("neck") - neck).abs() <= 1.0,
            "{name} neck {}",
            got("neck")
        );
    }
}

/// The girths of the 11 standard contours of every body of `set`, measured on its dense and
/// its low-poly truth mesh through each reference's contours: (girth, dense cm, low cm).
fn girths_both_ways(mh: &std::path::Path, set: &std::path::Path) -> Vec<(String, f64, f64)> {
    use populace::io::sidecar;
    const GIRTHS: [&str; 11] = [
        "neck",
        "chest",
        "waist",
        "hips",
        "upper_arm",
        "forearm",
        "wrist",
        "thigh",
        "knee",
        "calf",
        "ankle",
    ];
    let man: serde_json::Value =
        serde_json::from_slice(&std::fs::read(set.join("manifest.json")).unwrap()).unwrap();
    let dense_lm = sidecar::read(&mh.join("reference.landmarks.json")).unwrap();
    let low_lm = sidecar::read(&mh.join("reference-low.landmarks.json")).unwrap();
    let defs: Vec<_> = measure::standard()
        .into_iter()
        .filter(|d| GIRTHS.contains(&d.name.as_str()))
        .collect();
    let mut out = Vec::new();
    for b in man["bodies"].as_array().unwrap() {
        let name = b["name"].as_str().unwrap();
        let at = |suffix: &str, lm: &populace::landmarks::Landmarks| {
            let mut m = io::load(set.join(format!("truth/{name}.{suffix}.obj"))).unwrap();
            m.landmarks = Some(lm.clone());
            measure::measure_model(&m, &defs).unwrap()
        };
        let (dense, low) = (at("rest", &dense_lm), at("rest-low", &low_lm));
        for (d, (a, b)) in defs.iter().zip(dense.values.iter().zip(&low.values)) {
            out.push((d.name.clone(), *a, *b));
        }
    }
    out
}

/// The share of `(girth, dense, low)` within 1.5 cm, after printing the per-girth table.
fn agreement(label: &str, rows: &[(String, f64, f64)]) -> f64 {
    let mut names: Vec<&str> = rows.iter().map(|r| r.0.as_str()).collect();
    names.dedup();
    names.sort_unstable();
    names.dedup();
    eprintln!("{label}: low-poly minus dense girth, cm");
    for n in names {
        let d: Vec<f64> = rows
            .iter()
            .filter(|r| r.0 == n)
            .map(|r| r.2 - r.1)
            .collect();
        let within = d.iter().filter(|x| x.abs() <= 1.5).count();
        eprintln!(
            "  {n:<10} mean {:+.2}  worst {:.2}  within 1.5 cm {within}/{}",
            d.iter().sum::<f64>() / d.len() as f64,
            d.iter().fold(0.0f64, |a, x| a.max(x.abs())),
            d.len()
        );
    }
    let ok = rows.iter().filter(|r| (r.2 - r.1).abs() <= 1.5).count();
    let share = ok as f64 / rows.len() as f64;
    eprintln!("  all: {ok}/{} = {:.1}%", rows.len(), share * 100.0);
    share
}

/// A body measured through `reference-low`'s contours (5-6 vertices on one side of each limb)
/// gives the girths it has through `reference`'s full rings: the tape's plane is found on the
/// surface, not fitted to the ring's few vertices, and the tape goes around the smooth surface
/// through the coarse mesh. The rules were chosen looking at the 24 bodies of `makehuman`, and
/// are held to the same bar on the 12 of `makehuman-wide` (children to old, at rest), which
/// were used once: they showed the neck's tape cutting into the shoulders (52 cm) when its
/// axis was taken from sections either side, which made it the shortest tape instead.
#[test]
fn girths_agree_between_the_dense_and_the_low_poly_topology() {
    let Some(mh) = makehuman() else { return };
    let share = agreement("makehuman", &girths_both_ways(&mh, &mh));
    assert!(share >= 0.95, "{share}");
    if let Some(wide) = crate::common::makehuman_wide() {
        let share = agreement("makehuman-wide", &girths_both_ways(&mh, &wide));
        assert!(share >= 0.95, "{share}");
    }
}
