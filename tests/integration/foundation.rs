//! The foundation: formats, posing, round trips, bad input.

use crate::common::{fixture, makehuman, max_dist, obj_vertices, populace, text};
use populace::io;
use populace::rig::Pose;

#[test]
fn references_load_with_53_joints_and_walk() {
    let Some(mh) = makehuman() else { return };
    for name in ["reference.glb", "reference-low.glb"] {
        let m = io::load(mh.join(name)).unwrap();
        let rig = m.rig.as_ref().expect("rigged");
        assert_eq!(rig.skeleton.bone_count(), 53, "{name}");
        let walk = m.clip("walk").expect("walk clip");
        assert!((walk.duration() - 1.0).abs() < 1e-6);
        assert!(m.landmarks.is_some(), "{name} has its sidecar");
        assert!(m.mesh.validate().is_clean());
    }
}

#[test]
fn posing_matches_the_independent_truth() {
    let Some(mh) = makehuman() else { return };
    for (glb, truth) in [
        ("reference-low.glb", "truth/reference-low.walk-0.25.obj"),
        ("reference.glb", "truth/reference.walk-0.25.obj"),
    ] {
        let m = io::load(mh.join(glb)).unwrap();
        let posed = m.animated_mesh("walk", 0.25).unwrap();
        let got: Vec<[f64; 3]> = posed.positions.iter().map(|p| [p.x, p.y, p.z]).collect();
        let want = obj_vertices(&mh.join(truth));
        let d = max_dist(&got, &want);
        assert!(d < 1e-4, "{glb}: max vertex distance {d} m");
    }
}

#[test]
fn every_makehuman_file_reads() {
    let Some(mh) = makehuman() else { return };
    let mut n = 0;
    for dir in ["examples", "examples-low", "truth", "."] {
        for e in std::fs::read_dir(mh.join(dir)).unwrap() {
            let p = e.unwrap().path();
            let name = p.to_string_lossy().to_string();
            if name.ends_with(".landmarks.json") {
                io::sidecar::read(&p).unwrap();
                n += 1;
            } else if name.ends_with(".obj") || name.ends_with(".glb") {
                let m = io::load(&p).unwrap_or_else(|e| panic!("{e}"));
                assert!(m.mesh.validate().is_usable());
                n += 1;
            }
        }
    }
    assert!(n >= 48 * 2 + 50, "read {n} files");
}

#[test]
fn obj_round_trip_keeps_positions_faces_groups() {
    let Some(mh) = makehuman() else { return };
    let src = mh.join("examples/body_003.obj");
    let m = io::load(&src).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("rt.obj");
    io::save(&m, &out).unwrap();
    let back = io::load(&out).unwrap();
    assert_eq!(back.mesh.polygons, m.mesh.polygons);
    assert_eq!(back.mesh.triangles, m.mesh.triangles);
    let d = back
        .mesh
        .positions
        .iter()
        .zip(&m.mesh.positions)
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, f64::max);
    assert!(d < 1e-6, "max position change {d}");
    assert_eq!(back.landmarks, m.landmarks, "the sidecar is written beside");
}

#[test]
fn glb_round_trip_keeps_mesh_skin_and_clips() {
    let Some(mh) = makehuman() else { return };
    let m = io::load(mh.join("reference-low.glb")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("rt.glb");
    io::save(&m, &out).unwrap();
    let back = io::load(&out).unwrap();
    assert_eq!(back.mesh.triangles, m.mesh.triangles);
    let d = back
        .mesh
        .positions
        .iter()
        .zip(&m.mesh.positions)
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, f64::max);
    assert!(d < 1e-6, "positions moved {d}");
    let (ra, rb) = (m.rig.as_ref().unwrap(), back.rig.as_ref().unwrap());
    assert_eq!(ra.skeleton.bones().len(), rb.skeleton.bones().len());
    for (a, b) in ra.skeleton.bones().iter().zip(rb.skeleton.bones()) {
        assert_eq!(a.name, b.name);
        assert_eq!(a.parent, b.parent);
    }
    for v in 0..m.mesh.vertex_count() {
        let (ja, wa) = ra.skin.influences(v);
        let (jb, wb) = rb.skin.influences(v);
        assert_eq!(ja, jb, "vertex {v} joints");
        for (x, y) in wa.iter().zip(wb) {
            assert!((x - y).abs() < 1e-6);
        }
    }
    assert_eq!(back.clips.len(), 1);
    let (pa, pb) = (
        m.animated_mesh("walk", 0.4).unwrap(),
        back.animated_mesh("walk", 0.4).unwrap(),
    );
    let d = pa
        .positions
        .iter()
        .zip(&pb.positions)
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, f64::max);
    assert!(d < 1e-5, "posed meshes differ by {d}");
    // Pose is deterministic: rest pose skins to the stored mesh.
    let rest = back.posed_mesh(&Pose::rest(&rb.skeleton)).unwrap();
    let d = rest
        .positions
        .iter()
        .zip(&back.mesh.positions)
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, f64::max);
    assert!(d < 1e-5, "rest pose moves vertices by {d}");
}

