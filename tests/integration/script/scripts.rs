//! Every script in `scripts/`, through the binary, on the built-in samples and (where the
//! data is present) on the MakeHuman database.

use super::{sample_db, sample_dir};
use crate::common::{database_low, makehuman, populace, root, text};
use std::path::Path;

/// Runs `scripts/NAME.rhai` from the repository root with `dir` allowed; stdout.
fn run(name: &str, dir: &Path, args: &[&str]) -> String {
    let script = format!("scripts/{name}.rhai");
    let samples = sample_dir().to_str().unwrap();
    let mut all = vec![
        "run",
        "--allow-path",
        dir.to_str().unwrap(),
        "--allow-path",
        samples,
        script.as_str(),
        "--",
    ];
    all.extend_from_slice(args);
    let o = populace(&root(), &all);
    let (so, se) = text(&o);
    assert!(o.status.success(), "{script} failed:\n{so}\n{se}");
    so
}

fn csv(path: &Path) -> Vec<Vec<String>> {
    std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect()
}

#[test]
fn every_script_has_a_test() {
    for e in std::fs::read_dir(root().join("scripts")).unwrap() {
        let name = e
            .unwrap()
            .file_name()
            .to_string_lossy()
            .replace(".rhai", "");
        // Scripts run through `run("NAME", ..)` here, the demo through `sample_db`.
        let tests = [include_str!("scripts.rs"), include_str!("../script.rs")].concat();
        let called =
            tests.contains(&format!("\"{name}\",")) || tests.contains(&format!("run(\"{name}\""));
        assert!(
            called || tests.contains(&format!("\"scripts/{name}.rhai\"")),
            "scripts/{name}.rhai has no test"
        );
    }
}

