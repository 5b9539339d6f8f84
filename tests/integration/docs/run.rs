//! Every example command of `README.md` and `docs/*.md` runs, in order, in one workspace laid out
//! as the documents assume (README first: its worked example makes the database the guides use).
//!
//! What is run differs from what is written only as this table says, each for a stated reason:
//! - `cargo run --release -- ARGS` runs as `populace ARGS` (the binary under test: a release
//!   build inside a test would take minutes).
//! - Counts of bodies are capped at 12 (`--count 200`, the script's `1000`): the same code
//!   path, a debug build's time.
//! - `reference.glb` in the workspace is the low-poly reference (the 13k one takes 15 s a body
//!   to fit in a debug build; the fit tests use it).
//! - Not run, only checked against `--help` by the test beside this one: synopses (a `[` or an
//!   upper-case placeholder such as `EXAMPLE.obj`, `DIR`, `ARGS`), the workstation without
//!   `--bench-frames` and `repl` (they need a terminal: `tests/integration/tui.rs` drives them
//!   in tmux), and `bench` (timings, minutes in a debug build: `bench/sitting.sh` runs them in
//!   release).

use super::{Example, documents, examples_in};
use crate::common::{makehuman, root};
use std::path::{Path, PathBuf};
use std::process::Command;

/// Text replacements applied to every command before it runs (see the module docs).
const SUBSTITUTIONS: [(&str, &str); 5] = [
    ("--count 10000", "--count 12"),
    ("--count 500", "--count 12"),
    ("--count 200", "--count 12"),
    ("out/ 1000 7", "out/ 12 7"),
    ("--bench-frames 200", "--bench-frames 3"),
];

/// True for a part of a command line that opens the workstation on a terminal.
fn interactive(part: &str) -> bool {
    let p = part.trim();
    (p == "populace" || p.starts_with("populace open") || p == "populace repl")
        && !p.contains("--bench-frames")
}

/// Why a command is not run, or `None` to run it.
fn not_run(e: &Example) -> Option<&'static str> {
    let words: Vec<&str> = e.command.split_whitespace().collect();
    let placeholder = words.iter().any(|w| {
        let w = w.trim_start_matches('$');
        let caps = w
            .as_bytes()
            .windows(2)
            .any(|p| p[0].is_ascii_uppercase() && p[1].is_ascii_uppercase());
        // `$MH/...` and `$SLURM_...` are variables the workspace sets, not placeholders.
        w.contains('[') || (caps && !w.starts_with("MH") && !w.starts_with("SLURM"))
    });
    if placeholder {
        return Some("a synopsis");
    }
    match e.sub.as_deref() {
        Some("bench") => Some("a benchmark"),
        Some("repl") => Some("needs a terminal"),
        None | Some("open") if !e.command.contains("--bench-frames") => Some("needs a terminal"),
        _ => None,
    }
}

/// Symlinks `from` at `to` (creating `to`'s folder).
fn link(from: &Path, to: &Path) {
    std::fs::create_dir_all(to.parent().unwrap()).unwrap();
    std::os::unix::fs::symlink(from, to)
        .unwrap_or_else(|e| panic!("{} -> {}: {e}", to.display(), from.display()));
}

fn copy(from: &Path, to: &Path) {
    std::fs::create_dir_all(to.parent().unwrap()).unwrap();
    std::fs::copy(from, to)
        .unwrap_or_else(|e| panic!("{} -> {}: {e}", from.display(), to.display()));
}

