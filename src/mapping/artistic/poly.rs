//! Annotations to coordinates by ridge regression on MakeHuman-like features of the
//! annotations: each annotation, its hinge at the middle of the scale, and the degree-2
//! products of the annotations.
//!
//! MakeHuman mixes its targets by products of the macro weights, and each macro weight is
//! piecewise linear with a knot at 0.5 (age: child to young adult, then young to old; muscle
//! and weight: minimum to average, then average to maximum). A body is therefore a sum of
//! products of piecewise-linear functions of the annotations, which neither a linear map nor
//! an RBF network with 23 centres in six dimensions follows. The hinges `max(a - 0.5, 0)` give
//! each annotation its kink; the products give the interactions. With 33 features and 23
//! examples the fit is ridge-regularized, with one ridge for the annotations and their hinges
//! and another for the products, each chosen by leave-one-out on the examples the model is
//! fitted to (exact for a ridge: the residual over `1 - h_ii`), never on held-out bodies.

use crate::error::{Error, Result};
use crate::geom::Real;
use nalgebra::DMatrix;

/// Where each annotation's hinge feature bends: the middle of the `[0, 1]` scale, where
/// MakeHuman puts its average targets.
pub const KNOT: Real = 0.5;

/// Ridges tried for the annotations and their hinges (features in `[0, 1]`, unstandardized).
const MAIN_RIDGES: [Real; 6] = [1e-6, 1e-5, 1e-4, 1e-3, 1e-2, 1e-1];
/// Ridges tried for the products (a large one drops them: the hinge model alone).
const PRODUCT_RIDGES: [Real; 7] = [1e-3, 1e-2, 1e-1, 1.0, 10.0, 100.0, 1e4];

/// `f(a) = W^T phi(a)`: a ridge regression on the features `phi` (see the module's docs).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PolyMap {
    /// Annotations p.
    pub inputs: usize,
    /// Outputs q.
    pub outputs: usize,
    /// The hinges' knot ([`KNOT`]).
    pub knot: Real,
    /// The ridges chosen: (annotations and hinges, products).
    pub ridge: (Real, Real),
    /// Weights, features x q row-major, features in [`PolyMap::features`]'s order.
    pub weights: Vec<Real>,
}

impl PolyMap {
    /// The features of annotations `a`: 1, each `a_i`, each `max(a_i - knot, 0)`, then `a_i
    /// a_j` for `i <= j`.
    pub fn features(a: &[Real], knot: Real) -> Vec<Real> {
        let p = a.len();
        let mut f = Vec::with_capacity(1 + 2 * p + p * (p + 1) / 2);
        f.push(1.0);
        f.extend_from_slice(a);
        f.extend(a.iter().map(|v| (v - knot).max(0.0)));
        for i in 0..p {
            for j in i..p {
                f.push(a[i] * a[j]);
            }
        }
        f
    }

    /// Fits `y` (N outputs of q) from annotations `x` (N of p), choosing the two ridges by
    /// leave-one-out on these examples.
    ///
    /// # Errors
    /// [`Error::Invalid`] for fewer than 3 examples or rows of different lengths.
    pub fn fit(x: &[Vec<Real>], y: &[Vec<Real>]) -> Result<PolyMap> {
        let sys = System::new(x, y)?;
        let mut best: Option<(Real, (Real, Real))> = None;
        for &l1 in &MAIN_RIDGES {
            for &l2 in &PRODUCT_RIDGES {
                let Some(e) = sys.loo_sq((l1, l2)) else {
                    continue;
                };
                if best.is_none_or(|(b, _)| e < b) {
                    best = Some((e, (l1, l2)));
                }
            }
        }
        let Some((_, ridge)) = best else {
            return Err(singular());
        };
        sys.fit(ridge)
    }

    /// Fits with the given ridges.
    ///
    /// # Errors
    /// As [`PolyMap::fit`], and when the system is singular.
    pub fn fit_with(x: &[Vec<Real>], y: &[Vec<Real>], ridge: (Real, Real)) -> Result<PolyMap> {
        System::new(x, y)?.fit(ridge)
    }

    /// Evaluates the map at annotations `a`.
    pub fn apply(&self, a: &[Real]) -> Vec<Real> {
        let mut a = a.to_vec();
        a.resize(self.inputs, 0.0);
        let f = Self::features(&a, self.knot);
        let q = self.outputs;
        let mut out = vec![0.0; q];
        for (fi, row) in f.iter().zip(self.weights.chunks_exact(q)) {
            for (o, w) in out.iter_mut().zip(row) {
                *o += fi * w;
            }
        }
        out
    }
}

fn singular() -> Error {
    Error::invalid(
        "polynomial annotation mapping",
        "the annotation system is singular",
        "give examples distinct annotations",
    )
}

/// The design matrix and outputs of a fit.
struct System {
    f: DMatrix<Real>,
    y: DMatrix<Real>,
    inputs: usize,
}

