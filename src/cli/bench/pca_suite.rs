//! `populace bench pca`: the analyzer's speed cases beside numpy and scikit-learn, and the
//! thesis's Tests 1a, 1b and 2 (in `thesis`).
//!
//! The speed cases use the peer's matrices (R * A elementwise, R in [1, 10], A in [-1, 1]),
//! its energy cut (95%) and its timing scope (centring included), so both sides do the same
//! work; populace's seeded ChaCha8 stream differs from numpy's, the distribution does not.

mod clean;
mod peers;
mod thesis;

use super::Stats;
use clean::measure;
use nalgebra::{DMatrix, SymmetricEigen};
use populace::job::Job;
use populace::pca::thesis::{Construction, random_data};
use populace::pca::{DataMatrix, Pca, PcaConfig, Rule};
use serde_json::json;
use std::path::Path;
use std::time::Instant;

pub use thesis::run as run_thesis;

/// The energy cut of the peer's `gram` method.
const PEER_ENERGY: f64 = 0.95;

fn cfg() -> PcaConfig {
    PcaConfig {
        rule: Rule::Energy {
            threshold: PEER_ENERGY,
        },
        ..Default::default()
    }
}

/// The Gram route written with nalgebra (the alternative to faer), same steps and scope.
fn nalgebra_gram(x: &DataMatrix) -> usize {
    let (m, n) = (x.rows(), x.cols());
    let (_, b) = x.centered();
    let b = DMatrix::from_vec(m, n, b);
    let g = b.tr_mul(&b);
    let e = SymmetricEigen::new(g);
    let mut idx: Vec<usize> = (0..n).collect();
    idx.sort_by(|&i, &j| e.eigenvalues[j].total_cmp(&e.eigenvalues[i]));
    let total: f64 = e.eigenvalues.iter().filter(|l| **l > 0.0).sum();
    let mut acc = 0.0;
    let k = idx
        .iter()
        .position(|&i| {
            acc += e.eigenvalues[i].max(0.0);
            acc >= PEER_ENERGY * total
        })
        .map_or(n, |p| p + 1);
    let vk = DMatrix::from_fn(n, k, |r, c| {
        e.eigenvectors[(r, idx[c])] / e.eigenvalues[idx[c]].sqrt()
    });
    let u = &b * vk;
    u.ncols()
}

/// VmHWM and VmRSS of this process, bytes.
fn memory() -> Option<(u64, u64)> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let kb = |key: &str| -> Option<u64> {
        s.lines()
            .find(|l| l.starts_with(key))?
            .split_whitespace()
            .nth(1)?
            .parse::<u64>()
            .ok()
            .map(|k| k * 1024)
    };
    Some((kb("VmHWM:")?, kb("VmRSS:")?))
}

/// Resets the peak RSS (Linux: `5` into clear_refs) so VmHWM measures what follows.
fn reset_peak() -> bool {
    std::fs::write("/proc/self/clear_refs", "5").is_ok()
}

/// Merges `extra` into the row's extra figures.
fn with_extra(mut s: Stats, extra: serde_json::Value) -> Stats {
    if let (Some(a), serde_json::Value::Object(b)) = (s.extra.as_object_mut(), &extra) {
        a.extend(b.clone());
    } else {
        s.extra = extra;
    }
    s
}

/// The speed cases.
pub fn run_speed(data: &Path, repeats: usize) -> anyhow::Result<Vec<Stats>> {
    let peers = peers::Peers::find(data);
    if peers.is_none() {
        eprintln!(
            "note: no Python peers (set POPULACE_PEER_PYTHON or make ~/peers as in bench-peers/README.md); populace only"
        );
    }
    let peer = |out: &mut Vec<Stats>, m, n, method: &str, r: usize, w: usize| {
        if let Some(p) = &peers
            && let Some(s) = p.run(m, n, method, r, w)
        {
            out.push(s);
        }
    };
    let threads = rayon::current_num_threads();
    let mut out = Vec::new();
    let job = Job::silent();
    // `POPULACE_BENCH_PCA_CASES=100,500` runs only the cases of those N (all by default).
    let only = std::env::var("POPULACE_BENCH_PCA_CASES").ok();
    let wanted = |n: usize| {
        only.as_deref()
            .is_none_or(|s| s.split(',').any(|c| c.trim() == n.to_string()))
    };

    // N = 100, M = 2000 (target < 3 ms).
    if wanted(100) {
        small_case(&mut out, repeats, threads, &job, &peer);
    }
    if wanted(500) {
        medium_case(&mut out, repeats, threads, &job, &peer);
    }
    if wanted(1000) {
        large_case(&mut out, threads, &job, &peer)?;
    }
    Ok(out)
}

