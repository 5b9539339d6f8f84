//! Properties of the fit, checked against the covariance route on small data.

use super::thesis::{Construction, covariance, householder_ql, random_data};
use super::*;
use crate::job::Cancel;

fn all() -> PcaConfig {
    PcaConfig {
        rule: Rule::Energy { threshold: 1.0 },
        ..Default::default()
    }
}

fn positions(x: &[f64]) -> Vec<Vec3> {
    x.chunks_exact(3)
        .map(|c| Vec3::new(c[0], c[1], c[2]))
        .collect()
}

#[test]
fn eigenvalues_match_the_covariance_eigendecomposition() {
    let job = Job::silent();
    for (m, n) in [(30, 8), (90, 20), (12, 40)] {
        let data = random_data(m, n, Construction::Elementwise, 3);
        let model = Pca::fit_matrix(&data, &all(), &job).unwrap();
        let brute = householder_ql(&covariance(&data), m, &job).unwrap();
        let r = model.eigenvalues().len();
        assert_eq!(r, (n - 1).min(m), "rank of centred data");
        for i in 0..r {
            let rel = (model.eigenvalues()[i] - brute.values[i]).abs() / brute.values[i];
            assert!(rel < 1e-10, "{m}x{n} eigenvalue {i}: {rel}");
            // Same direction as the covariance eigenvector (eq. 4.1 error 0).
            let e = thesis::angle_error(model.component(i), brute.vector(i));
            assert!(e < 1e-9, "{m}x{n} component {i}: {e}");
        }
        assert!(model.eigenvalues().windows(2).all(|w| w[0] >= w[1]));
    }
}

#[test]
fn components_are_orthonormal_with_deterministic_signs() {
    let data = random_data(150, 25, Construction::Combination, 11);
    let model = Pca::fit_matrix(&data, &all(), &Job::silent()).unwrap();
    let k = model.kept();
    assert_eq!(k, 24);
    for i in 0..k {
        for j in 0..k {
            let d = dot(model.component(i), model.component(j));
            let want = if i == j { 1.0 } else { 0.0 };
            assert!((d - want).abs() < 1e-10, "{i} {j} {d}");
        }
        let c = model.component(i);
        let big = c
            .iter()
            .copied()
            .fold(0.0f64, |a, x| if x.abs() > a.abs() { x } else { a });
        assert!(big > 0.0, "component {i} sign");
    }
    // The three entry points agree exactly.
    let owned = Pca::fit_owned(data.clone(), &all(), &Job::silent()).unwrap();
    assert_eq!(owned, model);
    let cols: Vec<Vec<Vec3>> = (0..25).map(|j| positions(data.column(j))).collect();
    let refs: Vec<&[Vec3]> = cols.iter().map(|c| c.as_slice()).collect();
    assert_eq!(Pca::fit(&refs, &all(), &Job::silent()).unwrap(), model);
}

#[test]
fn project_and_reconstruct_round_trip_with_all_components() {
    let data = random_data(60, 10, Construction::Elementwise, 5);
    let model = Pca::fit_matrix(&data, &all(), &Job::silent()).unwrap();
    for j in 0..10 {
        let p = positions(data.column(j));
        let y = model.project(&p).unwrap();
        for (a, b) in y.iter().zip(model.example_coords(j)) {
            assert!((a - b).abs() < 1e-9, "stored coordinates of example {j}");
        }
        let back = model.reconstruct(&y).unwrap();
        let err = back
            .iter()
            .zip(&p)
            .map(|(a, b)| (a - b).norm())
            .fold(0.0, f64::max);
        assert!(err < 1e-10, "example {j}: {err}");
    }
    assert!(model.project(&positions(&data.column(0)[3..])).is_err());
    assert!(model.reconstruct(&vec![0.0; model.kept() + 1]).is_err());
    assert!(model.reconstruct(&[f64::NAN]).is_err());
    assert_eq!(model.reconstruct_flat(&[]).unwrap(), model.mean());
}