impl System {
    fn new(x: &[Vec<Real>], y: &[Vec<Real>]) -> Result<System> {
        let n = x.len();
        let p = x.first().map_or(0, Vec::len);
        let q = y.first().map_or(0, Vec::len);
        if n < 3 || n != y.len() || x.iter().any(|r| r.len() != p) || y.iter().any(|r| r.len() != q)
        {
            return Err(Error::invalid(
                "polynomial annotation mapping",
                format!(
                    "{n} examples of {p} annotations and {} of {q} coordinates",
                    y.len()
                ),
                "give at least 3 examples, each with the same annotations and coordinates",
            ));
        }
        let rows: Vec<Vec<Real>> = x.iter().map(|a| PolyMap::features(a, KNOT)).collect();
        let m = rows[0].len();
        Ok(System {
            f: DMatrix::from_fn(n, m, |i, j| rows[i][j]),
            y: DMatrix::from_fn(n, q, |i, j| y[i][j]),
            inputs: p,
        })
    }

    /// `(F^T F + D)^-1`, D the ridges on the non-constant features.
    fn inverse(&self, (l1, l2): (Real, Real)) -> Option<DMatrix<Real>> {
        let mut a = self.f.transpose() * &self.f;
        let main = 1 + 2 * self.inputs;
        for j in 1..a.ncols() {
            a[(j, j)] += if j < main { l1 } else { l2 };
        }
        a.cholesky().map(|c| c.inverse())
    }

    /// The sum over examples of the squared leave-one-out residual (all outputs), exact for a
    /// ridge regression: each residual divided by `1 - h_ii`.
    fn loo_sq(&self, ridge: (Real, Real)) -> Option<Real> {
        let inv = self.inverse(ridge)?;
        let w = &inv * self.f.transpose() * &self.y;
        let resid = &self.y - &self.f * &w;
        let mut e = 0.0;
        for i in 0..self.f.nrows() {
            let r = self.f.row(i);
            let h = (r * &inv * r.transpose())[(0, 0)];
            let s = 1.0 - h;
            if s < 1e-9 {
                return None;
            }
            e += resid.row(i).norm_squared() / (s * s);
        }
        e.is_finite().then_some(e)
    }

    fn fit(&self, ridge: (Real, Real)) -> Result<PolyMap> {
        let inv = self.inverse(ridge).ok_or_else(singular)?;
        let w = inv * self.f.transpose() * &self.y; // features x q
        let q = self.y.ncols();
        Ok(PolyMap {
            inputs: self.inputs,
            outputs: q,
            knot: KNOT,
            ridge,
            weights: (0..w.nrows())
                .flat_map(|i| (0..q).map(move |c| (i, c)))
                .map(|(i, c)| w[(i, c)])
                .collect(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn follows_a_product_and_a_kink_that_a_plane_cannot() {
        // y = a0 * a1 + 2 max(a0 - 0.5, 0): exactly in the features' span.
        let x: Vec<Vec<Real>> = (0..20)
            .map(|i| vec![(i as Real * 0.37) % 1.0, (i as Real * 0.61 + 0.1) % 1.0])
            .collect();
        let law = |a: &[Real]| vec![a[0] * a[1] + 2.0 * (a[0] - 0.5).max(0.0), -a[1]];
        let y: Vec<Vec<Real>> = x.iter().map(|a| law(a)).collect();
        let m = PolyMap::fit(&x, &y).unwrap();
        for a in [[0.2, 0.9], [0.8, 0.3], [0.55, 0.55]] {
            let (got, want) = (m.apply(&a), law(&a));
            for (g, w) in got.iter().zip(&want) {
                assert!((g - w).abs() < 1e-2, "{a:?}: {got:?} vs {want:?}");
            }
        }
        assert_eq!(PolyMap::features(&[0.7, 0.2], KNOT).len(), 1 + 4 + 3);
        assert!(PolyMap::fit(&x[..2], &y[..2]).is_err());
    }

    #[test]
    fn the_shortcut_is_the_refit_leave_one_out() {
        let x: Vec<Vec<Real>> = (0..9)
            .map(|i| vec![(i as Real * 0.29) % 1.0, (i as Real * 0.53 + 0.2) % 1.0])
            .collect();
        let y: Vec<Vec<Real>> = x
            .iter()
            .map(|a| vec![(3.0 * a[0]).sin() + a[1] * a[1]])
            .collect();
        let ridge = (1e-3, 1e-1);
        let short = System::new(&x, &y).unwrap().loo_sq(ridge).unwrap();
        let mut refit = 0.0;
        for i in 0..x.len() {
            let keep = |v: &[Vec<Real>]| -> Vec<Vec<Real>> {
                v.iter()
                    .enumerate()
                    .filter(|(j, _)| *j != i)
                    .map(|(_, r)| r.clone())
                    .collect()
            };
            let m = PolyMap::fit_with(&keep(&x), &keep(&y), ridge).unwrap();
            refit += (m.apply(&x[i])[0] - y[i][0]).powi(2);
        }
        assert!(
            (short - refit).abs() < 1e-9 * refit.max(1.0),
            "{short} vs {refit}"
        );
    }
}
