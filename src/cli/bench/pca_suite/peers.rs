//! The Python peers (`bench_pca.py`: numpy, scikit-learn), run in the same sitting.

use super::super::Stats;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Where the peer script and its interpreter are, if both exist.
pub struct Peers {
    python: PathBuf,
    script: PathBuf,
}

impl Peers {
    /// `bench_pca.py` beside the data (`DATA/../../bench-peers`) and the interpreter in
    /// `$POPULACE_PEER_PYTHON` or `~/peers/bin/python` (the peers' README sets it up).
    pub fn find(data: &Path) -> Option<Peers> {
        let script = data.join("../../bench-peers/bench_pca.py");
        let python = std::env::var_os("POPULACE_PEER_PYTHON")
            .map(PathBuf::from)
            .or_else(|| std::env::var_os("HOME").map(|h| Path::new(&h).join("peers/bin/python")))?;
        (script.exists() && python.exists()).then_some(Peers { python, script })
    }

    /// Runs one case; `None` (with a note on stderr) when the peer fails.
    pub fn run(
        &self,
        m: usize,
        n: usize,
        method: &str,
        repeats: usize,
        warmup: usize,
    ) -> Option<Stats> {
        let o = Command::new(&self.python)
            .arg(&self.script)
            .args([
                "--M",
                &m.to_string(),
                "--N",
                &n.to_string(),
                "--method",
                method,
            ])
            .args([
                "--repeats",
                &repeats.to_string(),
                "--warmup",
                &warmup.to_string(),
            ])
            .args(["--budget", "300"])
            .output()
            .ok()?;
        let line = String::from_utf8_lossy(&o.stdout);
        let v: serde_json::Value = match serde_json::from_str(line.trim()) {
            Ok(v) if o.status.success() => v,
            _ => {
                eprintln!(
                    "note: peer {method} M={m} N={n} failed: {}",
                    String::from_utf8_lossy(&o.stderr)
                        .lines()
                        .last()
                        .unwrap_or("")
                );
                return None;
            }
        };
        let f = |k: &str| v[k].as_f64().unwrap_or(f64::NAN);
        Some(Stats {
            case: format!("  peer numpy/sklearn {method}"),
            median_s: f("median_s"),
            min_s: f("min_s"),
            max_s: f("max_s"),
            runs: v["runs"].as_u64().unwrap_or(0) as usize,
            extra: serde_json::json!({
                "result": v["result"], "clean_runs": v["clean_runs"],
                "foreign_load": v["foreign_load"], "blas_threads": v["blas_threads"],
            }),
        })
    }
}
