//! The thesis's comparators (chapter 4): its random test data (section 4.1.1), the M x M
//! covariance (eq. 3.4), and the two eigendecompositions its Analyzer offered, Jacobi and
//! Householder tridiagonalization + implicit QL, hand-written after the Handbook algorithms
//! the thesis cites ([WRB86]); and the angle error between two eigenvector sets (eq. 4.1).
//!
//! These exist to reproduce Tests 1a, 1b and 2 (`populace bench pca`) and to check
//! [`super::Pca`] against an independent method; the analyzer itself never forms the
//! covariance.

mod householder;
mod jacobi;

pub use householder::householder_ql;
pub use jacobi::jacobi;

use super::DataMatrix;
use super::gram::par;
use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, MatRef};
use rand::{Rng, SeedableRng};

/// How the random examples are built from R (M x N, uniform in [1, 10]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Construction {
    /// The thesis (section 4.1.1): column n of Q is a_1 r_1 + ... + a_n r_n with fresh
    /// coefficients a_i uniform in [-1, 1] for every column.
    Combination,
    /// The Python peer (`bench_pca.py`): Q = R * A elementwise with A uniform in [-1, 1], the
    /// same shape, so both sides time matrices of the same distribution.
    Elementwise,
}

/// Random examples (M x N) from a seeded ChaCha8 stream.
pub fn random_data(m: usize, n: usize, how: Construction, seed: u64) -> DataMatrix {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut r: Vec<f64> = (0..m * n).map(|_| rng.random_range(1.0..=10.0)).collect();
    let q = match how {
        Construction::Elementwise => {
            r.iter_mut()
                .for_each(|x| *x *= rng.random_range(-1.0..=1.0));
            r
        }
        Construction::Combination => {
            // Q = R T with T upper triangular (column n combines r_1 .. r_n).
            let t = faer::Mat::from_fn(n, n, |i, j| {
                if i <= j {
                    rng.random_range(-1.0..=1.0)
                } else {
                    0.0
                }
            });
            let mut q = vec![0.0; m * n];
            matmul(
                MatMut::from_column_major_slice_mut(&mut q, m, n),
                Accum::Replace,
                MatRef::from_column_major_slice(&r, m, n),
                t.as_ref(),
                1.0,
                par(),
            );
            q
        }
    };
    // Finite by construction, shape M x N.
    DataMatrix::from_column_major(m, n, q).expect("random data is a finite M x N matrix")
}

/// The covariance C = B B^T / (N - 1) (eq. 3.4), M x M row-major (symmetric).
///
/// # Performance
/// M^2 N flops and 8 M^2 bytes: 32 MB at M = 2000; this is what the Gram route avoids.
pub fn covariance(data: &DataMatrix) -> Vec<f64> {
    let (m, n) = (data.rows(), data.cols());
    let (_, b) = data.centered();
    let bm = MatRef::from_column_major_slice(&b, m, n);
    let mut c = vec![0.0; m * m];
    matmul(
        MatMut::from_column_major_slice_mut(&mut c, m, m),
        Accum::Replace,
        bm,
        bm.transpose(),
        1.0 / (n - 1) as f64,
        par(),
    );
    c
}

/// A symmetric eigendecomposition: eigenvalues descending, eigenvector i is row i of
/// `vectors` (M x M row-major), unit length.
#[derive(Debug, Clone, PartialEq)]
pub struct SymEigen {
    /// Eigenvalues, descending.
    pub values: Vec<f64>,
    /// Eigenvectors as rows.
    pub vectors: Vec<f64>,
}

impl SymEigen {
    /// The order M.
    pub fn order(&self) -> usize {
        self.values.len()
    }

    /// Eigenvector `i`.
    pub fn vector(&self, i: usize) -> &[f64] {
        let m = self.order();
        &self.vectors[i * m..(i + 1) * m]
    }

    /// Sorts eigenpairs from unsorted eigenvalues and eigenvectors given as rows.
    pub(crate) fn sorted(values: Vec<f64>, rows: Vec<f64>) -> Self {
        let m = values.len();
        let mut idx: Vec<usize> = (0..m).collect();
        idx.sort_by(|&a, &b| values[b].total_cmp(&values[a]).then(a.cmp(&b)));
        let mut vectors = Vec::with_capacity(m * m);
        for &i in &idx {
            vectors.extend_from_slice(&rows[i * m..(i + 1) * m]);
        }
        SymEigen {
            values: idx.iter().map(|&i| values[i]).collect(),
            vectors,
        }
    }
}