/// Every file in tests/fixtures/bad with the message it must produce.
const BAD: &[(&str, &str)] = &[
    ("empty.obj", "empty.obj: the file is empty"),
    (
        "face_out_of_range.obj",
        "face_out_of_range.obj:5: face index 7 is out of range: the file has 3 vertices",
    ),
    (
        "nan_coordinate.obj",
        "nan_coordinate.obj:2: coordinate \"nan\" is not finite",
    ),
    (
        "non_numeric.obj",
        "non_numeric.obj:2: coordinate \"0,5\" is not a number",
    ),
    (
        "truncated.glb",
        "truncated.glb (byte 30000): truncated GLB: the header declares",
    ),
    (
        "no_mesh.gltf",
        "no_mesh.gltf (at /nodes): the file has no mesh",
    ),
    (
        "morph_count.gltf",
        "morph_count.gltf (accessor 1): morph target 0 moves 3 vertices but the primitive has 4",
    ),
    (
        "zero_weights.gltf",
        "(at /meshes/0/primitives/0/attributes/WEIGHTS_0): the skin weights of vertex 2 are all zero",
    ),
    (
        "landmark_vertex_range.obj",
        "landmark_vertex_range.landmarks.json (at /landmarks/l_toe/vertex): vertex 17 is beyond the mesh's 4 vertices",
    ),
    (
        "contour_too_small.obj",
        "contour_too_small.landmarks.json (at /contours/waist): contour \"waist\" has 2 members; a contour needs at least 3",
    ),
    (
        "unknown_format.obj",
        "unknown_format.landmarks.json (at /format): unknown landmarks format version \"landmarks/7\"",
    ),
];

#[test]
fn bad_inputs_fail_clearly_and_write_nothing() {
    crate::common::assert_conversions_refused("bad", BAD);
    let dir = tempfile::tempdir().unwrap();
    let o = populace(dir.path(), &["inspect", "no/such/model.obj"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o).1.contains("no/such/model.obj: No such file"),
        "{:?}",
        text(&o).1
    );
    // Every fixture in the folder is covered above.
    for e in std::fs::read_dir(fixture("bad")).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().to_string();
        let model = name.ends_with(".obj") || name.ends_with(".glb") || name.ends_with(".gltf");
        if model && name != "eight_influences.gltf" {
            assert!(
                BAD.iter().any(|(f, _)| *f == name),
                "fixture {name} has no asserted message"
            );
        }
    }
}

/// An OS error is printed once where the whole chain is shown (the failures of `normalize`),
/// and a failed read exits 2 like every refusal.
#[test]
fn an_io_error_is_reported_once_and_exits_2() {
    let dir = tempfile::tempdir().unwrap();
    let reference = crate::common::root().join("samples/reference.glb");
    let o = populace(
        dir.path(),
        &[
            "normalize",
            "--reference",
            reference.to_str().unwrap(),
            "--out",
            "n",
            "missing.obj",
        ],
    );
    let (out, err) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{out}{err}");
    assert!(
        out.contains("FAILED missing.obj: missing.obj: No such file or directory"),
        "{out}"
    );
    assert_eq!(out.matches("No such file").count(), 1, "{out}");
    assert!(err.contains("normalize: 1 of 1 examples failed"), "{err}");
}

