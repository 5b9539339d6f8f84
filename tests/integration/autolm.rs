//! Automatic landmarks (issue 12) on the MakeHuman set with its sidecars hidden from the
//! detector, on the built-in samples, under turns and scales, through the normalizer, and as
//! the `populace landmarks` command.

use crate::common::{makehuman, makehuman_wide, obj_vertices, populace, root, text};
use populace::fit::{self, FitConfig};
use populace::geom::{Mat3, Real, Vec3};
use populace::io;
use populace::job::Job;
use populace::landmarks::auto::{self, AutoConfig, Detection, convention::Convention};
use populace::landmarks::{CONTOUR_NAMES, LANDMARK_NAMES, Landmarks, Plane};
use populace::model::Model;
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::path::Path;

mod learn;
mod same_topology;
mod wide;

/// Per-name errors over a set of bodies.
#[derive(Default)]
struct Errors {
    /// Landmark distances (mm).
    landmarks: BTreeMap<String, Vec<Real>>,
    /// Contour plane offsets (mm) and angles (degrees).
    contours: BTreeMap<String, Vec<(Real, Real)>>,
    /// Girths (`populace measure`'s standard set) through the detected contours minus
    /// through the given ones (cm).
    girths: BTreeMap<String, Vec<Real>>,
}

fn median(v: &[Real]) -> Real {
    let mut s = v.to_vec();
    s.sort_by(Real::total_cmp);
    s[s.len() / 2]
}

impl Errors {
    /// Compares a detection with the given landmarks on `positions`.
    fn add(&mut self, d: &Detection, given: &Landmarks, positions: &[Vec3]) {
        for name in LANDMARK_NAMES {
            let found = d
                .landmarks
                .point(name, &[])
                .expect("every landmark is placed");
            let truth = given.point(name, positions).unwrap();
            self.landmarks
                .entry(name.into())
                .or_default()
                .push((found - truth).norm() * 1e3);
        }
        for name in CONTOUR_NAMES {
            let pts = d
                .landmarks
                .contour_points(name, &[])
                .expect("every contour is cut");
            assert!(
                (12..=40).contains(&pts.len()),
                "{name}: {} points",
                pts.len()
            );
            let ours = Plane::fit(&pts).unwrap();
            let theirs = Plane::fit(&given.contour_points(name, positions).unwrap()).unwrap();
            let offset = (theirs.point - ours.point).dot(&ours.normal).abs() * 1e3;
            let angle = ours
                .normal
                .dot(&theirs.normal)
                .abs()
                .min(1.0)
                .acos()
                .to_degrees();
            self.contours
                .entry(name.into())
                .or_default()
                .push((offset, angle));
        }
    }

    /// Adds `other`'s errors to these.
    fn merge(&mut self, other: Errors) {
        for (k, v) in other.landmarks {
            self.landmarks.entry(k).or_default().extend(v);
        }
        for (k, v) in other.contours {
            self.contours.entry(k).or_default().extend(v);
        }
        for (k, v) in other.girths {
            self.girths.entry(k).or_default().extend(v);
        }
    }

    /// A body the detector refused: every landmark counts as a miss (an infinite distance).
    fn refused(&mut self) {
        for name in LANDMARK_NAMES {
            self.landmarks
                .entry(name.into())
                .or_default()
                .push(Real::INFINITY);
        }
    }

    /// Compares the girths `populace measure` takes through the detected contours with those
    /// through the given ones on `ex` (which carries the given landmarks); returns those off
    /// by more than 1.5 cm, as `name +-cm`.
    fn add_girths(&mut self, d: &Detection, ex: &Model) -> Vec<String> {
        use populace::measure::{self, Kind};
        let defs: Vec<_> = measure::standard()
            .into_iter()
            .filter(|d| matches!(d.kind, Kind::Girth(_)))
            .collect();
        let given = measure::measure_model(ex, &defs).unwrap();
        let mut detected = ex.clone();
        detected.landmarks = Some(d.landmarks.clone());
        let found = measure::measure_model(&detected, &defs).unwrap();
        let mut off = Vec::new();
        for (k, def) in defs.iter().enumerate() {
            let diff = found.values[k] - given.values[k];
            if diff.abs() > 1.5 {
                off.push(format!("{} {diff:+.1}", def.name));
            }
            self.girths.entry(def.name.clone()).or_default().push(diff);
        }
        off
    }

