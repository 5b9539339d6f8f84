//! The analyzer on the 24 MakeHuman truth bodies, the database file, and `populace analyze`
//! as a user runs it.

use crate::common::{makehuman, populace, text};
use populace::geom::Vec3;
use populace::io::{self, db::Database};
use populace::job::Job;
use populace::pca::{Pca, PcaConfig, Rule};
use std::path::{Path, PathBuf};

fn truth_paths(mh: &Path) -> Vec<PathBuf> {
    let mut p: Vec<PathBuf> = std::fs::read_dir(mh.join("truth"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.to_string_lossy().ends_with(".rest-low.obj"))
        .collect();
    p.sort();
    assert_eq!(p.len(), 24);
    p
}

fn truth_bodies(mh: &Path) -> Vec<Vec<Vec3>> {
    truth_paths(mh)
        .iter()
        .map(|p| io::load(p).unwrap().mesh.positions)
        .collect()
}

#[test]
fn eigenvalues_match_numpy_on_the_truth_bodies() {
    let Some(mh) = makehuman() else { return };
    let bodies = truth_bodies(&mh);
    let refs: Vec<&[Vec3]> = bodies.iter().map(|b| b.as_slice()).collect();
    let cfg = PcaConfig {
        rule: Rule::Energy { threshold: 1.0 },
        ..Default::default()
    };
    let model = Pca::fit(&refs, &cfg, &Job::silent()).unwrap();
    let truth: serde_json::Value =
        serde_json::from_slice(&std::fs::read(mh.join("truth/pca-rest-low.json")).unwrap())
            .unwrap();
    let want: Vec<f64> = truth["eigenvalues_m2"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    // numpy's 24th value (3e-30) is the zero that centring creates: dropped here.
    assert_eq!(model.eigenvalues().len(), 23);
    assert!(want[23] < 1e-20 * want[0]);
    for (i, (a, b)) in model.eigenvalues().iter().zip(&want).enumerate() {
        assert!(
            (a - b).abs() <= 1e-6 * b,
            "eigenvalue {i}: {a} vs numpy {b}"
        );
    }
    let energy: Vec<f64> = truth["cumulative_energy"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    for (a, b) in model.energy().iter().zip(&energy) {
        assert!((a - b).abs() < 1e-9);
    }
    // Orthonormal components and exact round trips on real, ill-conditioned data.
    for i in 0..23 {
        for j in 0..23 {
            let d: f64 = model
                .component(i)
                .iter()
                .zip(model.component(j))
                .map(|(a, b)| a * b)
                .sum();
            assert!(
                (d - f64::from(u8::from(i == j))).abs() < 1e-12,
                "{i} {j}: {d}"
            );
        }
    }
    for b in &bodies {
        let back = model.reconstruct(&model.project(b).unwrap()).unwrap();
        let err = back
            .iter()
            .zip(b)
            .map(|(p, q)| (p - q).norm())
            .fold(0.0, f64::max);
        assert!(err < 1e-9, "{err}");
    }
    // The m-method at 99% keeps overall size alone, as the issue says.
    assert_eq!(
        model
            .reselect(&Rule::Energy { threshold: 0.99 }, None, false)
            .unwrap()
            .kept(),
        1
    );
}

#[test]
fn analyze_writes_a_database_that_rebuilds_the_reference() {
    let Some(mh) = makehuman() else { return };
    let dir = tempfile::tempdir().unwrap();
    let db_path = dir.path().join("bodies.safetensors");
    let mut args = vec![
        "analyze".to_string(),
        "--out".into(),
        db_path.display().to_string(),
        "--reference".into(),
        mh.join("reference-low.glb").display().to_string(),
        "--min-std-mm".into(),
        "1".into(),
        "--report".into(),
        "--draws".into(),
        "100".into(),
    ];
    args.extend(truth_paths(&mh).iter().map(|p| p.display().to_string()));
    let argv: Vec<&str> = args.iter().map(String::as_str).collect();
    let o = populace(dir.path(), &argv);
    let (stdout, stderr) = text(&o);
    assert!(o.status.success(), "{stderr}");
    assert!(
        stdout.contains("8 of 23 kept (per-vertex std >= 1 mm)"),
        "{stdout}"
    );
    assert!(stdout.contains("generalization G =") && stdout.contains("specificity S ="));
    let q: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("bodies.quality.json")).unwrap())
            .unwrap();
    assert_eq!(q["quality"]["k"].as_array().unwrap().len(), 23);
    let csv = std::fs::read_to_string(dir.path().join("bodies.quality.csv")).unwrap();
    assert_eq!(csv.lines().count(), 24);

    // `inspect` reads databases too.
    let o = populace(dir.path(), &["inspect", db_path.to_str().unwrap()]);
    let (stdout, stderr) = text(&o);
    assert!(o.status.success(), "{stderr}");
    assert!(
        stdout.contains("database of 24 examples, 1229 vertices, 8 components")
            && stdout.contains("mappings      none yet"),
        "{stdout}"
    );
    let db = Database::load(&db_path).unwrap();
    assert_eq!(db.pca().kept(), 8);
    assert_eq!(db.names()[0], "body_000.rest-low");
    let original = io::load(mh.join("reference-low.glb")).unwrap();
    let r = db.reference();
    assert_eq!(r.mesh.positions, original.mesh.positions);
    assert_eq!(r.mesh.triangles, original.mesh.triangles);
    assert_eq!(r.landmarks, original.landmarks);
    assert_eq!(r.clips.len(), original.clips.len());
    let (rs, os) = (
        &r.rig.as_ref().unwrap().skeleton,
        &original.rig.as_ref().unwrap().skeleton,
    );
    assert_eq!(rs.bone_count(), os.bone_count());
    // The rebuilt reference poses like the original (same skeleton, skin and clip).
    let a = r.animated_mesh("walk", 0.25).unwrap();
    let b = original.animated_mesh("walk", 0.25).unwrap();
    let err = a
        .positions
        .iter()
        .zip(&b.positions)
        .map(|(p, q)| (p - q).norm())
        .fold(0.0, f64::max);
    assert!(err < 1e-6, "{err}");
    // A stored example is inside the space; an exaggerated body is not.
    let body = io::load(&truth_paths(&mh)[3]).unwrap().mesh.positions;
    let e = db.expansion(&body, 5.0).unwrap();
    assert!(!e.should_grow, "{}", e.reason);
    let stretched: Vec<Vec3> = body
        .iter()
        .map(|p| Vec3::new(p.x * 1.3, p.y, p.z))
        .collect();
    let e = db.expansion(&stretched, 5.0).unwrap();
    assert!(e.should_grow && e.worst_region().is_some(), "{}", e.reason);
}

#[test]
fn bad_input_exits_2_with_the_file_named() {
    let Some(mh) = makehuman() else { return };
    let dir = tempfile::tempdir().unwrap();
    let reference = mh.join("reference-low.glb").display().to_string();
    let truth = truth_paths(&mh);
    let t0 = truth[0].display().to_string();
    let t1 = truth[1].display().to_string();
    let run = |models: &[&str]| {
        let mut a = vec![
            "analyze",
            "--out",
            "db.safetensors",
            "--reference",
            &reference,
        ];
        a.extend_from_slice(models);
        let o = populace(dir.path(), &a);
        assert_eq!(o.status.code(), Some(2), "{:?}", text(&o));
        assert!(!dir.path().join("db.safetensors").exists());
        text(&o).1
    };
    let e = run(&[&t0]);
    assert!(e.contains("at least 2"), "{e}");
    let full = mh.join("truth/body_000.rest.obj").display().to_string();
    let e = run(&[&t0, &full]);
    assert!(
        e.contains("body_000.rest.obj") && e.contains("13380 vertices") && e.contains("has 1229"),
        "{e}"
    );
    // Same vertex count, other triangles.
    let mut obj = std::fs::read_to_string(&truth[1]).unwrap();
    let f = obj.find("\nf ").unwrap();
    let line_end = obj[f + 1..].find('\n').unwrap() + f + 1;
    obj.replace_range(f + 1..line_end, "f 1 2 3");
    let other = dir.path().join("other.obj");
    std::fs::write(&other, obj).unwrap();
    let e = run(&[&t0, &other.display().to_string()]);
    assert!(
        e.contains("other.obj") && e.contains("triangles differ"),
        "{e}"
    );
    let nan = crate::common::fixture("bad/nan_coordinate.obj")
        .display()
        .to_string();
    let e = run(&[&t0, &nan]);
    assert!(e.contains("nan_coordinate.obj"), "{e}");
    // A reference without a rig.
    let o = populace(
        dir.path(),
        &[
            "analyze",
            "--out",
            "db.safetensors",
            "--reference",
            &t0,
            &t0,
            &t1,
        ],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).1.contains("no skeleton"), "{:?}", text(&o));
    let o = populace(
        dir.path(),
        &[
            "analyze",
            "--out",
            "x",
            "--reference",
            &reference,
            "--energy",
            "99",
            &t0,
            &t1,
        ],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).1.contains("not in (0, 1]"));
}

