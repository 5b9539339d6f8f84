//! Synthesis: round trips, animation reuse, exports, batches.

use crate::common::{database_low, populace, text};
use populace::geom::Vec3;
use populace::mapping::store;
use populace::pipeline;
use populace::rig::Pose;

#[test]
fn each_examples_own_coordinates_give_back_its_normalized_model() {
    let Some(db) = database_low() else { return };
    let (_, normalized) = crate::common::normalized_low().unwrap();
    let synth = pipeline::synthesizer(&db).unwrap();
    for (j, n) in normalized.iter().enumerate() {
        let m = synth
            .synthesize(db.pca().example_coords(j), &n.name)
            .unwrap();
        let d = m
            .mesh
            .positions
            .iter()
            .zip(&n.rest)
            .map(|(a, b)| (a - b).norm())
            .fold(0.0, f64::max);
        assert!(d < 1e-6, "{}: {d} m", n.name);
    }
}

/// Largest and smallest edge length ratio (posed / rest) per edge over the walk cycle.
fn walk_stretch(model: &populace::Model) -> Vec<(f64, f64)> {
    let edges = model.mesh.edges();
    let rig = model.rig.as_ref().unwrap();
    let rest = rig.deform(&model.mesh.positions, &Pose::rest(&rig.skeleton));
    let mut out = vec![(1.0f64, 1.0f64); edges.len()];
    for f in 0..24 {
        let posed = model.animated_mesh("walk", f as f64 / 24.0).unwrap();
        for (e, &(a, b)) in edges.iter().enumerate() {
            let r = (posed.positions[a as usize] - posed.positions[b as usize]).norm()
                / (rest[a as usize] - rest[b as usize]).norm().max(1e-12);
            out[e].0 = out[e].0.max(r);
            out[e].1 = out[e].1.min(r);
        }
    }
    out
}

/// The worst edge of `body` under the walk, relative to what the walk does to the same edge
/// of the reference (stretch and shrink each compared with the reference's own).
fn worst_stretch(body: &populace::Model, reference: &[(f64, f64)]) -> f64 {
    walk_stretch(body)
        .iter()
        .zip(reference)
        .map(|(s, r)| (s.0 / r.0).max(r.1 / s.1))
        .fold(0.0, f64::max)
}

#[test]
fn the_reference_walk_plays_on_synthesized_bodies() {
    let Some(db) = database_low() else { return };
    let synth = pipeline::synthesizer(&db).unwrap();
    let reference = walk_stretch(db.reference());
    // 64 draws: the first 8 alone once passed a normalizer whose worst body over 64 was 5x.
    let ys = populace::synth::draw(synth.space().sigma(), 64, &Default::default()).unwrap();
    let mut worst: f64 = 0.0;
    for (i, y) in ys.iter().enumerate() {
        let body = synth.synthesize(y, &format!("b{i}")).unwrap();
        assert_eq!(body.clips.len(), 1);
        worst = worst.max(worst_stretch(&body, &reference));
    }
    eprintln!("worst edge stretch over 64 draws, relative to the reference's own: {worst:.3}x");
    // Measured 1.268x since the reference became a body of the population (2026-12-20; 1.25x
    // bound before, with the bare base mesh as reference): the bound is that figure with a
    // little room, far below the 4-5x of bunched blend regions it is there to catch.
    assert!(worst <= 1.3, "{worst}");
    // The normalized bodies themselves, through their own coordinates. The truth bodies
    // (MakeHuman's own rest meshes) reach 1.355x on the same check, so this bound is looser
    // than the draws': it catches blend regions (armpits) bunched by the normalizer, which
    // reached 4.2x before they were re-shaped after the reference.
    let mut worst_example: f64 = 0.0;
    for j in 0..db.pca().example_count() {
        let body = synth.synthesize(db.pca().example_coords(j), "ex").unwrap();
        worst_example = worst_example.max(worst_stretch(&body, &reference));
    }
    eprintln!("worst edge stretch over the normalized examples: {worst_example:.3}x");
    assert!(worst_example <= 1.5, "{worst_example}");
}

#[test]
fn synthesized_skeletons_follow_the_body() {
    let Some(db) = database_low() else { return };
    let synth = pipeline::synthesizer(&db).unwrap();
    let k = synth.space().dim();
    let mut tall = vec![0.0; k];
    tall[0] = 2.0 * synth.space().sigma()[0];
    let (a, b) = (
        synth.synthesize(&vec![0.0; k], "mean").unwrap(),
        synth.synthesize(&tall, "tall").unwrap(),
    );
    let head = |m: &populace::Model| {
        let sk = &m.rig.as_ref().unwrap().skeleton;
        sk.rest_heads()[sk.find("head").unwrap()]
    };
    let top = |m: &populace::Model| {
        m.mesh
            .positions
            .iter()
            .map(|p| p.y)
            .fold(f64::MIN, f64::max)
    };
    let (dh, dt) = (head(&b).y - head(&a).y, top(&b) - top(&a));
    assert!(dt.abs() > 0.05, "the first component changes size");
    assert!(
        (dh - dt).abs() < 0.3 * dt.abs(),
        "head joint moved {dh} m with the top of the head {dt} m"
    );
    // Rest pose skins to the stored mesh (bind pose = rest pose).
    let rig = b.rig.as_ref().unwrap();
    let rest = rig.deform(&b.mesh.positions, &Pose::rest(&rig.skeleton));
    let d = rest
        .iter()
        .zip(&b.mesh.positions)
        .map(|(p, q): (&Vec3, &Vec3)| (p - q).norm())
        .fold(0.0, f64::max);
    assert!(d < 1e-9, "{d}");
    let _ = store::example_coords(&db);
}

