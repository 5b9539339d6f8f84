//! The thesis's Tests 1a, 1b and 2 (sections 4.3-4.4) with its own methods: Jacobi and
//! Householder + QL on the M x M covariance of its random data (section 4.1.1).
//!
//! Jacobi at M = 2000 takes minutes on these machines: it runs only with
//! `POPULACE_BENCH_JACOBI_2000=1`, and is otherwise extrapolated (M^3) from the largest point
//! of the N = 100 dimension curve, and said to be so in the case name.

use super::super::{Stats, measure};
use nalgebra::{DMatrix, DVector};
use populace::job::Job;
use populace::pca::thesis::{
    Construction, SymEigen, angle_error, angle_errors, covariance, householder_ql, jacobi,
    random_data,
};
use populace::pca::{Pca, PcaConfig, Rule};
use serde_json::json;
use std::time::Instant;

fn once<T>(f: impl FnOnce() -> T) -> (T, f64) {
    let t = Instant::now();
    let v = f();
    (v, t.elapsed().as_secs_f64())
}

/// A one-run row; also noted on stderr, since the whole suite runs for minutes.
fn row(case: &str, s: f64, extra: serde_json::Value) -> Stats {
    eprintln!("  {case}: {}", super::super::human(s));
    Stats {
        case: case.into(),
        median_s: s,
        min_s: s,
        max_s: s,
        runs: 1,
        extra,
    }
}

/// Least-squares cubic a3 x^3 + a2 x^2 + a1 x + a0 through (x, y), as the thesis fitted.
fn cubic(x: &[f64], y: &[f64]) -> Vec<f64> {
    let a = DMatrix::from_fn(x.len(), 4, |r, c| x[r].powi(3 - c as i32));
    let b = DVector::from_column_slice(y);
    a.svd(true, true)
        .solve(&b, 1e-15)
        .map(|s| s.iter().copied().collect())
        .unwrap_or_default()
}

fn eval(c: &[f64], x: f64) -> f64 {
    c.iter().fold(0.0, |acc, a| acc * x + a)
}

/// Both methods on one M x N problem (covariance formed outside the timers): their times
/// and eigendecompositions.
fn both(m: usize, n: usize, seed: u64) -> ((f64, SymEigen), (f64, SymEigen)) {
    let c = covariance(&random_data(m, n, Construction::Combination, seed));
    let job = Job::silent();
    let (h, th) = once(|| householder_ql(&c, m, &job).expect("householder"));
    let (j, tj) = once(|| jacobi(&c, m, &job).expect("jacobi"));
    ((th, h), (tj, j))
}