    /// Prints the girth table; returns the fraction of (body, girth) pairs within 1.5 cm
    /// (a refused body's girths are not counted: `report` counts the refusal).
    fn girth_report(&self, label: &str) -> Real {
        let (mut ok, mut total) = (0, 0);
        for (n, v) in &self.girths {
            let abs: Vec<Real> = v.iter().map(|x| x.abs()).collect();
            let good = abs.iter().filter(|&&x| x <= 1.5).count();
            eprintln!(
                "{label} girth {n:10} |detected - given| median {:4.2} cm, worst {:5.2} cm, within 1.5 cm {good}/{}",
                median(&abs),
                abs.iter().copied().fold(0.0, Real::max),
                v.len()
            );
            ok += good;
            total += v.len();
        }
        let f = ok as Real / total.max(1) as Real;
        eprintln!(
            "{label}: girths within 1.5 cm of the given contours' {:.1}% ({ok}/{total})",
            f * 100.0
        );
        f
    }

    /// Prints the per-name table; returns (fraction within 30 mm, median mm, fraction of
    /// contours within 20 mm and 15 degrees).
    fn report(&self, label: &str) -> (Real, Real, Real) {
        let all: Vec<Real> = self.landmarks.values().flatten().copied().collect();
        for (n, v) in &self.landmarks {
            let within = v.iter().filter(|&&d| d <= 30.0).count();
            let worst = v.iter().copied().fold(0.0, Real::max);
            eprintln!(
                "{label} {n:12} median {:5.1} mm, worst {worst:5.1} mm, within 30 mm {within}/{}",
                median(v),
                v.len()
            );
        }
        let mut ok = 0;
        let mut total = 0;
        for (n, v) in &self.contours {
            let good = v.iter().filter(|(o, a)| *o <= 20.0 && *a <= 15.0).count();
            let offs: Vec<Real> = v.iter().map(|x| x.0).collect();
            let angs: Vec<Real> = v.iter().map(|x| x.1).collect();
            eprintln!(
                "{label} contour {n:12} plane offset median {:5.1} mm, angle median {:5.1} deg, within 20 mm and 15 deg {good}/{}",
                median(&offs),
                median(&angs),
                v.len()
            );
            ok += good;
            total += v.len();
        }
        let within = all.iter().filter(|&&d| d <= 30.0).count() as Real / all.len() as Real;
        let m = median(&all);
        let c = ok as Real / total as Real;
        eprintln!(
            "{label}: landmarks median {m:.1} mm, {:.1}% within 30 mm; contours {:.1}% within 20 mm and 15 deg",
            within * 100.0,
            c * 100.0
        );
        (within, m, c)
    }
}

/// Detects the landmarks of the 24 examples in `dir` with the convention of `reference`
/// (the detector sees only the mesh; the sidecars are read to compare).
fn detect_set(mh: &Path, reference: &str, dir: &str) -> Errors {
    let r = io::load(mh.join(reference)).unwrap();
    let cfg = AutoConfig::from_reference(&r).unwrap();
    let found: Vec<(Detection, Model)> = (0..24)
        .into_par_iter()
        .map(|i| {
            let ex = io::load(mh.join(format!("{dir}/body_{i:03}.obj"))).unwrap();
            (auto::detect(&ex.mesh, &cfg).unwrap(), ex)
        })
        .collect();
    let mut e = Errors::default();
    for (d, ex) in &found {
        e.add(d, ex.landmarks.as_ref().unwrap(), &ex.mesh.positions);
        let off = e.add_girths(d, ex);
        if !off.is_empty() {
            eprintln!("{dir} {}: girths over 1.5 cm: {}", ex.name, off.join(", "));
        }
    }
    e
}

