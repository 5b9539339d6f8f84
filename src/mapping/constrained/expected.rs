//! Where a request most likely lands: the examples' own correlations, before the exact solve.
//!
//! A request names a few measurements; the rest of the body is unknown. The least unusual body
//! that meets it (the smallest step from the mean) moves only the components the asked
//! measurements need, and a body that exists moves the others too: a heavy body's waist comes
//! with its thighs and its face. So the solve starts from the body the data expects given the
//! request: with the measurements a linear function of the whitened coordinates fitted to the
//! examples (`m = b + A z`, residual variances `s^2`, their leave-one-out errors) and the
//! coordinates a unit Gaussian, the expectation of `z` given the asked `m_S = t` is
//! `A_S^T (A_S A_S^T + diag(s_S^2))^-1 (t - b_S)`; the measurement-exact solve then moves it as
//! little as it must. On the MakeHuman bodies, leave-one-out, this brings the mapping to within
//! 5% of Allen et al.'s regression from the measurements, which does not meet them
//! (BENCHMARKS.md, `## Mapping`): meeting four measurements exactly in a space of six
//! components costs that much.

use super::{ConstrainedMapping, Request, Solution, SolveConfig, Warm, step};
use crate::error::Result;
use crate::geom::Real;
use crate::mapping::ShapeSpace;
use nalgebra::{DMatrix, DVector};

impl ConstrainedMapping {
    /// The whitened coordinates the examples' correlations expect for `rows` (measurement
    /// index, value), within the plausibility bound of `bound` standard deviations; the mean
    /// (zeros) when the system cannot be solved.
    pub fn expected(&self, rows: &[(usize, Real)], k: usize, bound: Real) -> Vec<Real> {
        let reg = &self.regression;
        if rows.is_empty() || reg.inputs < k {
            return vec![0.0; k];
        }
        let a = DMatrix::from_fn(rows.len(), k, |r, c| reg.gradient(rows[r].0)[c]);
        let resid = DVector::from_fn(rows.len(), |r, _| rows[r].1 - reg.intercept[rows[r].0]);
        let noise = DMatrix::from_fn(rows.len(), rows.len(), |r, c| {
            if r == c {
                reg.loo_rms
                    .get(rows[r].0)
                    .copied()
                    .unwrap_or(0.0)
                    .powi(2)
                    .max(1e-12)
            } else {
                0.0
            }
        });
        let Some(chol) = (&a * a.transpose() + noise).cholesky() else {
            return vec![0.0; k];
        };
        let z: Vec<Real> = (a.transpose() * chol.solve(&resid))
            .iter()
            .copied()
            .collect();
        step::bounded(z, step::mahalanobis_radius(bound, k))
    }

    /// Meets `request` for a body that starts as the mean (coordinates zero): the solve starts
    /// from [`ConstrainedMapping::expected`] for the targets (and the pins, at the mean's
    /// values), and holds the pins at the mean's values.
    ///
    /// # Errors
    /// As [`ConstrainedMapping::solve`].
    pub fn solve_from_mean(
        &self,
        space: &ShapeSpace,
        request: &Request,
        cfg: &SolveConfig,
    ) -> Result<Solution> {
        let k = space.dim();
        let mean = space.measure(&vec![0.0; k]).values;
        let mut rows = Vec::new();
        for (name, &t) in &request.targets {
            rows.push((space.measurement_index(name)?, t));
        }
        for name in &request.pinned {
            let i = space.measurement_index(name)?;
            if mean[i].is_finite() {
                rows.push((i, mean[i]));
            }
        }
        let z = self.expected(&rows, k, cfg.bound);
        let y: Vec<Real> = z.iter().zip(space.sigma()).map(|(a, s)| a * s).collect();
        let start = space.measure(&y).values;
        let sol = self.solve_from(space, &y, &start, &mean, request, cfg, &mut Warm::default())?;
        // The plain minimum-change solve from the mean, when it does better (a request the
        // examples' correlations lead astray).
        if sol.converged {
            return Ok(sol);
        }
        let plain = self.solve(space, &vec![0.0; k], request, cfg)?;
        let miss = |s: &Solution| s.target_error().max(s.pinned_drift());
        Ok(if miss(&plain) < miss(&sol) {
            plain
        } else {
            sol
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mapping::regression::LinearMap;

    #[test]
    fn the_expectation_follows_the_examples_correlations() {
        // Two measurements of two coordinates: m0 = z0 (exact), m1 = z0 + z1 (exact).
        let map = ConstrainedMapping {
            regression: LinearMap {
                intercept: vec![10.0, 20.0],
                coef: vec![1.0, 0.0, 1.0, 1.0],
                inputs: 2,
                loo_rms: vec![0.0, 0.0],
            },
            jacobian: vec![1.0, 0.0, 1.0, 1.0],
            measurements: 2,
        };
        // Asking m0 = 11 alone: z0 = 1 and z1 stays 0 (z1 is independent of m0).
        let z = map.expected(&[(0, 11.0)], 2, 3.0);
        assert!((z[0] - 1.0).abs() < 1e-6 && z[1].abs() < 1e-6, "{z:?}");
        // Asking m1 = 22 alone: split between z0 and z1, as the unit prior says.
        let z = map.expected(&[(1, 22.0)], 2, 3.0);
        assert!(
            (z[0] - 1.0).abs() < 1e-6 && (z[1] - 1.0).abs() < 1e-6,
            "{z:?}"
        );
        // A request beyond the bound is brought onto it.
        let z = map.expected(&[(0, 100.0)], 2, 3.0);
        let n = (z[0] * z[0] + z[1] * z[1]).sqrt();
        assert!((n - step::mahalanobis_radius(3.0, 2)).abs() < 1e-9, "{n}");
    }
}