#[test]
fn selection_rules_and_reselect() {
    let data = random_data(90, 15, Construction::Combination, 2);
    let cfg = PcaConfig {
        rule: Rule::Energy { threshold: 1.0 },
        max_components: None,
        alternatives: true,
    };
    let full = Pca::fit_matrix(&data, &cfg, &Job::silent()).unwrap();
    assert!(full.standardized_eigenvalues().is_some());
    assert!(full.selection().alternatives.len() >= 8);
    let e90 = full
        .reselect(&Rule::Energy { threshold: 0.9 }, None, false)
        .unwrap();
    let direct = Pca::fit_matrix(
        &data,
        &PcaConfig {
            rule: Rule::Energy { threshold: 0.9 },
            ..Default::default()
        },
        &Job::silent(),
    )
    .unwrap();
    assert_eq!(e90.kept(), direct.kept());
    assert!(e90.energy()[e90.kept() - 1] >= 0.9 && e90.energy()[e90.kept() - 2] < 0.9);
    for (a, b) in e90.components().iter().zip(direct.components()) {
        assert!((a - b).abs() < 1e-9);
    }
    let capped = full
        .reselect(&Rule::Energy { threshold: 0.99 }, Some(2), false)
        .unwrap();
    assert_eq!((capped.kept(), capped.example_coords(3).len()), (2, 2));
    assert!(
        direct
            .reselect(&Rule::Energy { threshold: 1.0 }, None, false)
            .is_err()
    );
    let st = full
        .reselect(&Rule::Standardized { threshold: 0.5 }, None, false)
        .unwrap();
    assert!(st.kept() >= 1);
}

#[test]
fn bad_input_and_cancel() {
    let data = random_data(9, 4, Construction::Elementwise, 1);
    let same = DataMatrix::from_column_major(3, 3, vec![1.0; 9]).unwrap();
    let e = Pca::fit_matrix(&same, &all(), &Job::silent()).unwrap_err();
    assert!(e.to_string().contains("identical"), "{e}");
    let bad = PcaConfig {
        rule: Rule::Energy { threshold: 1.5 },
        ..Default::default()
    };
    assert!(Pca::fit_matrix(&data, &bad, &Job::silent()).is_err());
    let c = Cancel::new();
    c.cancel();
    let e = Pca::fit_matrix(&data, &all(), &Job::with_cancel(c)).unwrap_err();
    assert!(matches!(e, Error::Cancelled));
}

#[test]
#[allow(clippy::needless_range_loop)] // j indexes the data and the errors alike
fn leave_one_out_matches_refitting() {
    let data = random_data(45, 7, Construction::Combination, 9);
    let ks = [1, 2, 3, 5, 6];
    let g = quality::generalization(&data, &ks, &Job::silent()).unwrap();
    for j in 0..7 {
        let rest: Vec<f64> = (0..7)
            .filter(|&i| i != j)
            .flat_map(|i| data.column(i).iter().copied())
            .collect();
        let rest = DataMatrix::from_column_major(45, 6, rest).unwrap();
        let model = Pca::fit_matrix(&rest, &all(), &Job::silent()).unwrap();
        let y = model.project_flat(data.column(j)).unwrap();
        for (ki, &k) in ks.iter().enumerate() {
            let x = model.reconstruct_flat(&y[..k.min(y.len())]).unwrap();
            let want: f64 = x
                .chunks_exact(3)
                .zip(data.column(j).chunks_exact(3))
                .map(|(a, b)| {
                    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
                })
                .sum::<f64>()
                / 15.0
                * MM_PER_UNIT;
            assert!(
                (g[ki][j] - want).abs() < 1e-8 * want.max(1.0),
                "j {j} k {k}"
            );
        }
    }
}