/// The bar: at least 90% of the landmarks within 30 mm of the given ones, median
/// under 15 mm. The contour bar (each plane within 20 mm and 15 degrees) is not met for every
/// contour: the reference's own contours sit at other angles to the limbs than the examples'
/// (its rest pose differs from theirs by 2-10 degrees per bone), and the low topology's
/// contours have 4-6 points; the achieved fraction is guarded.
#[test]
fn makehuman_full_topology_meets_the_landmark_bar() {
    let Some(mh) = makehuman() else { return };
    let e = detect_set(&mh, "reference.glb", "examples");
    let (within, med, contours) = e.report("full");
    // The girth bar of issue 28: 95% within 1.5 cm (95.8% reached; the chest 16 of 24, placed
    // from the fold under it, which the reference, with little bust, shows 1.8 cm above
    // its ring where most examples have it 0.8 cm above).
    let girths = e.girth_report("full");
    assert!(girths >= 0.95, "{girths}");
    assert!(within >= 0.9, "{within}");
    assert!(med < 15.0, "{med}");
    assert!(contours >= 0.78, "{contours}");
}

#[test]
fn makehuman_low_topology_meets_the_landmark_bar() {
    let Some(mh) = makehuman() else { return };
    let e = detect_set(&mh, "reference-low.glb", "examples-low");
    let (within, med, contours) = e.report("low");
    // Met on the low topology too: 97.3% (94.3% with the chest placed by proportions alone,
    // 88.6% when the low reference's chest was learned in its five points' own plane).
    let girths = e.girth_report("low");
    assert!(girths >= 0.96, "{girths}");
    assert!(within >= 0.9, "{within}");
    assert!(med < 15.0, "{med}");
    assert!(contours >= 0.76, "{contours}");
}

/// Where the built-in convention says it was learned (written into every detected sidecar).
const BUILT_IN_SOURCE: &str = "MakeHuman reference and its 24 annotated examples";

/// `v` with every float rounded to 6 decimals (integers stay integers), as the built-in
/// convention is stored.
fn rounded(v: &serde_json::Value) -> serde_json::Value {
    use serde_json::Value;
    match v {
        Value::Number(n) if n.is_f64() => {
            let x = (n.as_f64().unwrap() * 1e6).round() / 1e6;
            serde_json::Number::from_f64(x).map_or(Value::Null, Value::Number)
        }
        Value::Array(a) => Value::Array(a.iter().map(rounded).collect()),
        Value::Object(o) => Value::Object(o.iter().map(|(k, v)| (k.clone(), rounded(v))).collect()),
        other => other.clone(),
    }
}

/// The built-in convention is what the detector learns on the MakeHuman reference and its
/// 24 annotated full-topology examples: change the detector or the data, regenerate
/// `src/landmarks/auto/makehuman.json` with
/// `POPULACE_BLESS=1 cargo test --test integration builtin_convention`.
#[test]
fn builtin_convention_is_learned_from_the_makehuman_reference_and_examples() {
    let Some(mh) = makehuman() else { return };
    let mut models = vec![io::load(mh.join("reference.glb")).unwrap()];
    for i in 0..24 {
        models.push(io::load(mh.join(format!("examples/body_{i:03}.obj"))).unwrap());
    }
    let refs: Vec<&populace::model::Model> = models.iter().collect();
    let mut c = Convention::from_models(&refs).unwrap();
    c.source = BUILT_IN_SOURCE.into();
    let learned = serde_json::to_value(c).unwrap();
    if std::env::var("POPULACE_BLESS").is_ok_and(|v| v == "1") {
        let path = crate::common::root().join("src/landmarks/auto/makehuman.json");
        let text = serde_json::to_string_pretty(&rounded(&learned)).unwrap() + "\n";
        std::fs::write(&path, text).unwrap();
        eprintln!(
            "blessed {}: rebuild for the binary to carry it",
            path.display()
        );
        return;
    }
    let builtin = serde_json::to_value(Convention::makehuman()).unwrap();
    fn close(a: &serde_json::Value, b: &serde_json::Value, at: &str) {
        match (a, b) {
            (serde_json::Value::Number(x), serde_json::Value::Number(y)) => {
                let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
                assert!((x - y).abs() <= 2e-6, "{at}: learned {x}, built in {y}");
            }
            (serde_json::Value::Array(x), serde_json::Value::Array(y)) => {
                assert_eq!(x.len(), y.len(), "{at}");
                for (i, (p, q)) in x.iter().zip(y).enumerate() {
                    close(p, q, &format!("{at}/{i}"));
                }
            }
            (serde_json::Value::Object(x), serde_json::Value::Object(y)) => {
                assert_eq!(
                    x.keys().collect::<Vec<_>>(),
                    y.keys().collect::<Vec<_>>(),
                    "{at}"
                );
                for (k, v) in x {
                    close(v, &y[k], &format!("{at}/{k}"));
                }
            }
            _ => assert_eq!(a, b, "{at}"),
        }
    }
    close(&learned, &builtin, "");
}