/// The thesis's error between two eigenvectors: E = 1 - |cos theta|, with
/// cos theta = a . b / (|a| |b|) (eq. 4.1); 0 when parallel or anti-parallel.
pub fn angle_error(a: &[f64], b: &[f64]) -> f64 {
    let (na, nb) = (super::dot(a, a).sqrt(), super::dot(b, b).sqrt());
    if na == 0.0 || nb == 0.0 {
        return 1.0;
    }
    (1.0 - (super::dot(a, b) / (na * nb)).abs()).max(0.0)
}

/// E_i for every pair of same-index eigenvectors of `a` and `b`.
pub fn angle_errors(a: &SymEigen, b: &SymEigen) -> Vec<f64> {
    (0..a.order().min(b.order()))
        .map(|i| angle_error(a.vector(i), b.vector(i)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::job::Job;

    /// Eigenpairs reproduce the matrix: max |C v - lambda v| over all pairs.
    fn residual(c: &[f64], e: &SymEigen) -> f64 {
        let m = e.order();
        let mut worst = 0.0f64;
        for i in 0..m {
            let v = e.vector(i);
            for r in 0..m {
                let cv = crate::pca::dot(&c[r * m..(r + 1) * m], v);
                worst = worst.max((cv - e.values[i] * v[r]).abs());
            }
        }
        worst
    }

    #[test]
    fn the_thesis_2d_example() {
        // Table 3.1 and the covariance C_2D printed after eq. 3.4.
        let a = [2.5, 0.5, 2.2, 1.9, 3.1, 2.3, 2.0, 1.0, 1.5, 1.1];
        let b = [2.4, 0.7, 2.9, 2.2, 3.0, 2.7, 1.6, 1.1, 1.6, 0.9];
        let x: Vec<f64> = a.iter().zip(&b).flat_map(|(p, q)| [*p, *q]).collect();
        let c = covariance(&DataMatrix::from_column_major(2, 10, x).unwrap());
        assert!((c[0] - 0.616_555_6).abs() < 1e-6 && (c[1] - 0.615_444_4).abs() < 1e-6);
        let job = Job::silent();
        for e in [
            jacobi(&c, 2, &job).unwrap(),
            householder_ql(&c, 2, &job).unwrap(),
        ] {
            // V_2D's column with the larger eigenvalue is (0.6779, 0.7352) up to sign.
            assert!((e.vector(0)[0].abs() - 0.677_873_4).abs() < 1e-6, "{e:?}");
            assert!((e.values[0] - 1.284_027_7).abs() < 1e-6);
            assert!((e.values[1] - 0.049_083_4).abs() < 1e-6);
        }
    }

    #[test]
    fn both_methods_agree_with_each_other_and_the_matrix() {
        let job = Job::silent();
        for how in [Construction::Combination, Construction::Elementwise] {
            let data = random_data(60, 12, how, 7);
            let c = covariance(&data);
            let j = jacobi(&c, 60, &job).unwrap();
            let h = householder_ql(&c, 60, &job).unwrap();
            let scale = j.values[0];
            assert!(residual(&c, &j) < 1e-10 * scale);
            assert!(residual(&c, &h) < 1e-10 * scale);
            for i in 0..60 {
                assert!((j.values[i] - h.values[i]).abs() < 1e-10 * scale, "{i}");
            }
            // Rank N - 1 = 11: those eigenvectors are unique and agree (Test 2's finding).
            let e = angle_errors(&j, &h);
            assert!(e[..11].iter().all(|&x| x < 1e-9), "{:?}", &e[..11]);
            assert!(j.values[11].abs() < 1e-10 * scale);
        }
    }

    #[test]
    fn data_is_seeded() {
        let a = random_data(10, 3, Construction::Combination, 1);
        assert_eq!(a, random_data(10, 3, Construction::Combination, 1));
        assert_ne!(a, random_data(10, 3, Construction::Combination, 2));
        let e = random_data(10, 3, Construction::Elementwise, 1);
        assert!(e.as_slice().iter().all(|x| x.abs() <= 10.0));
        assert!(angle_error(&[1.0, 0.0], &[-2.0, 0.0]) < 1e-15);
        assert!((angle_error(&[1.0, 0.0], &[0.0, 1.0]) - 1.0).abs() < 1e-15);
    }
}