#[test]
fn damaged_databases_are_refused() {
    let Some(mh) = makehuman() else { return };
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("db.safetensors");
    let mut args = vec![
        "analyze".to_string(),
        "--out".into(),
        p.display().to_string(),
        "--reference".into(),
        mh.join("reference-low.glb").display().to_string(),
        "--draws".into(),
        "20".into(),
    ];
    args.extend(
        truth_paths(&mh)
            .iter()
            .take(6)
            .map(|p| p.display().to_string()),
    );
    let argv: Vec<&str> = args.iter().map(String::as_str).collect();
    assert!(populace(dir.path(), &argv).status.success());
    let bytes = std::fs::read(&p).unwrap();
    let cut = dir.path().join("cut.safetensors");
    std::fs::write(&cut, &bytes[..bytes.len() - 100]).unwrap();
    let e = Database::load(&cut).unwrap_err().to_string();
    assert!(
        e.contains("cut.safetensors") && e.contains("truncated"),
        "{e}"
    );
    let mut flipped = bytes.clone();
    let i = bytes.len() / 2;
    flipped[i] ^= 1;
    std::fs::write(&cut, &flipped).unwrap();
    let e = Database::load(&cut).unwrap_err().to_string();
    assert!(e.contains("checksum mismatch"), "{e}");
}