/// Every body of the built-in samples gets all 22 landmarks and 22 contours, each landmark
/// within 10% of the body's height of the generator's (its sidecar is the generator's truth,
/// placed from the joints in `manifest.json`).
#[test]
fn built_in_samples_get_every_landmark() {
    let dir = root().join("samples");
    let reference = io::load(dir.join("reference.glb")).unwrap();
    let cfg = AutoConfig::from_reference(&reference).unwrap();
    let mut e = Errors::default();
    for i in 0..12 {
        let ex = io::load(dir.join(format!("example_{i:03}.obj"))).unwrap();
        let d = auto::detect(&ex.mesh, &cfg).unwrap();
        assert!(d.landmarks.missing_standard().is_empty(), "example {i}");
        let given = ex.landmarks.as_ref().unwrap();
        e.add(&d, given, &ex.mesh.positions);
        for name in LANDMARK_NAMES {
            let err = (d.landmarks.point(name, &[]).unwrap()
                - given.point(name, &ex.mesh.positions).unwrap())
            .norm();
            assert!(err < 0.1 * d.height, "example {i} {name}: {err} m");
        }
    }
    let (within, med, _) = e.report("samples");
    assert!(within >= 0.85 && med < 20.0, "{within} {med}");
}

/// The same body turned about +Y and scaled gets the same landmarks, turned and scaled.
#[test]
fn turned_and_scaled_bodies_get_the_same_landmarks() {
    let dir = root().join("samples");
    let reference = io::load(dir.join("reference.glb")).unwrap();
    let cfg = AutoConfig::from_reference(&reference).unwrap();
    let ex = io::load(dir.join("example_004.obj")).unwrap();
    let base = auto::detect(&ex.mesh, &cfg).unwrap();
    for (deg, scale) in [(90.0, 1.0), (-135.0, 0.01), (170.0, 25.0)] {
        let a: Real = deg * std::f64::consts::PI / 180.0;
        let rot = Mat3::new(a.cos(), 0.0, a.sin(), 0.0, 1.0, 0.0, -a.sin(), 0.0, a.cos());
        let shift = Vec3::new(3.0, -1.0, 2.0);
        let map = |p: &Vec3| rot * p * scale + shift;
        let mut m = ex.mesh.clone();
        m.positions = m.positions.iter().map(map).collect();
        let d = auto::detect(&m, &cfg).unwrap();
        let expected_yaw = base.yaw_degrees() + deg;
        let dy = (d.yaw_degrees() - expected_yaw + 540.0).rem_euclid(360.0) - 180.0;
        assert!(dy.abs() < 2.0, "yaw {} vs {expected_yaw}", d.yaw_degrees());
        for name in LANDMARK_NAMES {
            let want = map(&base.landmarks.point(name, &[]).unwrap());
            let got = d.landmarks.point(name, &[]).unwrap();
            let err = (got - want).norm() / scale;
            assert!(err < 0.01, "{deg} deg x{scale} {name}: {err} m off");
        }
    }
}

