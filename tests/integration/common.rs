//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Where the shared data is: `../shared/data` beside the checkout, or `POPULACE_SHARED_DATA`
/// (which the skip-report test points at an empty folder).
fn shared_data() -> PathBuf {
    std::env::var_os("POPULACE_SHARED_DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data"))
}

fn in_ci() -> bool {
    std::env::var("CI").is_ok_and(|v| v == "true" || v == "1")
}

/// Tests that skipped for want of data (by thread name, which libtest sets to the test's).
static SKIPPED: std::sync::Mutex<std::collections::BTreeSet<String>> =
    std::sync::Mutex::new(std::collections::BTreeSet::new());

/// Prints, when the test binary exits, how many tests skipped and where the data goes: a
/// passing test's own output is captured, so without this a run without `../shared` would
/// look whole.
extern "C" fn report_skips() {
    let n = SKIPPED.lock().map_or(0, |s| s.len());
    if n == 0 {
        return;
    }
    let msg = format!(
        "\nnote: {n} test(s) skipped because the MakeHuman test data is missing: put it at {} \
         (../shared/data/makehuman and makehuman-wide beside the checkout; see README.md). The \
         suite did not run whole; with CI=true these tests fail instead.\n",
        shared_data().display()
    );
    // SAFETY: write(2) on the process's stderr with a valid buffer; at exit std's handles may
    // be gone, the file descriptor is not.
    unsafe {
        libc::write(2, msg.as_ptr().cast(), msg.len());
    }
}

/// Records that the running test skipped for want of `what` at `path` (fails it under CI).
fn skip(what: &str, path: &Path) {
    if in_ci() {
        panic!("CI=true but {what} is missing at {}", path.display());
    }
    eprintln!(
        "skipped: {what} is not at {} (tests on it need ../shared/data)",
        path.display()
    );
    static ONCE: std::sync::Once = std::sync::Once::new();
    // SAFETY: registers a plain extern "C" function once.
    ONCE.call_once(|| unsafe {
        libc::atexit(report_skips);
    });
    let name = std::thread::current()
        .name()
        .unwrap_or("unnamed")
        .to_string();
    if let Ok(mut s) = SKIPPED.lock() {
        s.insert(name);
    }
}

/// The MakeHuman test set, or `None` (after recording why) when it is absent outside CI.
///
/// # Panics
/// With `CI=true` when the folder is missing: CI must test on the real data.
pub fn makehuman() -> Option<PathBuf> {
    let p = shared_data().join("makehuman");
    if p.join("reference.glb").exists() {
        return Some(p);
    }
    skip("the MakeHuman set", &p);
    None
}

/// The wider-pose MakeHuman set (`../shared/data/makehuman-wide`), or `None` as
/// [`makehuman`] (which must be there too: its references serve both).
///
/// # Panics
/// With `CI=true` when the folder is missing.
pub fn makehuman_wide() -> Option<PathBuf> {
    makehuman()?;
    let p = shared_data().join("makehuman-wide");
    if p.join("manifest.json").exists() {
        return Some(p);
    }
    skip("the MakeHuman wide set", &p);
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
