//! Linear least squares with leave-one-out errors: the regressions of the mappings.

use crate::error::{Error, Result};
use crate::geom::Real;
use nalgebra::{DMatrix, DVector};

/// `out = intercept + coef * input`, fitted by (ridge-regularized) least squares.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LinearMap {
    /// Intercept, one per output.
    pub intercept: Vec<Real>,
    /// Coefficients, outputs x inputs, row-major.
    pub coef: Vec<Real>,
    /// Number of inputs.
    pub inputs: usize,
    /// Leave-one-out RMS error per output (in the outputs' units).
    pub loo_rms: Vec<Real>,
}

impl LinearMap {
    /// Fits outputs `y` (N rows of q) from inputs `x` (N rows of p). `ridge` (>= 0) is added
    /// to the normal equations of the non-intercept coefficients.
    ///
    /// # Errors
    /// [`Error::Invalid`] for mismatched or too few rows (need more than p + 1 for LOO).
    pub fn fit(x: &[Vec<Real>], y: &[Vec<Real>], ridge: Real) -> Result<LinearMap> {
        let n = x.len();
        let p = x.first().map_or(0, Vec::len);
        let q = y.first().map_or(0, Vec::len);
        // Without a ridge the leave-one-out errors need more samples than coefficients; with
        // one (shrinkage), fewer samples than inputs are fine (N examples span N - 1 components).
        let too_few = if ridge > 0.0 { n < 3 } else { n < p + 2 };
        if n != y.len()
            || too_few
            || x.iter().any(|r| r.len() != p)
            || y.iter().any(|r| r.len() != q)
        {
            return Err(Error::invalid(
                "regression",
                format!("{n} samples of {p} inputs and {} of {q} outputs", y.len()),
                "give every sample the same inputs and outputs, and more samples than inputs + 1 (or a ridge)",
            ));
        }
        let xm = DMatrix::from_fn(n, p + 1, |i, j| if j == 0 { 1.0 } else { x[i][j - 1] });
        let ym = DMatrix::from_fn(n, q, |i, j| y[i][j]);
        let mut xtx = xm.transpose() * &xm;
        for j in 1..=p {
            xtx[(j, j)] += ridge;
        }
        let inv = xtx.clone().try_inverse().ok_or_else(|| {
            Error::invalid(
                "regression",
                "the inputs are collinear",
                "remove duplicate inputs or add a ridge term",
            )
        })?;
        let beta = &inv * xm.transpose() * &ym; // (p+1) x q
        let hat: DVector<Real> = DVector::from_fn(n, |i, _| {
            let r = xm.row(i);
            (r * &inv * r.transpose())[(0, 0)]
        });
        let resid = &ym - &xm * &beta;
        let loo_rms = (0..q)
            .map(|j| {
                let s: Real = (0..n)
                    .map(|i| (resid[(i, j)] / (1.0 - hat[i]).max(1e-9)).powi(2))
                    .sum();
                (s / n as Real).sqrt()
            })
            .collect();
        Ok(LinearMap {
            intercept: (0..q).map(|j| beta[(0, j)]).collect(),
            coef: (0..q)
                .flat_map(|j| (1..=p).map(move |i| (i, j)))
                .map(|(i, j)| beta[(i, j)])
                .collect(),
            inputs: p,
            loo_rms,
        })
    }

    /// Evaluates the map at `input`.
    pub fn apply(&self, input: &[Real]) -> Vec<Real> {
        self.intercept
            .iter()
            .enumerate()
            .map(|(j, b)| {
                b + (0..self.inputs)
                    .map(|i| self.coef[j * self.inputs + i] * input.get(i).copied().unwrap_or(0.0))
                    .sum::<Real>()
            })
            .collect()
    }

    /// Row `j` of the coefficients (the gradient of output `j`).
    pub fn gradient(&self, j: usize) -> &[Real] {
        &self.coef[j * self.inputs..(j + 1) * self.inputs]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_a_plane_and_its_loo_is_exact_for_noise_free_data() {
        let x: Vec<Vec<f64>> = (0..10)
            .map(|i| vec![i as f64, (i * i) as f64 * 0.1])
            .collect();
        let y: Vec<Vec<f64>> = x
            .iter()
            .map(|r| vec![1.0 + 2.0 * r[0] - 3.0 * r[1]])
            .collect();
        let m = LinearMap::fit(&x, &y, 0.0).unwrap();
        assert!((m.intercept[0] - 1.0).abs() < 1e-9);
        assert!((m.gradient(0)[0] - 2.0).abs() < 1e-9 && (m.gradient(0)[1] + 3.0).abs() < 1e-9);
        assert!(m.loo_rms[0] < 1e-9);
        assert!((m.apply(&[1.0, 1.0])[0] - 0.0).abs() < 1e-9);
        assert!(LinearMap::fit(&x[..2], &y[..2], 0.0).is_err());
    }
}