/// The last bar: normalizing with automatic landmarks (learned from the normalizer's
/// reference) instead of the given ones raises the correspondence error against the truth
/// by at most 30%.
#[test]
fn normalizing_with_automatic_landmarks_keeps_the_correspondence() {
    let Some(mh) = makehuman() else { return };
    let reference = io::load(mh.join("reference-low.glb")).unwrap();
    let cfg = AutoConfig::from_reference(&reference).unwrap();
    let rows: Vec<(String, Real, Real)> = (0..24)
        .into_par_iter()
        .map(|i| {
            let name = format!("body_{i:03}");
            let given = io::load(mh.join(format!("examples/{name}.obj"))).unwrap();
            let truth = obj_vertices(&mh.join(format!("truth/{name}.rest-low.obj")));
            let mut automatic = given.clone();
            let d = auto::detect(&given.mesh, &cfg).unwrap();
            automatic.landmarks = Some(d.landmarks);
            let err = |ex: &Model| {
                let n =
                    fit::normalize(&reference, ex, &FitConfig::default(), &Job::silent()).unwrap();
                n.rest
                    .iter()
                    .zip(&truth)
                    .map(|(a, t)| (a - Vec3::new(t[0], t[1], t[2])).norm())
                    .sum::<Real>()
                    / truth.len() as Real
            };
            (name, err(&given), err(&automatic))
        })
        .collect();
    for (n, g, a) in &rows {
        eprintln!(
            "normalize {n}: correspondence with given landmarks {:.1} mm, automatic {:.1} mm",
            g * 1e3,
            a * 1e3
        );
    }
    let g = rows.iter().map(|r| r.1).sum::<Real>() / 24.0;
    let a = rows.iter().map(|r| r.2).sum::<Real>() / 24.0;
    eprintln!(
        "normalize: correspondence mean {:.2} mm given, {:.2} mm automatic ({:+.1}%)",
        g * 1e3,
        a * 1e3,
        (a / g - 1.0) * 100.0
    );
    assert!(a <= 1.3 * g, "automatic {a} vs given {g}");
}

/// With a rigged reference the landmarks can also be carried over by a rough skeleton fit.
#[test]
fn transfer_from_the_reference_lands_near_the_given_landmarks() {
    let Some(mh) = makehuman() else { return };
    let reference = io::load(mh.join("reference-low.glb")).unwrap();
    let cfg = AutoConfig::from_reference(&reference).unwrap();
    let mut e = Errors::default();
    for i in [0, 7, 14, 21] {
        let ex = io::load(mh.join(format!("examples-low/body_{i:03}.obj"))).unwrap();
        let d = auto::transfer(&reference, &ex.mesh, &cfg, &Job::silent()).unwrap();
        assert_eq!(d.method, "transferred");
        e.add(&d, ex.landmarks.as_ref().unwrap(), &ex.mesh.positions);
    }
    let (within, med, _) = e.report("transfer");
    assert!(within >= 0.9 && med < 15.0, "{within} {med}");
}

#[test]
fn cli_landmarks_writes_a_sidecar_that_loads_and_flags_nothing_silently() {
    let dir = tempfile::tempdir().unwrap();
    let samples = root().join("samples");
    std::fs::copy(samples.join("example_002.obj"), dir.path().join("ex.obj")).unwrap();
    let reference = samples.join("reference.glb");
    let o = populace(
        dir.path(),
        &[
            "landmarks",
            "ex.obj",
            "--reference",
            reference.to_str().unwrap(),
            "--out",
            "ex.landmarks.json",
            "--json",
        ],
    );
    let (stdout, stderr) = text(&o);
    assert!(o.status.success(), "{stdout}\n{stderr}");
    let rep: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(rep["landmarks"], 22);
    assert_eq!(rep["contours"], 22);
    assert_eq!(rep["method"], "detected");
    // The flagged ones are listed, and every landmark has a confidence.
    assert!(rep["low_confidence"].is_array());
    assert_eq!(rep["confidence"].as_object().unwrap().len(), 22);
    let m = io::load(dir.path().join("ex.obj")).unwrap();
    let lm = m.landmarks.unwrap();
    assert!(lm.missing_standard().is_empty());
    assert_eq!(lm.extra["confidence"].as_object().unwrap().len(), 22);
    assert_eq!(lm.extra["automatic"]["method"], "detected");
    // The samples' annotations are not there: the example had no sidecar.
    assert!(lm.annotations.is_empty());
    // Text output names the file and the threshold result.
    let o = populace(dir.path(), &["landmarks", "ex.obj", "--out", "b.json"]);
    let (stdout, stderr) = text(&o);
    assert!(o.status.success(), "{stdout}\n{stderr}");
    assert!(
        stdout.contains("22 landmarks, 22 contours (detected)"),
        "{stdout}"
    );
    assert!(stdout.contains("wrote b.json"), "{stdout}");
}