#[test]
fn quality_curves_are_reproducible_and_sane() {
    let data = random_data(60, 12, Construction::Combination, 4);
    let model = Pca::fit_matrix(&data, &all(), &Job::silent()).unwrap();
    let mut cfg = QualityConfig::curves(11);
    cfg.draws = 50;
    let q = quality::evaluate(&data, &model, &cfg, &Job::silent()).unwrap();
    assert_eq!(
        q,
        quality::evaluate(&data, &model, &cfg, &Job::silent()).unwrap()
    );
    assert!(q.compactness.windows(2).all(|w| w[1] >= w[0]));
    assert!((q.compactness[10] - 1.0).abs() < 1e-12);
    // More components never reconstruct a left-out example worse on average here.
    assert!(q.generalization_mm[10] < q.generalization_mm[0]);
    assert!(q.specificity_mm.iter().all(|s| *s > 0.0));
    cfg.seed = 1;
    let q2 = quality::evaluate(&data, &model, &cfg, &Job::silent()).unwrap();
    assert_ne!(q.specificity_mm, q2.specificity_mm);
    let two = DataMatrix::from_column_major(3, 2, vec![0.0, 0.0, 0.0, 1.0, 0.0, 0.0]).unwrap();
    assert!(quality::generalization(&two, &[1], &Job::silent()).is_err());
    assert!(quality::specificity(&model, &data, &[12], 5, 0, &Job::silent()).is_err());
}

#[test]
fn expansion_flags_models_outside_the_space() {
    let data = random_data(30, 6, Construction::Combination, 8);
    let model = Pca::fit_matrix(&data, &all(), &Job::silent()).unwrap();
    let inside = positions(data.column(2));
    let e = model.expansion(&inside, None, 1.0).unwrap();
    assert!(e.mean_mm < 1e-6 && !e.should_grow, "{}", e.reason);
    let mut outside = inside.clone();
    outside[4].x += 0.05;
    let names = vec!["a".to_string(), "b".to_string()];
    let labels: Vec<Option<usize>> = (0..10).map(|v| Some(usize::from(v >= 4))).collect();
    let regions = Regions::new(names, &labels).unwrap();
    let e = model.expansion(&outside, Some(&regions), 1.0).unwrap();
    assert!(e.should_grow && e.max_vertex == 4, "{e:?}");
    assert_eq!(e.worst_region().unwrap().name, "b");
    assert!(e.reason.contains("add it"));
    assert!(Regions::new(vec![], &[Some(0)]).is_err());
}

#[test]
fn the_fit_is_the_same_whatever_the_thread_count() {
    // The Gram matrix is summed over row ranges fixed by M alone; a split by thread count (or
    // by work stealing) would change the rounding, and with it the snapshots and databases.
    let x = random_data(4500, 12, Construction::Elementwise, 5);
    let fit = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| Pca::fit_matrix(&x, &all(), &Job::silent()).unwrap())
    };
    let one = fit(1);
    assert_eq!(one, fit(2));
    assert_eq!(one, fit(3));
}

#[test]
fn standardized_eigenvalues_match_the_scaled_data_by_brute_force() {
    // M large enough that a row range of the Gram matrix spans several row blocks.
    let (m, n) = (33_000, 6);
    let data = random_data(m, n, Construction::Elementwise, 9);
    let cfg = PcaConfig {
        alternatives: true,
        ..all()
    };
    let model = Pca::fit_matrix(&data, &cfg, &Job::silent()).unwrap();
    let got = model.standardized_eigenvalues().unwrap();
    // Brute force: every coordinate centred and divided by its norm over the examples.
    let (_, b) = data.centered();
    let mut wb = nalgebra::DMatrix::from_column_slice(m, n, &b);
    for mut row in wb.row_iter_mut() {
        let s = row.norm();
        row /= s;
    }
    let mut want: Vec<f64> = nalgebra::SymmetricEigen::new(wb.tr_mul(&wb))
        .eigenvalues
        .iter()
        .copied()
        .filter(|l| *l > 1e-9)
        .collect();
    want.sort_by(|a, b| b.total_cmp(a));
    assert_eq!(got.len(), want.len());
    for (g, w) in got.iter().zip(&want) {
        assert!((g - w).abs() <= 1e-9 * w.abs().max(1.0), "{g} vs {w}");
    }
}

#[test]
fn the_finite_check_finds_a_bad_value_in_any_lane_or_the_remainder() {
    assert!(all_finite(&[]));
    let good: Vec<f64> = (0..21).map(|i| i as f64 * 1e300 - 1e301).collect();
    assert!(all_finite(&good));
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        for i in 0..good.len() {
            let mut v = good.clone();
            v[i] = bad;
            assert!(!all_finite(&v), "{bad} at {i} of {}", v.len());
        }
    }
}