#[test]
fn cli_synthesize_batch_shards_and_resumes() {
    let Some(db) = database_low() else { return };
    let dir = tempfile::tempdir().unwrap();
    let dbp = dir.path().join("mh.safetensors");
    db.save(&dbp).unwrap();
    let d = dbp.to_str().unwrap();
    let o = populace(
        dir.path(),
        &[
            "synthesize",
            "--db",
            d,
            "--param",
            "stature=175",
            "--param",
            "weight=0.6",
            "one.glb",
        ],
    );
    assert!(o.status.success(), "{:?}", text(&o));
    assert!(text(&o).0.contains("stature"));
    let m = populace::io::load(dir.path().join("one.glb")).unwrap();
    assert_eq!(m.rig.as_ref().unwrap().skeleton.bone_count(), 53);
    let o = populace(
        dir.path(),
        &["synthesize", "--db", d, "--shape-space", "space.glb"],
    );
    assert!(o.status.success(), "{:?}", text(&o));
    assert_eq!(
        populace::io::load(dir.path().join("space.glb"))
            .unwrap()
            .morphs
            .len(),
        db.pca().kept()
    );
    // Two shards make the whole batch between them; a re-run keeps what is complete.
    for s in ["0/2", "1/2"] {
        let o = populace(
            dir.path(),
            &[
                "batch",
                "--db",
                d,
                "--out",
                "b",
                "--count",
                "6",
                "--shard",
                s,
                "--no-sheet",
            ],
        );
        assert!(o.status.success(), "{:?}", text(&o));
    }
    let glbs = std::fs::read_dir(dir.path().join("b"))
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .path()
                .extension()
                .is_some_and(|x| x == "glb")
        })
        .count();
    assert_eq!(glbs, 6);
    let o = populace(
        dir.path(),
        &[
            "batch",
            "--db",
            d,
            "--out",
            "b",
            "--count",
            "6",
            "--shard",
            "0/2",
            "--no-sheet",
        ],
    );
    assert!(
        text(&o).0.contains("0 made, 3 already complete"),
        "{:?}",
        text(&o)
    );
    let man: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("b/manifest-0-of-2.json")).unwrap())
            .unwrap();
    assert_eq!(man["members"].as_array().unwrap().len(), 3);
    assert!(
        man["members"][0]["measurements"]["stature"]
            .as_f64()
            .unwrap()
            > 100.0
    );
    // A grid over measurements and annotations, with its contact sheet.
    let o = populace(
        dir.path(),
        &[
            "batch",
            "--db",
            d,
            "--out",
            "g",
            "--param",
            "stature=160..180:20",
            "--param",
            "weight=0.3..0.6:0.3",
        ],
    );
    assert!(o.status.success(), "{:?}", text(&o));
    assert!(dir.path().join("g/stature_180_weight_0.6.glb").exists());
    assert!(dir.path().join("g/sheet.png").exists());
    let o = populace(
        dir.path(),
        &["batch", "--db", d, "--out", "x", "--shard", "2/2"],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).1.contains("--shard 2/2"));
}