#[test]
fn cli_landmarks_rejects_what_is_not_a_humanoid() {
    let dir = tempfile::tempdir().unwrap();
    // A closed box: no five extremities.
    let obj = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n\
               f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 3 4 8 7\nf 2 3 7 6\nf 1 5 8 4\n";
    std::fs::write(dir.path().join("box.obj"), obj).unwrap();
    let o = populace(
        dir.path(),
        &["landmarks", "box.obj", "--out", "box.landmarks.json"],
    );
    let (stdout, stderr) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{stdout}\n{stderr}");
    assert!(stderr.contains("box.obj"), "{stderr}");
    assert!(!dir.path().join("box.landmarks.json").exists());
    // Bad contour size and a transfer without a reference are refused by the arguments.
    let o = populace(
        dir.path(),
        &[
            "landmarks",
            "box.obj",
            "--out",
            "x.json",
            "--contour-points",
            "5",
        ],
    );
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains(
            "box.obj (automatic landmarks): 5 points per contour asked for; contours have 12 to 40"
        ),
        "{err}"
    );
    // A refusal is exit code 2 with its message (a panic would exit 101).
    let o = populace(
        dir.path(),
        &["landmarks", "box.obj", "--out", "x.json", "--transfer"],
    );
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("the following required arguments were not provided")
            && err.contains("--reference <REFERENCE>"),
        "{err}"
    );
    assert!(!dir.path().join("x.json").exists());
}

/// A T-pose: the samples' reference with both arms raised to the horizontal by its rig gets
/// every landmark, each near where the reference's own landmark vertex went.
#[test]
fn a_t_pose_gets_every_landmark() {
    use populace::geom::Quat;
    use populace::rig::Pose;
    let dir = root().join("samples");
    let reference = io::load(dir.join("reference.glb")).unwrap();
    let cfg = AutoConfig::from_reference(&reference).unwrap();
    let sk = &reference.rig.as_ref().unwrap().skeleton;
    let mut pose = Pose::rest(sk);
    for (bone, sign) in [("upperarm_l", 1.0), ("upperarm_r", -1.0)] {
        let b = sk.find(bone).unwrap();
        let raise = Quat::from_axis_angle(
            &Vec3::z_axis(),
            sign * populace::samples::body::A_POSE_ARM_DEG.to_radians(),
        );
        pose.bones[b].rotation *= raise;
    }
    let mesh = reference.posed_mesh(&pose).unwrap();
    let lm = reference.landmarks.as_ref().unwrap();
    let hand = lm.point("l_hand_tip", &mesh.positions).unwrap();
    let shoulder = lm.point("l_shoulder", &mesh.positions).unwrap();
    let down = ((shoulder.y - hand.y) / (hand.x - shoulder.x))
        .atan()
        .to_degrees();
    assert!(
        down.abs() < 15.0,
        "not a T-pose: the arm is {down} deg below horizontal"
    );
    let d = auto::detect(&mesh, &cfg).unwrap();
    assert!(d.landmarks.missing_standard().is_empty());
    for name in LANDMARK_NAMES {
        let err = (d.landmarks.point(name, &[]).unwrap()
            - lm.point(name, &mesh.positions).unwrap())
        .norm();
        assert!(err < 0.08 * d.height, "{name}: {err} m");
    }
}