/// The workstation's `a` selects as `populace analyze` does by default (1 mm per vertex): on
/// the 24 MakeHuman bodies normalized onto `reference-low.glb` that is a database worth
/// sliding, where the thesis's energy 0.99 keeps one component (overall size).
#[test]
fn the_workstation_analyzes_the_makehuman_set_into_a_database_worth_sliding() {
    use populace::command::Command;
    use populace::session::{Session, task::Task};
    let Some((reference, normalized)) = crate::common::normalized_low() else {
        return;
    };
    let mh = makehuman().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let ex = dir.path().join("examples");
    let out = dir.path().join("normalized");
    std::fs::create_dir_all(&ex).unwrap();
    std::fs::create_dir_all(&out).unwrap();
    for n in normalized {
        // The examples only have to be there to be matched by name; the fits are read back.
        let src = mh.join(format!("examples/{}.obj", n.name));
        std::fs::copy(&src, ex.join(format!("{}.obj", n.name))).unwrap();
        io::save(
            &n.model(reference).unwrap(),
            out.join(format!("{}.glb", n.name)),
        )
        .unwrap();
    }
    let mut s = Session::open(
        dir.path(),
        Some(&mh.join("reference-low.glb")),
        &Job::silent(),
    )
    .unwrap();
    assert_eq!(s.normalized_models().len(), 24, "{:?}", s.log());
    assert_eq!(s.selection(), Rule::MinStd { mm: 1.0 });
    let run = |s: &mut Session| {
        let populace::command::Effect::Spawn(work) = s.apply(Command::Run(Task::Analyze)).unwrap()
        else {
            panic!("analyze is background work");
        };
        let r = work.run(&Job::silent());
        s.apply(Command::Finish(Task::Analyze, r)).unwrap();
        s.database().unwrap().pca().kept()
    };
    let k = run(&mut s);
    assert!(k >= 5, "the default keeps {k} components: {:?}", s.log());
    assert!(
        s.log()
            .iter()
            .any(|l| l.text.contains("per-vertex std >= 1 mm")),
        "the log names the rule: {:?}",
        s.log()
    );
    // The thesis's rule is one command away, and on real bodies it keeps overall size alone.
    s.apply(Command::parse("threshold 0.99", &s).unwrap())
        .unwrap();
    assert_eq!(run(&mut s), 1);
}

