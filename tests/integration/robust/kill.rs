//! Crash-safe writes: `populace batch` and a database save killed with SIGKILL mid-run leave
//! only whole outputs, and a re-run completes the batch.

use crate::common::{populace, root, text};
use populace::io::db::Database;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// A small database of the built-in reference posed at three times of its walk.
fn small_db(dir: &Path) -> PathBuf {
    let reference = root().join("samples/reference.glb");
    let r = reference.to_str().unwrap();
    let mut models = Vec::new();
    for t in ["0", "0.3", "0.6"] {
        let out = format!("walk{t}.glb");
        let o = populace(dir, &["pose", r, &out, "--time", t]);
        assert!(o.status.success(), "{}", text(&o).1);
        models.push(out);
    }
    let mut args = vec!["analyze", "--reference", r, "--out", "db.safetensors"];
    args.extend(models.iter().map(String::as_str));
    let o = populace(dir, &args);
    assert!(o.status.success(), "{}", text(&o).1);
    dir.join("db.safetensors")
}

fn spawn(dir: &Path, args: &[&str]) -> std::process::Child {
    Command::new(env!("CARGO_BIN_EXE_populace"))
        .args(args)
        .current_dir(dir)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap()
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

const BODIES: usize = 300;

#[test]
fn a_batch_killed_mid_run_resumes_with_every_output_whole() {
    let dir = tempfile::tempdir().unwrap();
    let db = small_db(dir.path());
    let out = dir.path().join("out");
    let count = BODIES.to_string();
    let args = [
        "batch",
        "--db",
        db.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--count",
        &count,
        "--no-sheet",
    ];
    let mut child = spawn(dir.path(), &args);
    // Kill once a tenth of the bodies are written, while the rest are being made.
    let start = Instant::now();
    loop {
        let made = std::fs::read_dir(&out)
            .map(|d| {
                d.filter(|e| {
                    e.as_ref()
                        .unwrap()
                        .file_name()
                        .to_string_lossy()
                        .ends_with(".glb")
                })
                .count()
            })
            .unwrap_or(0);
        if made >= BODIES / 10 {
            break;
        }
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "the batch made {made} bodies in 2 min"
        );
        assert!(
            child.try_wait().unwrap().is_none(),
            "the batch ended before it was killed"
        );
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().unwrap(); // SIGKILL
    let status = child.wait().unwrap();
    assert_eq!(
        std::os::unix::process::ExitStatusExt::signal(&status),
        Some(9)
    );

    // What the kill left: whole bodies, each with its landmarks; temporary files are hidden.
    let left = names(&out);
    let bodies: Vec<&String> = left
        .iter()
        .filter(|n| n.ends_with(".glb") && !n.starts_with('.'))
        .collect();
    assert!(
        !bodies.is_empty() && bodies.len() < BODIES,
        "{} bodies",
        bodies.len()
    );
    for b in &bodies {
        let m =
            populace::io::load(out.join(b)).unwrap_or_else(|e| panic!("{b} after the kill: {e}"));
        assert!(m.rig.is_some() && m.landmarks.is_some(), "{b}");
    }
    for n in &left {
        let hidden_temp = n.starts_with('.') && n.contains(".tmp");
        let output =
            n.starts_with("body_") && (n.ends_with(".glb") || n.ends_with(".landmarks.json"));
        assert!(hidden_temp || output, "unexpected file {n} after the kill");
    }
    let temps_after_kill = left.iter().filter(|n| n.starts_with('.')).count();
    eprintln!(
        "killed after {} of {BODIES} bodies; {temps_after_kill} temporary files left",
        bodies.len()
    );

    // The re-run keeps what is whole, makes the rest, and the folder is complete.
    let o = populace(dir.path(), &args);
    let (stdout, stderr) = text(&o);
    assert!(o.status.success(), "{stderr}");
    let kept = bodies.len();
    assert!(
        stdout.contains(&format!(
            "{} made, {kept} already complete, 0 failed",
            BODIES - kept
        )),
        "{stdout}"
    );
    let all = names(&out);
    for i in 0..BODIES {
        let b = format!("body_{i:04}.glb");
        let m = populace::io::load(out.join(&b)).unwrap_or_else(|e| panic!("{b}: {e}"));
        assert!(m.rig.is_some() && m.landmarks.is_some(), "{b}");
    }
    assert!(
        all.iter().all(|n| !n.starts_with('.')),
        "temporary files left: {all:?}"
    );
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(manifest["members"].as_array().unwrap().len(), BODIES);
}

#[test]
fn a_database_save_killed_at_any_moment_leaves_a_loadable_database() {
    let dir = tempfile::tempdir().unwrap();
    let db = small_db(dir.path());
    let d = db.to_str().unwrap();
    let before = std::fs::read(&db).unwrap();
    let (mut old, mut new) = (0, 0);
    // How long a whole `map --db` (which rewrites the database with its mappings) takes here.
    let t0 = Instant::now();
    let whole = spawn(dir.path(), &["map", "--db", d]).wait().unwrap();
    assert!(whole.success());
    let run = t0.elapsed();
    // Kill it after 0..1.1 times that, so some kills land before the save, some during it
    // and some after, however fast the machine. A shared machine's load changes between runs,
    // so when every kill of a round landed on one side of the save, the next round's delays
    // are stretched (or shrunk) until both sides were seen.
    let mut scale = 1.0f64;
    for round in 0..6 {
        for i in 0..24u32 {
            std::fs::write(&db, &before).unwrap();
            let mut child = spawn(dir.path(), &["map", "--db", d]);
            std::thread::sleep(run.mul_f64(scale * f64::from(i) / 21.0));
            let _ = child.kill();
            child.wait().unwrap();
            let loaded =
                Database::load(&db).unwrap_or_else(|e| panic!("round {round}, kill {i}: {e}"));
            if std::fs::read(&db).unwrap() == before {
                old += 1;
            } else {
                assert!(
                    populace::mapping::store::Mappings::load(&loaded)
                        .unwrap()
                        .is_some()
                );
                new += 1;
            }
            for n in names(dir.path()) {
                let _ = n.starts_with(".db.safetensors.tmp")
                    && std::fs::remove_file(dir.path().join(&n)).is_ok();
            }
        }
        if old > 0 && new > 0 {
            break;
        }
        scale *= if new == 0 { 3.0 } else { 0.3 };
    }
    eprintln!("database kills: {old} left the old database, {new} the new one; none broken");
    assert!(
        old > 0 && new > 0,
        "old {old}, new {new}: the kills missed the save"
    );
}