/// `populace normalize` on an example whose sidecar is hidden (the OBJ copied alone) detects
/// its landmarks, says so in the report with the unsure ones listed, and normalizes it about
/// as well as with the given sidecar (same example, same run). The example is of the dense
/// topology: one of the low reference's own would get its landmarks by vertex index
/// (`autolm/same_topology.rs`). It is a body of the wide set, arms lower than the A-pose; beside
/// it, a body of the built-in samples whose heels the detector is unsure of (their feet are not
/// MakeHuman's) has them listed and shown (on the MakeHuman bodies it is sure of everything).
#[test]
fn cli_normalize_detects_the_landmarks_of_an_example_without_a_sidecar() {
    let (Some(mh), Some(wide)) = (makehuman(), makehuman_wide()) else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let given = wide.join("examples/wide_008.obj");
    std::fs::copy(&given, dir.path().join("bare.obj")).unwrap();
    assert!(!dir.path().join("bare.landmarks.json").exists());
    let o = populace(dir.path(), &["samples", "--out", "smp"]);
    assert_eq!(o.status.code(), Some(0), "{:?}", text(&o));
    let unsure = dir.path().join("smp/example_008.obj");
    std::fs::copy(&unsure, dir.path().join("unsure.obj")).unwrap();
    let r = mh.join("reference-low.glb");
    let o = populace(
        dir.path(),
        &[
            "normalize",
            "--reference",
            r.to_str().unwrap(),
            "--out",
            "out",
            "--obj",
            "bare.obj",
            "unsure.obj",
            given.to_str().unwrap(),
        ],
    );
    let (stdout, stderr) = text(&o);
    assert_eq!(o.status.code(), Some(0), "{stdout}\n{stderr}");
    assert!(stdout.contains("(automatic)"), "{stdout}");
    let rep: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("out/report.json")).unwrap())
            .unwrap();
    let by_name = |n: &str| {
        rep["examples"]
            .as_array()
            .unwrap()
            .iter()
            .find(|e| e["name"] == n)
            .unwrap_or_else(|| panic!("{n} missing from {rep}"))
            .clone()
    };
    let (auto, side) = (by_name("bare"), by_name("wide_008"));
    assert_eq!(auto["landmark_source"], "automatic");
    assert_eq!(side["landmark_source"], "sidecar");
    assert_eq!(side["low_confidence"].as_array().unwrap().len(), 0);
    // The report lists exactly what the detector is unsure of.
    let cfg = AutoConfig::from_reference(&io::load(&r).unwrap()).unwrap();
    let listed = |name: &str| -> (Vec<String>, Vec<String>) {
        let ex = io::load(dir.path().join(format!("{name}.obj"))).unwrap();
        let d = auto::detect(&ex.mesh, &cfg).unwrap();
        let rep = by_name(name)["low_confidence"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_str().unwrap().to_string())
            .collect();
        (rep, d.low)
    };
    let (bare, detected) = listed("bare");
    assert_eq!(bare, detected);
    let (unsure, detected) = listed("unsure");
    assert_eq!(unsure, detected);
    assert!(!unsure.is_empty(), "{unsure:?}");
    assert!(stdout.contains("unsure of"), "{stdout}");
    for n in bare.iter().chain(&unsure) {
        assert!(stdout.contains(n.as_str()), "{n} not shown:\n{stdout}");
    }
    assert_eq!(auto["landmarks"], side["landmarks"]);
    assert!(
        auto["to_example"]["mean_mm"].as_f64().unwrap() < 5.0,
        "{auto}"
    );
    assert_eq!(auto["flips"], 0);
    // Correspondence with the truth body: automatic within 30% of the sidecar's.
    let truth = obj_vertices(&wide.join("truth/wide_008.rest-low.obj"));
    let err = |name: &str| {
        let v = obj_vertices(&dir.path().join(format!("out/{name}.obj")));
        assert_eq!(v.len(), truth.len());
        v.iter()
            .zip(&truth)
            .map(|(a, t)| Vec3::new(a[0] - t[0], a[1] - t[1], a[2] - t[2]).norm())
            .sum::<Real>()
            / truth.len() as Real
    };
    let (a, s) = (err("bare"), err("wide_008"));
    eprintln!(
        "cli normalize wide_008: correspondence {:.1} mm automatic, {:.1} mm sidecar",
        a * 1e3,
        s * 1e3
    );
    assert!(a <= 1.3 * s, "automatic {a} vs sidecar {s}");
}