/// Tests 1b, 1a and 2 (1b first: its largest Jacobi run feeds 1a's extrapolation and Test 2).
pub fn run(repeats: usize) -> anyhow::Result<Vec<Stats>> {
    let job = Job::silent();
    let mut out = Vec::new();
    let (m, n) = (2000, 100);

    // Test 1b: the thesis's growth runs (10 models, M = 10..100; M = 100, N = 10..100) and a
    // longer dimension curve (N = 100, M = 100..1000) with fitted cubics.
    let mut last = None;
    let mut jacobi_fit = Vec::new();
    for (label, pts) in [
        (
            "dimension, N=10",
            (1..=10).map(|i| (10 * i, 10)).collect::<Vec<_>>(),
        ),
        ("models, M=100", (1..=10).map(|i| (100, 10 * i)).collect()),
        (
            "dimension, N=100",
            (1..=10).map(|i| (100 * i, 100)).collect(),
        ),
    ] {
        let (mut hs, mut js) = (Vec::new(), Vec::new());
        for &(mm, nn) in &pts {
            let ((th, h), (tj, j)) = both(mm, nn, 41);
            hs.push(th);
            js.push(tj);
            last = Some((mm, j, h));
        }
        let dims = label.starts_with("dimension");
        let xs: Vec<f64> = pts
            .iter()
            .map(|&(mm, nn)| if dims { mm } else { nn } as f64)
            .collect();
        for (method, ts, thesis) in [
            (
                "Householder",
                &hs,
                [0.000_000_67, -0.000_020_3, 0.0030, -0.0923],
            ),
            ("Jacobi", &js, [0.000_000_58, -0.0002, 0.0281, -0.8453]),
        ] {
            let fit = cubic(&xs, ts);
            if method == "Jacobi" {
                jacobi_fit = fit.clone();
            }
            let total: f64 = ts.iter().sum();
            out.push(row(
                &format!("Test 1b: {method}, {label} (sum of the curve)"),
                total,
                json!({
                    "x": xs, "seconds": ts, "cubic_fit": fit,
                    "fit_at_2000_s": dims.then(|| eval(&fit, 2000.0)),
                    "thesis_cubic_at_2000_s": dims.then(|| eval(&thesis, 2000.0)),
                }),
            ));
        }
    }
    let (ml, j_last, h_last) = last.expect("curves ran");

    // Test 1a: N = 100, M = 2000.
    let data = random_data(m, n, Construction::Combination, 41);
    let (c, tc) = once(|| covariance(&data));
    out.push(row(
        "Test 1a: covariance 2000 x 2000 (eq. 3.4)",
        tc,
        json!({}),
    ));
    let mut h = None;
    let s = measure(
        "Test 1a: Householder + QL, N=100 M=2000",
        repeats.clamp(1, 3),
        || h = Some(householder_ql(&c, m, &job).expect("householder")),
    );
    eprintln!("  {}: {}", s.case, super::super::human(s.median_s));
    out.push(super::with_extra(s, json!({ "thesis_s": 467.036 })));
    let h = h.expect("measured");
    let tl = out
        .iter()
        .find(|s| s.case.starts_with("Test 1b: Jacobi, dimension, N=100"))
        .and_then(|s| s.extra["seconds"].as_array()?.last()?.as_f64())
        .unwrap_or(f64::NAN);
    let estimate = tl * (m as f64 / ml as f64).powi(3);
    let full = std::env::var("POPULACE_BENCH_JACOBI_2000").is_ok_and(|v| v == "1");
    let (j, h, mt) = if full {
        let (j, t) = once(|| jacobi(&c, m, &job).expect("jacobi"));
        out.push(row(
            "Test 1a: Jacobi, N=100 M=2000 (measured)",
            t,
            json!({ "thesis_s": 5029.025, "extrapolated_s": estimate }),
        ));
        (j, h, m)
    } else {
        out.push(row(
            &format!("Test 1a: Jacobi, N=100 M=2000 (EXTRAPOLATED from M={ml} by M^3)"),
            estimate,
            json!({ "thesis_s": 5029.025, "from_M": ml, "from_s": tl,
                    "cubic_fit_at_2000_s": eval(&jacobi_fit, 2000.0) }),
        ));
        (j_last, h_last, ml)
    };
    let all = PcaConfig {
        rule: Rule::Energy { threshold: 1.0 },
        ..Default::default()
    };
    let (g, tg) = once(|| Pca::fit_matrix(&data, &all, &job));
    g?;
    out.push(row(
        "Test 1a: populace Gram route, same data",
        tg,
        json!({}),
    ));

    // Test 2: angle errors E = 1 - |cos| (eq. 4.1) between the methods' eigenvectors.
    let e = angle_errors(&j, &h);
    let r = n - 1;
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let gram = Pca::fit_matrix(
        &random_data(mt, n, Construction::Combination, 41),
        &all,
        &job,
    )?;
    // The Gram route drops eigenvalues below its rounding floor (about n 64 eps of the largest),
    // which the skewed spectrum of this data reaches before index N - 1.
    let rg = gram.kept().min(r);
    let eg: Vec<f64> = (0..rg)
        .map(|i| angle_error(gram.component(i), j.vector(i)))
        .collect();
    out.push(row(
        &format!("Test 2: angle errors Jacobi vs Householder, N=100 M={mt}"),
        0.0,
        json!({
            "mean_all": mean(&e), "thesis_mean_all": 0.912,
            "nonzero_eigenvalues": r, "mean_nonzero": mean(&e[..r]),
            "max_nonzero": e[..r].iter().copied().fold(0.0, f64::max),
            "mean_null_space": mean(&e[r..]),
            "gram_components": rg,
            "gram_vs_jacobi_max": eg.iter().copied().fold(0.0, f64::max),
        }),
    ));
    Ok(out)
}