/// `populace analyze` on the 24 MakeHuman bodies, with the reports `normalize` writes beside
/// them, warns of the components that follow a bone's fitted pose beyond chance: the fingers
/// (the examples do not pose them; the fit turns them by an amount that follows the body's
/// size), and says that no landmark holds them. The samples' leak is a foot's, which has
/// landmarks: check them.
#[test]
fn analyze_names_the_bones_whose_fitted_pose_a_component_follows() {
    let Some((reference, normalized)) = crate::common::normalized_low() else {
        return;
    };
    let mh = makehuman().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let mut models = Vec::new();
    for n in normalized {
        let p = dir.path().join(format!("{}.glb", n.name));
        io::save(&n.model(reference).unwrap(), &p).unwrap();
        models.push(p.display().to_string());
    }
    let reports: Vec<_> = normalized.iter().map(|n| &n.report).collect();
    std::fs::write(
        dir.path().join("report.json"),
        serde_json::to_vec(&serde_json::json!({ "examples": reports })).unwrap(),
    )
    .unwrap();
    let analyze = |models: &[String], reference: &Path| {
        let mut args = vec![
            "analyze".to_string(),
            "--out".into(),
            dir.path().join("db.safetensors").display().to_string(),
            "--reference".into(),
            reference.display().to_string(),
        ];
        args.extend(models.iter().cloned());
        let argv: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = populace(dir.path(), &argv);
        let (stdout, stderr) = text(&o);
        assert!(o.status.success(), "{stderr}");
        stdout
    };
    let out = analyze(&models, &mh.join("reference-low.glb"));
    let warnings: Vec<&str> = out.lines().filter(|l| l.contains("warning")).collect();
    assert!(
        warnings
            .iter()
            .any(|l| l.contains("follows thumb_02_r's fitted pose")
                && l.contains("no landmark holds that bone")),
        "{out}"
    );
    // Without the reports nothing is known of the poses, and nothing is said.
    std::fs::remove_file(dir.path().join("report.json")).unwrap();
    let out = analyze(&models, &mh.join("reference-low.glb"));
    assert!(!out.contains("fitted pose"), "{out}");
    // The samples: a foot, which landmarks hold.
    let samples = crate::common::root().join("samples");
    let reference = samples.join("reference.glb");
    let mut args: Vec<String> = [
        "normalize",
        "--reference",
        reference.to_str().unwrap(),
        "--out",
        "s",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    args.extend((0..12).map(|i| {
        samples
            .join(format!("example_{i:03}.obj"))
            .display()
            .to_string()
    }));
    let argv: Vec<&str> = args.iter().map(String::as_str).collect();
    let o = populace(dir.path(), &argv);
    assert!(o.status.success(), "{:?}", text(&o));
    let models: Vec<String> = (0..12)
        .map(|i| {
            dir.path()
                .join(format!("s/example_{i:03}.glb"))
                .display()
                .to_string()
        })
        .collect();
    let out = analyze(&models, &reference);
    assert!(
        out.lines()
            .any(|l| l.contains("follows foot_r's fitted pose")
                && l.contains("check that bone's landmarks")),
        "{out}"
    );
}