/// Lays out `top/shared/data/makehuman` (so that the README's `../shared/data/makehuman`
/// resolves from `top/work`) and the files the guides name in `top/work`; returns `top/work`.
fn workspace(top: &Path, mh: &Path) -> PathBuf {
    let data = top.join("shared/data/makehuman");
    let work = top.join("work");
    for (name, from) in [
        ("reference-low.glb", "reference-low.glb"),
        (
            "reference-low.landmarks.json",
            "reference-low.landmarks.json",
        ),
        ("reference.glb", "reference-low.glb"),
        ("reference.landmarks.json", "reference-low.landmarks.json"),
    ] {
        link(&mh.join(from), &data.join(name));
        // Copies where scripts load them: the sandbox resolves symlinks, out of the workspace.
        copy(&mh.join(from), &work.join(name));
    }
    link(&mh.join("examples"), &data.join("examples"));
    link(&mh.join("examples"), &work.join("examples"));
    let ex = |name: &str| mh.join("examples").join(name);
    // Bare scans (no sidecar: their landmarks are detected), annotated ones to learn from.
    copy(&ex("body_000.obj"), &work.join("scan.obj"));
    copy(&ex("body_007.obj"), &work.join("scan_07.obj"));
    for i in [1, 2, 3] {
        for ext in ["obj", "landmarks.json"] {
            let f = format!("body_{i:03}.{ext}");
            link(&ex(&f), &work.join("hand").join(&f));
        }
    }
    for i in [12, 13] {
        copy(
            &ex(&format!("body_{i:03}.obj")),
            &work.join(format!("in/body_{i:03}.obj")),
        );
    }
    for i in [14, 15] {
        for ext in ["obj", "landmarks.json"] {
            let f = format!("body_{i:03}.{ext}");
            link(&ex(&f), &work.join("scans").join(&f));
            copy(&ex(&f), &work.join("new").join(&f));
        }
    }
    copy(&ex("body_004.obj"), &work.join("model.obj"));
    // `rig` takes a body in the reference's topology: the same posed body in its order.
    copy(
        &mh.join("examples-low/body_000.obj"),
        &work.join("body.obj"),
    );
    let scripts = root().join("scripts");
    for f in std::fs::read_dir(&scripts).unwrap().flatten() {
        copy(&f.path(), &work.join("scripts").join(f.file_name()));
    }
    // The grid spec of docs/batches.md (its random one makes 100 bodies).
    std::fs::write(
        work.join("heroes.json"),
        r#"{"kind": "grid", "ranges": [{"name": "stature", "start": 150, "end": 190, "step": 10}], "pins": ["waist"]}"#,
    )
    .unwrap();
    work
}

/// Files the guides use that the README's example makes under other names.
fn after_readme(work: &Path) {
    for (from, to) in [
        ("mh.safetensors", "bodies.safetensors"),
        ("hero.glb", "model.glb"),
    ] {
        copy(&work.join(from), &work.join(to));
    }
}

/// `NAME=value` lines of a document (shell assignments its commands use), by line.
fn assignments(path: &Path) -> Vec<(usize, String, String)> {
    let text = std::fs::read_to_string(path).unwrap();
    text.lines()
        .enumerate()
        .filter(|(_, l)| l.starts_with("    "))
        .filter_map(|(i, l)| {
            let (k, v) = l.trim().split_once('=')?;
            let ok = !k.is_empty() && k.bytes().all(|b| b.is_ascii_uppercase() || b == b'_');
            (ok && !v.contains(' ')).then(|| (i + 1, k.to_string(), v.to_string()))
        })
        .collect()
}

#[test]
fn every_documented_command_runs() {
    let Some(mh) = makehuman() else { return };
    let top = tempfile::tempdir().unwrap();
    let work = workspace(top.path(), &mh);
    let bin = top.path().join("bin");
    link(
        Path::new(env!("CARGO_BIN_EXE_populace")),
        &bin.join("populace"),
    );
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let mut ran = 0;
    let mut skipped: Vec<String> = Vec::new();
    for (d, doc) in documents().iter().enumerate() {
        let mut env: Vec<(String, String)> = vec![
            ("SLURM_ARRAY_TASK_ID".into(), "0".into()),
            ("SLURM_ARRAY_TASK_COUNT".into(), "16".into()),
        ];
        let sets = assignments(doc);
        for e in examples_in(doc) {
            for (_, k, v) in sets.iter().filter(|(l, _, _)| *l < e.line) {
                if !env.iter().any(|(k2, _)| k2 == k) {
                    env.push((k.clone(), v.clone()));
                }
            }
            if let Some(why) = not_run(&e) {
                skipped.push(format!("{}:{} ({why})", e.file, e.line));
                continue;
            }
            // `samples --out proj && cd proj && populace`: what comes before the terminal.
            let full = format!("populace {}", e.command);
            let parts: Vec<&str> = full.split("&&").take_while(|p| !interactive(p)).collect();
            let mut cmd = parts.join("&&");
            for (from, to) in SUBSTITUTIONS {
                cmd = cmd.replace(from, to);
            }
            let o = Command::new("bash")
                .args(["-c", &cmd])
                .current_dir(&work)
                .env("PATH", &path)
                .env("NO_COLOR", "1")
                .envs(env.iter().map(|(k, v)| (k.as_str(), v.as_str())))
                .output()
                .unwrap();
            assert!(
                o.status.success(),
                "{}:{}: `{cmd}` failed ({}):\n{}\n{}",
                e.file,
                e.line,
                o.status,
                String::from_utf8_lossy(&o.stdout),
                String::from_utf8_lossy(&o.stderr)
            );
            ran += 1;
        }
        if d == 0 {
            after_readme(&work);
        }
    }
    eprintln!(
        "ran {ran} documented commands; checked but not run: {}",
        skipped.join(", ")
    );
    assert!(
        ran >= 40,
        "only {ran} commands ran: is the extraction broken?"
    );
}