/// `--pin` holds what it names and nothing else; a pin that is not a measurement, or that is
/// also requested, is refused with exit 2; a grid's pins are in its manifest.
#[test]
fn cli_pins_hold_only_what_the_user_pins() {
    let Some(db) = database_low() else { return };
    let dir = tempfile::tempdir().unwrap();
    let dbp = dir.path().join("mh.safetensors");
    db.save(&dbp).unwrap();
    let d = dbp.to_str().unwrap();
    let run = |args: &[&str]| populace(dir.path(), args);
    // Nothing pinned: a taller body's waist follows the data (it moves).
    let free = run(&[
        "synthesize",
        "--db",
        d,
        "--param",
        "stature=185",
        "free.glb",
    ]);
    let (out, err) = text(&free);
    assert!(free.status.success(), "{out}{err}");
    assert!(!out.contains("pinned at"), "{out}");
    // The waist pinned: held within 2 mm.
    let held = run(&[
        "synthesize",
        "--db",
        d,
        "--param",
        "stature=185",
        "--pin",
        "waist",
        "held.glb",
    ]);
    let (out, err) = text(&held);
    assert!(held.status.success(), "{out}{err}");
    let line = out
        .lines()
        .find(|l| l.contains("waist") && l.contains("pinned at"))
        .unwrap();
    let nums: Vec<f64> = line
        .split(|c: char| !(c.is_ascii_digit() || c == '.'))
        .filter_map(|t| t.parse().ok())
        .collect();
    assert!((nums[0] - nums[1]).abs() <= 0.2, "{line}");
    for (bad, want) in [
        (&["--pin", "hat"][..], "not a measurement"),
        (&["--pin", "stature"][..], "either moved to a value or held"),
    ] {
        let mut a = vec!["synthesize", "--db", d, "--param", "stature=185"];
        a.extend_from_slice(bad);
        a.push("x.glb");
        let o = run(&a);
        let (_, err) = text(&o);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains(want), "{err}");
    }
    assert!(!dir.path().join("x.glb").exists());
    let grid = run(&[
        "batch",
        "--db",
        d,
        "--out",
        "g",
        "--param",
        "stature=160..180:20",
        "--pin",
        "hips",
        "--no-sheet",
    ]);
    assert!(grid.status.success(), "{:?}", text(&grid));
    let man: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("g/manifest.json")).unwrap())
            .unwrap();
    assert_eq!(man["spec"]["pins"][0], "hips");
    assert_eq!(man["members"].as_array().unwrap().len(), 2);
}

/// `tests/fixtures/bad/batch/`: specs that make nothing or too much, each refused with exit 2
/// and its message before the database is read (the database named does not exist).
const BAD_SPECS: &[(&str, &str)] = &[
    (
        "step_zero.json",
        "step_zero.json (at /ranges/0/step): the step of \"stature\" is 0; a range needs a step > 0",
    ),
    (
        "end_below_start.json",
        "end_below_start.json (at /ranges/0/end): the range of \"stature\" ends (150) below its start (190)",
    ),
    (
        "tiny_step.json",
        "bodies (limit 100000)\n  what to do: check the counts and steps (a step of 1e-10 makes billions); to make that many, raise the cap with --max-bodies",
    ),
    (
        "empty_list.json",
        "empty_list.json (at /members): the batch is empty: the list has no members",
    ),
    (
        "zero_count.json",
        "zero_count.json (at /count): the batch is empty: count is 0",
    ),
];

#[test]
fn cli_batch_refuses_unusable_specs_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let run = |args: &[&str]| {
        let t = std::time::Instant::now();
        let mut a = vec!["batch", "--db", "missing.safetensors", "--out", "o"];
        a.extend_from_slice(args);
        let o = populace(dir.path(), &a);
        assert!(t.elapsed() < std::time::Duration::from_secs(20), "{args:?}");
        o
    };
    let folder = crate::common::fixture("bad/batch");
    for (file, want) in BAD_SPECS {
        let o = run(&["--spec", folder.join(file).to_str().unwrap()]);
        let (_, err) = text(&o);
        assert_eq!(o.status.code(), Some(2), "{file}: {err}");
        assert!(err.contains(want), "{file}: expected {want:?} in {err:?}");
    }
    for e in std::fs::read_dir(&folder).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().to_string();
        assert!(
            BAD_SPECS.iter().any(|(f, _)| *f == name) || name == "unknown_name.json",
            "fixture {name} has no asserted message"
        );
    }
    for (args, want) in [
        (
            &["--param", "stature=150..190:0"][..],
            "--param stature=150..190:0: the step of \"stature\" is 0; a range needs a step > 0",
        ),
        (
            &["--param", "stature=150..190:1e-10"][..],
            "batch: the spec makes 4000000000",
        ),
        (
            &["--param", "stature=150..190:1", "--max-bodies", "10"][..],
            "batch: the spec makes 41 bodies (limit 10)",
        ),
        (&["--count", "0"][..], "--count 0: the batch is empty"),
    ] {
        let o = run(args);
        let (_, err) = text(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: expected {want:?} in {err:?}");
    }
    assert!(!dir.path().join("o").exists());
    // A name the database does not know is refused before anything is made.
    let Some(db) = database_low() else { return };
    let dbp = dir.path().join("mh.safetensors");
    db.save(&dbp).unwrap();
    let d = dbp.to_str().unwrap();
    for args in [
        &["--spec", folder.join("unknown_name.json").to_str().unwrap()][..],
        &["--param", "hat=1..2:1"][..],
    ] {
        let mut a = vec!["batch", "--db", d, "--out", "o"];
        a.extend_from_slice(args);
        let o = populace(dir.path(), &a);
        let (_, err) = text(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains(
                "parameter \"hat\": is neither a measurement nor an annotation of this database"
            ) || err.contains(
                "--param hat: is neither a measurement nor an annotation of this database"
            ),
            "{args:?}: {err}"
        );
        assert!(err.contains("use one of: stature"), "{err}");
    }
    assert!(!dir.path().join("o").exists());
}
