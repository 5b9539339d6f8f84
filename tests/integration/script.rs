//! Scripting: every API function through the real engine, the sandbox, the console, the
//! `run` and `repl` commands, the generated reference, and every script in `scripts/`.

mod api;
mod cli;
mod console;
mod sandbox;
mod scripts;

use crate::common::{populace, root, text};
use populace::script::{self, Output, OutputBuffer, ScriptConfig, ScriptError};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// A config confined to `dir` that may also read the repository (samples, scripts).
pub fn config(dir: &Path) -> (ScriptConfig, OutputBuffer) {
    let mut cfg = ScriptConfig::new(dir);
    cfg.allow_paths = vec![root(), sample_dir().to_path_buf()];
    let buf = OutputBuffer::default();
    cfg.output = Output::Buffer(buf.clone());
    (cfg, buf)
}

/// Runs `src` in `dir` on a thread with the engine's stack; the printed lines or the error.
#[allow(clippy::result_large_err)] // the library's error type, read by the tests
pub fn run_in(dir: &Path, src: &str) -> Result<Vec<String>, ScriptError> {
    let (cfg, buf) = config(dir);
    run_with(&cfg, src).map(|()| buf.take())
}

/// Runs `src` with `cfg`.
#[allow(clippy::result_large_err)] // the library's error type, read by the tests
pub fn run_with(cfg: &ScriptConfig, src: &str) -> Result<(), ScriptError> {
    let engine = script::engine(cfg).expect("engine builds");
    let src = src.to_string();
    std::thread::Builder::new()
        .stack_size(script::STACK_BYTES)
        .spawn(move || script::run_script(&engine, "test.rhai", &src, &[]))
        .unwrap()
        .join()
        .expect("the script thread does not panic")
}

/// Runs `src`, panicking with the script error (file:line:col, source line) on failure.
pub fn ok(dir: &Path, src: &str) -> Vec<String> {
    run_in(dir, src).unwrap_or_else(|e| panic!("script failed:\n{e}"))
}

/// `fn check(ok, what)`: the scripts' assertion.
pub const CHECK: &str = "fn check(ok, what) { if !ok { throw `check failed: ${what}`; } }\n";

/// The folder `sample_db` writes into (every test's jail allows it, so scripts can read the
/// database); it exists from the first call on.
pub fn sample_dir() -> &'static Path {
    static CELL: OnceLock<PathBuf> = OnceLock::new();
    CELL.get_or_init(|| tempfile::tempdir().unwrap().keep())
}

/// The samples' database, made once per test run by `scripts/demo.rhai` through the binary
/// (so the demo script and `normalize`/`analyze` are exercised on the way), and the folder
/// holding its outputs.
pub fn sample_db() -> &'static (PathBuf, PathBuf) {
    static CELL: OnceLock<(PathBuf, PathBuf)> = OnceLock::new();
    CELL.get_or_init(|| {
        let dir = sample_dir();
        let out = dir.join("demo");
        let o = populace(
            &root(),
            &[
                "run",
                "--allow-path",
                dir.to_str().unwrap(),
                "scripts/demo.rhai",
                "--",
                "samples/reference.glb",
                "samples",
                out.to_str().unwrap(),
            ],
        );
        let (so, se) = text(&o);
        assert!(o.status.success(), "demo.rhai failed:\n{so}\n{se}");
        (out.join("demo.db"), out)
    })
}