/// Runs one peer case into `out` (a no-op without peers).
type PeerFn<'a> = dyn Fn(&mut Vec<Stats>, usize, usize, &str, usize, usize) + 'a;

/// N = 100, M = 2000.
fn small_case(out: &mut Vec<Stats>, repeats: usize, threads: usize, job: &Job, peer: &PeerFn<'_>) {
    let x = random_data(2000, 100, Construction::Elementwise, 1);
    let mut k = 0;
    let s = measure(
        "PCA N=100 M=2000: populace Gram (faer)",
        repeats,
        60.0,
        || {
            k = Pca::fit_matrix(&x, &cfg(), job).expect("fit").kept();
        },
    );
    out.push(with_extra(s, json!({ "k": k, "threads": threads })));
    out.push(measure(
        "  populace route in nalgebra",
        repeats,
        60.0,
        || {
            nalgebra_gram(&x);
        },
    ));
    for method in ["gram", "svd", "sk_full", "sk_rand"] {
        peer(out, 2000, 100, method, repeats, 1);
    }
}

/// N = 500, M = 60000 (a 20k-vertex mesh): no slower than numpy's fastest route.
fn medium_case(out: &mut Vec<Stats>, repeats: usize, threads: usize, job: &Job, peer: &PeerFn<'_>) {
    let r = repeats.clamp(1, 5);
    let x = random_data(60000, 500, Construction::Elementwise, 2);
    let mut k = 0;
    let s = measure("PCA N=500 M=60000: populace Gram (faer)", r, 300.0, || {
        k = Pca::fit_matrix(&x, &cfg(), job).expect("fit").kept();
    });
    out.push(with_extra(s, json!({ "k": k, "threads": threads })));
    out.push(measure("  populace route in nalgebra", 1, 300.0, || {
        nalgebra_gram(&x);
    }));
    out.push(measure(
        "  faer thin SVD of B (the other route)",
        1,
        300.0,
        || {
            let (_, b) = x.centered();
            let s = faer::MatRef::from_column_major_slice(&b, 60000, 500).thin_svd();
            std::hint::black_box(s.is_ok());
        },
    ));
    drop(x);
    for method in ["gram", "svd", "sk_full", "sk_rand"] {
        peer(out, 60000, 500, method, r, 1);
    }
}

/// N = 1000, M = 150000: in place, peak memory under 2x the data matrix.
fn large_case(
    out: &mut Vec<Stats>,
    threads: usize,
    job: &Job,
    peer: &PeerFn<'_>,
) -> anyhow::Result<()> {
    let (m, n) = (150_000, 1000);
    let bytes = (m * n * 8) as u64;
    let t0 = Instant::now();
    let x = random_data(m, n, Construction::Elementwise, 3);
    let gen_s = t0.elapsed().as_secs_f64();
    let before = memory();
    let reset = reset_peak();
    let t0 = Instant::now();
    let model = Pca::fit_owned(x, &cfg(), job)?;
    let fit_s = t0.elapsed().as_secs_f64();
    let peak = memory();
    let extra = json!({
        "k": model.kept(),
        "data_matrix_bytes": bytes,
        "rss_before_bytes": before.map(|b| b.1),
        "peak_rss_bytes": peak.map(|p| p.0),
        "peak_over_data": peak.map(|p| p.0 as f64 / bytes as f64),
        "peak_reset": reset,
        "datagen_s": gen_s,
        "threads": threads,
    });
    drop(model);
    out.push(Stats {
        case: "PCA N=1000 M=150000: populace Gram, in place".into(),
        median_s: fit_s,
        min_s: fit_s,
        max_s: fit_s,
        runs: 1,
        extra,
    });
    peer(out, m, n, "gram", 1, 0);
    Ok(())
}
