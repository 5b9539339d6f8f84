//! Timing that discards runs disturbed by other processes, as the Python peers' `timeit` does
//! (these machines are shared with builds): a run is clean when other processes used at most
//! 0.15 cores on average during it.

use super::super::Stats;
use std::time::Instant;

/// Clock ticks per second of /proc/stat and /proc/self/stat (Linux's USER_HZ).
const TICK: f64 = 100.0;
const MAX_FOREIGN: f64 = 0.15;

/// Machine-wide busy seconds (all cores) and this process's CPU seconds.
fn cpu() -> Option<(f64, f64)> {
    let stat = std::fs::read_to_string("/proc/stat").ok()?;
    let f: Vec<f64> = stat
        .lines()
        .next()?
        .split_whitespace()
        .skip(1)
        .filter_map(|x| x.parse().ok())
        .collect();
    let busy = (f.first()? + f.get(1)? + f.get(2)? + f.get(5)? + f.get(6)?) / TICK;
    let own = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the ")" that closes the command name: utime and stime are 12 and 13.
    let rest: Vec<&str> = own.rsplit_once(')')?.1.split_whitespace().collect();
    let me = (rest.get(11)?.parse::<f64>().ok()? + rest.get(12)?.parse::<f64>().ok()?) / TICK;
    Some((busy, me))
}

/// Times `f` like the peer: one warm-up, then up to 3 x `repeats` attempts until `repeats`
/// clean runs (within `budget_s`); short calls are batched into samples of at least 0.2 s.
/// The statistics are over the clean runs (over all runs when none was clean); `extra` says
/// how many were clean and the mean foreign load.
pub fn measure(case: &str, repeats: usize, budget_s: f64, mut f: impl FnMut()) -> Stats {
    let start = Instant::now();
    let t0 = Instant::now();
    f();
    let first = t0.elapsed().as_secs_f64();
    let inner = if first >= 0.2 {
        1
    } else {
        (0.2 / first.max(1e-6)) as usize
    };
    let (mut all, mut clean, mut foreign) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..3 * repeats.max(1) {
        let c0 = cpu();
        let t = Instant::now();
        for _ in 0..inner {
            f();
        }
        let dt = t.elapsed().as_secs_f64();
        let load = match (c0, cpu()) {
            (Some((b0, m0)), Some((b1, m1))) => ((b1 - b0) - (m1 - m0) - 0.02).max(0.0) / dt,
            _ => 0.0,
        };
        all.push(dt / inner as f64);
        foreign.push(load);
        if load <= MAX_FOREIGN {
            clean.push(dt / inner as f64);
        }
        if clean.len() >= repeats || start.elapsed().as_secs_f64() + dt > budget_s {
            break;
        }
    }
    let use_t = if clean.is_empty() {
        &mut all
    } else {
        &mut clean
    };
    use_t.sort_by(f64::total_cmp);
    let n = use_t.len();
    Stats {
        case: case.to_string(),
        median_s: use_t[n / 2],
        min_s: use_t[0],
        max_s: use_t[n - 1],
        runs: n,
        extra: serde_json::json!({
            "clean_runs": clean.len(),
            "attempts": all.len(),
            "foreign_load": (foreign.iter().sum::<f64>() / foreign.len() as f64 * 100.0).round() / 100.0,
        }),
    }
}
