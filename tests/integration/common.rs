//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The MakeHuman test set, or `None` (after printing why) when it is absent outside CI.
///
/// # Panics
/// With `CI=true` when the folder is missing: CI must test on the real data.
pub fn makehuman() -> Option<PathBuf> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/makehuman");
    if p.join("reference.glb").exists() {
        return Some(p);
    }
    if std::env::var("CI").is_ok_and(|v| v == "true" || v == "1") {
        panic!(
            "CI=true but the MakeHuman set is missing at {}",
            p.display()
        );
    }
    eprintln!(
        "skipped: the MakeHuman set is not at {} (tests on it need ../shared/data)",
        p.display()
    );
    None
}

/// The wider-pose MakeHuman set (`../shared/data/makehuman-wide`), or `None` as
/// [`makehuman`] (which must be there too: its references serve both).
///
/// # Panics
/// With `CI=true` when the folder is missing.
pub fn makehuman_wide() -> Option<PathBuf> {
    makehuman()?;
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/makehuman-wide");
    if p.join("manifest.json").exists() {
        return Some(p);
    }
    if std::env::var("CI").is_ok_and(|v| v == "true" || v == "1") {
        panic!(
            "CI=true but the MakeHuman wide set is missing at {}",
            p.display()
        );
    }
    eprintln!(
        "skipped: the MakeHuman wide set is not at {} (tests on it need ../shared/data)",
        p.display()
    );
    None
}

/// The repository root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `tests/fixtures/NAME`.
pub fn fixture(name: &str) -> PathBuf {
    root().join("tests/fixtures").join(name)
}

/// Runs the built `populace` binary with `args` in `dir`.
pub fn populace(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_populace"))
        .args(args)
        .current_dir(dir)
        .env("NO_COLOR", "1")
        .output()
        .expect("the populace binary runs")
}

/// Stdout and stderr of a run as text.
pub fn text(o: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// Reads `v` lines of an OBJ (for comparing against truth files without the library).
pub fn obj_vertices(path: &Path) -> Vec<[f64; 3]> {
    std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .lines()
        .filter_map(|l| l.strip_prefix("v "))
        .map(|l| {
            let v: Vec<f64> = l.split_whitespace().map(|x| x.parse().unwrap()).collect();
            [v[0], v[1], v[2]]
        })
        .collect()
}

/// Largest distance between corresponding points.
pub fn max_dist(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    assert_eq!(a.len(), b.len(), "vertex counts differ");
    a.iter()
        .zip(b)
        .map(|(p, q)| {
            ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
        })
        .fold(0.0, f64::max)
}

/// The 24 MakeHuman examples normalized with `reference-low.glb`, computed once per test run
/// and shared by the tests that need a real database (normalize, analyze, map, synthesize).
pub fn normalized_low() -> Option<&'static (populace::Model, Vec<populace::fit::Normalized>)> {
    use std::sync::OnceLock;
    static CELL: OnceLock<Option<(populace::Model, Vec<populace::fit::Normalized>)>> =
        OnceLock::new();
    CELL.get_or_init(|| {
        use rayon::prelude::*;
        let mh = makehuman()?;
        let reference = populace::io::load(mh.join("reference-low.glb")).unwrap();
        let out = (0..24)
            .into_par_iter()
            .map(|i| {
                let ex = populace::io::load(mh.join(format!("examples/body_{i:03}.obj"))).unwrap();
                populace::fit::normalize(
                    &reference,
                    &ex,
                    &Default::default(),
                    &populace::job::Job::silent(),
                )
                .unwrap()
            })
            .collect();
        Some((reference, out))
    })
    .as_ref()
}

/// A database of the 24 normalized MakeHuman bodies keeping every component.
pub fn database_low() -> Option<populace::io::db::Database> {
    let (reference, normalized) = normalized_low()?;
    let models: Vec<&[populace::geom::Vec3]> =
        normalized.iter().map(|n| n.rest.as_slice()).collect();
    let cfg = populace::pca::PcaConfig {
        rule: populace::pca::Rule::Energy { threshold: 1.0 },
        ..Default::default()
    };
    let pca = populace::pca::Pca::fit(&models, &cfg, &populace::job::Job::silent()).unwrap();
    let names = normalized.iter().map(|n| n.name.clone()).collect();
    let mut db = populace::io::db::Database::new(pca, names, reference.clone(), None).unwrap();
    let anns: serde_json::Map<String, serde_json::Value> = normalized
        .iter()
        .map(|n| (n.name.clone(), serde_json::json!(n.annotations)))
        .collect();
    db.extensions
        .insert("annotations".into(), serde_json::Value::Object(anns));
    Some(db)
}

/// `populace convert`s each `(file under tests/fixtures/FOLDER, expected message)`: exit code 2,
/// the message and a "what to do" on stderr, and nothing written.
pub fn assert_conversions_refused(folder: &str, table: &[(&str, &str)]) {
    let dir = tempfile::tempdir().unwrap();
    for (file, want) in table {
        let input = fixture(&format!("{folder}/{file}"));
        let output = dir.path().join("out.glb");
        let o = populace(
            dir.path(),
            &["convert", input.to_str().unwrap(), output.to_str().unwrap()],
        );
        let (_, err) = text(&o);
        assert_eq!(o.status.code(), Some(2), "{file}: {err}");
        assert!(err.contains(want), "{file}: expected {want:?} in {err:?}");
        assert!(err.contains("what to do:"), "{file}: no remedy in {err:?}");
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            0,
            "{file}: wrote something"
        );
    }
}