#[test]
fn demo_pipeline_on_the_samples() {
    let (db, out) = sample_db();
    let db = populace::io::db::Database::load(db).unwrap();
    assert_eq!(db.names().len(), 12);
    for f in [
        "tall.glb",
        "short.glb",
        "fuller.glb",
        "energy.png",
        "tall.png",
        "sheet.png",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    let tall = populace::measure::measure_model(
        &populace::io::load(out.join("tall.glb")).unwrap(),
        &populace::measure::standard(),
    )
    .unwrap();
    let short = populace::measure::measure_model(
        &populace::io::load(out.join("short.glb")).unwrap(),
        &populace::measure::standard(),
    )
    .unwrap();
    assert!(tall.get("stature").unwrap() > short.get("stature").unwrap() + 15.0);
}

fn random_batch(db: &Path, dir: &Path) {
    let out = dir.join("batch");
    let so = run(
        "random_batch",
        dir,
        &[db.to_str().unwrap(), out.to_str().unwrap(), "100", "3"],
    );
    assert!(so.contains("wrote 100 bodies"), "{so}");
    let rows = csv(&out.join("manifest.csv"));
    assert_eq!(rows.len(), 100);
    assert_eq!(rows[99][0], "body_0099");
    let statures: Vec<f64> = rows.iter().map(|r| r[1].parse().unwrap()).collect();
    let spread = statures.iter().cloned().fold(f64::MIN, f64::max)
        - statures.iter().cloned().fold(f64::MAX, f64::min);
    assert!(spread > 5.0, "a random batch varies ({spread} cm)");
    let m = populace::io::load(out.join("body_0042.glb")).unwrap();
    assert!(m.rig.is_some() && !m.clips.is_empty());
    assert!(out.join("sheet.png").exists());
}

/// After `random_batch` (100 bodies, seed 3): the loop gives the same first bodies.
fn loop_batch(dir: &Path, db: &Path) {
    let out = dir.join("loop");
    let so = run(
        "loop_batch",
        dir,
        &[db.to_str().unwrap(), out.to_str().unwrap(), "5", "3"],
    );
    assert!(so.contains("wrote 5 bodies"), "{so}");
    let rows = csv(&out.join("manifest.csv"));
    assert_eq!(rows, csv(&dir.join("batch/manifest.csv"))[..5].to_vec());
    let a = populace::io::load(out.join("body_0004.glb")).unwrap();
    let b = populace::io::load(dir.join("batch/body_0004.glb")).unwrap();
    assert_eq!(a.mesh.positions, b.mesh.positions);
    assert!(a.rig.is_some());
}

fn grid(db: &Path, dir: &Path) {
    let out = dir.join("grid");
    run("grid", dir, &[db.to_str().unwrap(), out.to_str().unwrap()]);
    let rows = csv(&out.join("grid.csv"));
    assert_eq!(rows.len(), 9);
    // Rows go stature-major. Bodies reach their stature within 1.5 cm, but for at most one
    // (short and heavy pull against each other in a small database): that one is flagged
    // not converged and still comes within 3 cm. A higher weight gives a heavier body at the
    // same stature.
    let mut off = 0;
    for r in &rows {
        let (t, s): (f64, f64) = (r[1].parse().unwrap(), r[2].parse().unwrap());
        if (t - s).abs() >= 1.5 {
            off += 1;
            assert!(r[6] == "false" && (t - s).abs() < 3.0, "{r:?}");
        }
    }
    assert!(off <= 1, "{rows:?}");
    for row in rows.chunks(3) {
        let mass: Vec<f64> = row.iter().map(|r| r[4].parse().unwrap()).collect();
        assert!(mass[0] < mass[1] && mass[1] < mass[2], "{row:?}");
    }
}

fn ga_study(db: &Path, dir: &Path, generations: &str) {
    let out = dir.join("ga");
    run(
        "ga_study",
        dir,
        &[
            db.to_str().unwrap(),
            out.to_str().unwrap(),
            "stature",
            generations,
        ],
    );
    let n: usize = generations.parse().unwrap();
    let rows = csv(&out.join("ga.csv"));
    assert_eq!(rows.len(), 4 * n);
    for run in rows.chunks(n) {
        let f: Vec<f64> = run.iter().map(|r| r[3].parse().unwrap()).collect();
        assert!(
            f.windows(2).all(|w| w[1] <= w[0]),
            "elitism: best fitness never rises {f:?}"
        );
    }
    let summary = csv(&out.join("ga_summary.csv"));
    for s in &summary {
        let (start, target, reached): (f64, f64, f64) = (
            s[2].parse().unwrap(),
            s[3].parse().unwrap(),
            s[4].parse().unwrap(),
        );
        assert!(
            (reached - target).abs() < (target - start).abs(),
            "the GA moves towards the target {s:?}"
        );
    }
    let saved = populace::io::db::Database::load(out.join("ga.db")).unwrap();
    let maps = populace::mapping::store::Mappings::load(&saved)
        .unwrap()
        .unwrap();
    assert!(maps.ga.contains_key("stature"));
    assert!(out.join("ga.png").exists());
}

#[test]
fn random_batch_grid_and_ga_on_the_samples() {
    let dir = tempfile::tempdir().unwrap();
    let (db, _) = sample_db();
    random_batch(db, dir.path());
    loop_batch(dir.path(), db);
    grid(db, dir.path());
    ga_study(db, dir.path(), "8");
}

#[test]
fn expansion_check_tells_new_bodies_from_known_ones() {
    let dir = tempfile::tempdir().unwrap();
    let (db, _) = sample_db();
    // Samples 12 and 13 of the same generator are new; sample 0 is in the database.
    let more = dir.path().join("more");
    let o = populace(
        dir.path(),
        &["samples", "--out", more.to_str().unwrap(), "--count", "14"],
    );
    assert!(o.status.success());
    let out = dir.path().join("exp");
    let so = run(
        "expansion",
        dir.path(),
        &[
            db.to_str().unwrap(),
            "samples/reference.glb",
            out.to_str().unwrap(),
            "samples/example_000.obj",
            more.join("example_012.obj").to_str().unwrap(),
            more.join("example_013.obj").to_str().unwrap(),
        ],
    );
    assert!(so.contains("of 3 new models should be added"), "{so}");
    let rows = csv(&out.join("expansion.csv"));
    let mean: Vec<f64> = rows.iter().map(|r| r[1].parse().unwrap()).collect();
    assert!(
        mean[1] > mean[0] && mean[2] > mean[0],
        "new bodies are explained worse: {mean:?}"
    );
}

#[test]
fn scripts_on_the_makehuman_database() {
    let Some(mh) = makehuman() else { return };
    let Some(db) = database_low() else { return };
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("mh.db");
    db.save(&path).unwrap();
    random_batch(&path, dir.path());
    grid(&path, dir.path());
    ga_study(&path, dir.path(), "5");
    // Expansion: a database of 20 bodies (with its measured quality, hence a growth
    // threshold) against one body it holds and three it has not seen.
    let (reference, normalized) = crate::common::normalized_low().unwrap();
    let models: Vec<populace::Model> = normalized[..20]
        .iter()
        .map(|n| n.model(reference).unwrap())
        .collect();
    let cfg = populace::pipeline::AnalyzeConfig {
        draws: 50,
        ..Default::default()
    };
    let db20 = populace::pipeline::analyze(&models, reference, &cfg, &populace::job::Job::silent())
        .unwrap();
    let path20 = dir.path().join("mh20.db");
    db20.save(&path20).unwrap();
    let out = dir.path().join("exp");
    let mut args: Vec<String> = vec![
        path20.display().to_string(),
        mh.join("reference-low.glb").display().to_string(),
        out.display().to_string(),
    ];
    args.extend([0, 21, 22, 23].iter().map(|i| {
        mh.join(format!("examples/body_{i:03}.obj"))
            .display()
            .to_string()
    }));
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    let mhs = mh.to_str().unwrap();
    let all = [
        &[
            "run",
            "--allow-path",
            dir.path().to_str().unwrap(),
            "--allow-path",
            mhs,
            "scripts/expansion.rhai",
            "--",
        ],
        &refs[..],
    ]
    .concat();
    let o = populace(&root(), &all);
    let (so, se) = text(&o);
    assert!(o.status.success(), "{so}\n{se}");
    let rows = csv(&out.join("expansion.csv"));
    let mean: Vec<f64> = rows.iter().map(|r| r[1].parse().unwrap()).collect();
    assert!(
        mean[1..].iter().all(|m| *m > mean[0]),
        "unseen bodies are explained worse than a known one: {mean:?}"
    );
}

#[test]
fn landmark_folder_learns_from_the_annotated_models() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("in");
    std::fs::create_dir(&input).unwrap();
    let samples = root().join("samples");
    for i in 0..4 {
        let name = format!("example_{i:03}");
        std::fs::copy(
            samples.join(format!("{name}.obj")),
            input.join(format!("{name}.obj")),
        )
        .unwrap();
        // Two annotated, two bare.
        if i >= 2 {
            std::fs::copy(
                samples.join(format!("{name}.landmarks.json")),
                input.join(format!("{name}.landmarks.json")),
            )
            .unwrap();
        }
    }
    let out = dir.path().join("out");
    let so = run(
        "landmark_folder",
        dir.path(),
        &[input.to_str().unwrap(), out.to_str().unwrap()],
    );
    assert!(
        so.contains("2 models placed, learned from 2 annotated"),
        "{so}"
    );
    // Quoted fields (the convention and the flags hold commas).
    let table = std::fs::read_to_string(out.join("landmarks.csv")).unwrap();
    let rows: Vec<&str> = table.lines().skip(1).collect();
    assert_eq!(rows.len(), 2, "{table}");
    assert!(
        rows[0].starts_with("example_000,\"2 bodies: example_002, example_003\","),
        "{table}"
    );
    for i in 0..2 {
        let m = populace::io::load(out.join(format!("example_{i:03}.obj"))).unwrap();
        let lm = m.landmarks.expect("the sidecar is written");
        assert!(lm.missing_standard().is_empty());
        assert_eq!(lm.extra["automatic"]["method"], "detected");
    }
    assert!(
        !out.join("example_002.obj").exists(),
        "annotated ones are left alone"
    );
}