#[test]
fn more_than_four_influences_are_kept_renormalized_and_reported() {
    let m = io::load(fixture("bad/eight_influences.gltf")).unwrap();
    let rig = m.rig.as_ref().unwrap();
    let (j, w) = rig.skin.influences(0);
    assert_eq!(j.len(), 8);
    assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    assert!(
        m.notes
            .iter()
            .any(|n| n.contains("4 vertices have more than 4 influences")
                && n.contains("4 renormalized")),
        "{:?}",
        m.notes
    );
    let dir = tempfile::tempdir().unwrap();
    let o = populace(
        dir.path(),
        &[
            "inspect",
            fixture("bad/eight_influences.gltf").to_str().unwrap(),
        ],
    );
    assert_eq!(o.status.code(), Some(0));
    assert!(text(&o).0.contains("more than 4 influences"));
}

#[test]
fn cli_inspect_convert_pose() {
    let Some(mh) = makehuman() else { return };
    let dir = tempfile::tempdir().unwrap();
    let refl = mh.join("reference-low.glb");
    let r = refl.to_str().unwrap();
    let o = populace(dir.path(), &["inspect", r, "--json"]);
    assert!(o.status.success());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["vertices"], 1229);
    assert_eq!(v["skeleton"].as_array().unwrap().len(), 53);
    assert_eq!(v["clips"][0]["name"], "walk");
    assert_eq!(v["validation"]["out_of_range"], 0);
    let o = populace(dir.path(), &["inspect", r]);
    let out = text(&o).0;
    assert!(
        out.contains("53 bones")
            && out.contains("clip        walk")
            && out.contains("22 landmarks"),
        "{out}"
    );
    for ext in ["obj", "glb", "x3d"] {
        let f = format!("posed.{ext}");
        let o = populace(
            dir.path(),
            &["pose", r, "--clip", "walk", "--time", "0.25", &f],
        );
        assert!(o.status.success(), "{:?}", text(&o));
        assert!(dir.path().join(&f).exists());
    }
    let got = obj_vertices(&dir.path().join("posed.obj"));
    let want = obj_vertices(&mh.join("truth/reference-low.walk-0.25.obj"));
    assert!(max_dist(&got, &want) < 1e-4);
    let x3d = std::fs::read_to_string(dir.path().join("posed.x3d")).unwrap();
    assert!(x3d.contains("<IndexedFaceSet") && x3d.trim_end().ends_with("</X3D>"));
    let o = populace(dir.path(), &["pose", r, "--clip", "run", "x.obj"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).1.contains("available clips: walk"));
}

/// Without the shared data, a run of the suite passes but ends by saying how many tests
/// skipped and where the data goes (a passing test's own output is captured, so without the
/// note the run would look whole); with `CI=true` the same tests fail.
#[test]
fn a_run_without_the_data_ends_by_counting_the_skipped_tests() {
    if std::env::var_os("POPULACE_SHARED_DATA").is_some() {
        return; // the inner run below: not again
    }
    let empty = tempfile::tempdir().unwrap();
    let run = |ci: bool| {
        let mut c = std::process::Command::new(std::env::current_exe().unwrap());
        c.args([
            "--exact",
            "foundation::references_load_with_53_joints_and_walk",
            "pca::eigenvalues_match_numpy_on_the_truth_bodies",
            "--test-threads",
            "1",
        ])
        .env("POPULACE_SHARED_DATA", empty.path())
        .env_remove("CI");
        if ci {
            c.env("CI", "true");
        }
        c.output().unwrap()
    };
    let o = run(false);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{out}\n{err}");
    assert!(out.contains("2 passed"), "{out}");
    assert!(
        err.contains("note: 2 test(s) skipped because the MakeHuman test data is missing")
            && err.contains(&empty.path().display().to_string()),
        "{err}"
    );
    let o = run(true);
    let (out, err) = text(&o);
    assert!(!o.status.success(), "{out}\n{err}");
    assert!(
        out.contains("CI=true but the MakeHuman set is missing"),
        "{out}"
    );
    assert!(!err.contains("skipped because"), "{err}");
}