/// `pipeline::normalize_all` gives an example without landmarks automatic ones and keeps the
/// sidecar of one that has them (built-in samples: no external data needed).
#[test]
fn normalize_all_falls_back_to_automatic_landmarks() {
    let dir = root().join("samples");
    let reference = io::load(dir.join("reference.glb")).unwrap();
    let given = io::load(dir.join("example_000.obj")).unwrap();
    let mut bare = given.clone();
    bare.name = "bare".into();
    bare.landmarks = None;
    let out = populace::pipeline::normalize_all(
        &reference,
        &[given, bare],
        &FitConfig::default(),
        &Job::silent(),
    );
    let [Ok(g), Ok(b)] = &out[..] else {
        panic!("{out:?}")
    };
    assert_eq!(g.report.landmark_source, "sidecar");
    assert!(g.report.low_confidence.is_empty());
    assert_eq!(b.report.landmark_source, "automatic");
    assert_eq!(b.report.landmarks, g.report.landmarks);
    let d = auto::detect(
        &io::load(dir.join("example_000.obj")).unwrap().mesh,
        &AutoConfig::from_reference(&reference).unwrap(),
    )
    .unwrap();
    assert_eq!(b.report.low_confidence, d.low);
    // The two normalized bodies agree to within a few centimetres on average.
    let mean = g
        .rest
        .iter()
        .zip(&b.rest)
        .map(|(p, q)| (p - q).norm())
        .sum::<Real>()
        / g.rest.len() as Real;
    eprintln!(
        "normalize_all example_000: automatic vs sidecar rest shapes {:.1} mm apart",
        mean * 1e3
    );
    assert!(mean < 0.03, "{mean}");
    assert!(b.report.to_example.mean_mm < 5.0, "{}", b.report);
}

/// `tests/fixtures/bad/landmarks/`: meshes with no height to step along, refused up front by
/// `populace landmarks` and by `normalize` (no sidecar, so it detects), fast.
const NOT_UPRIGHT: &[(&str, &str)] = &[
    (
        "flat.obj",
        "flat.obj (automatic landmarks): the mesh is flat: its height along +Y is 0 (it spans 1.000 x 1.000 across)",
    ),
    (
        "lying.obj",
        "lying.obj (automatic landmarks): the mesh is 0.071 high along +Y but 1.000 across: it does not stand along +Y",
    ),
];

#[test]
fn flat_and_lying_meshes_are_refused_before_detection() {
    let dir = tempfile::tempdir().unwrap();
    let folder = crate::common::fixture("bad/landmarks");
    let reference = root().join("samples/reference.glb");
    for e in std::fs::read_dir(&folder).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().to_string();
        assert!(
            NOT_UPRIGHT.iter().any(|(f, _)| *f == name),
            "fixture {name} has no asserted message"
        );
    }
    for (file, want) in NOT_UPRIGHT {
        let t = std::time::Instant::now();
        std::fs::copy(folder.join(file), dir.path().join(file)).unwrap();
        let o = populace(
            dir.path(),
            &["landmarks", file, "--out", "x.landmarks.json"],
        );
        let (_, err) = text(&o);
        assert_eq!(o.status.code(), Some(2), "{file}: {err}");
        assert!(err.contains(want), "{file}: expected {want:?} in {err:?}");
        assert!(
            err.contains("what to do: give a humanoid body standing along +Y"),
            "{err}"
        );
        assert!(!dir.path().join("x.landmarks.json").exists());
        let o = populace(
            dir.path(),
            &[
                "normalize",
                "--reference",
                reference.to_str().unwrap(),
                "--out",
                "n",
                file,
            ],
        );
        let (out, err) = text(&o);
        assert_eq!(o.status.code(), Some(2), "{file}: {out}{err}");
        let detail = want.split_once("): ").unwrap().1;
        assert!(
            out.contains(&format!("FAILED {file}: normalizing {file}: "))
                && out.contains(&format!("automatic landmarks: {detail}")),
            "{file}: expected {detail:?} in {out}{err}"
        );
        assert!(t.elapsed() < std::time::Duration::from_secs(60), "{file}");
    }
}
