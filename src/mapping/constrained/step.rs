//! One step of the constrained solve: the damped minimum-norm step, the stall test, and the
//! Jacobian a solve hands to the next.

use crate::geom::Real;
use nalgebra::{DMatrix, DVector};

/// The measurement Jacobian at the end of a solve, for the next one.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Warm {
    pub(super) z: Vec<Real>,
    pub(super) rows: Vec<usize>,
    pub(super) jac: Option<DMatrix<Real>>,
}

/// How far (whitened, largest coordinate) a body may be from where a [`Warm`] Jacobian was
/// taken for it to start the next solve: about the trust region, within which the
/// measurements were seen to be near linear.
const WARM_RADIUS: Real = 1.0;

impl Warm {
    /// True when a solve left its Jacobian here.
    pub fn is_set(&self) -> bool {
        self.jac.is_some()
    }

    /// The Jacobian, when it is for the constraint rows `rows` near `z`.
    pub(super) fn take(&mut self, rows: &[usize], z: &[Real]) -> Option<DMatrix<Real>> {
        let near = self.z.len() == z.len()
            && self
                .z
                .iter()
                .zip(z)
                .all(|(a, b)| (a - b).abs() <= WARM_RADIUS);
        if near && self.rows == rows {
            self.jac.take()
        } else {
            None
        }
    }
}

/// Steps over which the residual must fall by [`STALL_FALL`] for the solve to go on.
const STALL_STEPS: usize = 2;
/// Relative fall of the residual norm over [`STALL_STEPS`] steps below which the solve stops:
/// the constraints then conflict or the measurements are not smooth there (a tape jumping
/// between section pieces), and more steps only spend time.
const STALL_FALL: Real = 0.01;

/// True when the residual norms `history` have stopped falling.
pub(super) fn stalled(history: &[Real]) -> bool {
    let n = history.len();
    n > STALL_STEPS && history[n - 1] > (1.0 - STALL_FALL) * history[n - 1 - STALL_STEPS]
}

/// Largest whitened step of one iteration (a trust region: the measurements are only locally
/// linear in the coordinates).
pub(super) const MAX_STEP: Real = 1.0;

/// The whitened radius of the plausible region of a space of `k` components: the Mahalanobis
/// distance within which a Gaussian population holds the share that lies within `sigmas`
/// standard deviations of the mean in one dimension (3: 99.73%), by the Wilson-Hilferty
/// approximation of the chi-square quantile. A box of `sigmas` per component would admit
/// bodies at `sigmas * sqrt(k)`, further from the data than any example; a ball of radius
/// `sigmas` would refuse most real bodies, whose distance grows like `sqrt(k)`.
pub fn mahalanobis_radius(sigmas: Real, k: usize) -> Real {
    if k == 0 || sigmas <= 0.0 {
        return 0.0;
    }
    // The share outside +-sigmas in one dimension is the chi-square's upper tail.
    let q = crate::stats::erfc(sigmas / std::f64::consts::SQRT_2).clamp(1e-300, 0.5 - 1e-12);
    let z = crate::stats::upper_quantile(q);
    let a = 2.0 / (9.0 * k as Real);
    let c = (1.0 - a + z * a.sqrt()).max(0.0);
    (k as Real * c * c * c).sqrt()
}

/// The damped minimum-norm step `dz = J^T (J J^T + mu I)^-1 r`, scaled into the trust region.
/// On the plausibility bound (`|z| = radius`), a step that would leave it is taken along the
/// bound instead (the Jacobian's outward part removed).
pub(super) fn damped_step(
    jac: &DMatrix<Real>,
    r: &DVector<Real>,
    z: &[Real],
    radius: Real,
    mu: Real,
) -> Option<DVector<Real>> {
    let step = |j: &DMatrix<Real>| -> Option<DVector<Real>> {
        let gram = j * j.transpose() + DMatrix::identity(j.nrows(), j.nrows()) * mu;
        Some(j.transpose() * gram.cholesky()?.solve(r))
    };
    let mut dz = step(jac)?;
    let zv = DVector::from_column_slice(z);
    let norm = zv.norm();
    if norm >= radius * (1.0 - 1e-9) && norm > 0.0 && dz.dot(&zv) > 0.0 {
        let n = zv / norm;
        let tangent = jac - (jac * &n) * n.transpose();
        dz = step(&tangent)?;
    }
    let len = dz.norm();
    Some(if len > MAX_STEP {
        dz * (MAX_STEP / len)
    } else {
        dz
    })
}

/// `z + dz`, brought back onto the plausibility bound (`|z| <= radius`) if it left it.
pub(super) fn add_bounded(z: &[Real], dz: &DVector<Real>, radius: Real) -> Vec<Real> {
    let v: Vec<Real> = z.iter().zip(dz.iter()).map(|(a, d)| a + d).collect();
    bounded(v, radius)
}

/// `z` scaled onto the ball `|z| <= radius` if it lies outside.
pub fn bounded(z: Vec<Real>, radius: Real) -> Vec<Real> {
    let n = z.iter().map(|x| x * x).sum::<Real>().sqrt();
    if n > radius && n > 0.0 {
        z.into_iter().map(|x| x * radius / n).collect()
    } else {
        z
    }
}

/// NaN (a measurement missing its landmarks) becomes 0 so regressions stay defined; such a
/// measurement is then constant and never a useful constraint.
pub(super) fn finite(v: Vec<Real>) -> Vec<Real> {
    v.into_iter()
        .map(|x| if x.is_finite() { x } else { 0.0 })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_plausible_radius_holds_a_gaussian_populations_share() {
        // One dimension: the radius is the sigmas themselves. The others against scipy's
        // chi2.ppf(erf(s / sqrt 2), k) ** 0.5: 3 sigma, 4 and 9 dof 4.031 and 5.026; 5 sigma,
        // 7 and 23 dof 6.464 and 8.491 (the approximation is 2% high that far in the tail).
        assert!((mahalanobis_radius(3.0, 1) - 3.0).abs() < 0.03);
        assert!((mahalanobis_radius(3.0, 4) - 4.031).abs() < 0.03);
        assert!((mahalanobis_radius(3.0, 9) - 5.026).abs() < 0.03);
        assert!((mahalanobis_radius(5.0, 7) - 6.464).abs() < 0.15);
        assert!((mahalanobis_radius(5.0, 23) - 8.491).abs() < 0.15);
        assert!(mahalanobis_radius(2.0, 9) < mahalanobis_radius(3.0, 9));
        assert_eq!(mahalanobis_radius(3.0, 0), 0.0);
    }

    #[test]
    fn a_step_on_the_bound_goes_along_it() {
        let jac = DMatrix::from_row_slice(1, 2, &[1.0, 0.0]);
        let r = DVector::from_vec(vec![1.0]);
        // At the bound along x, the step that wants +x is refused; inside it is taken.
        let on = damped_step(&jac, &r, &[2.0, 0.0], 2.0, 1e-9).unwrap();
        assert!(on.norm() < 1e-6, "{on}");
        let inside = damped_step(&jac, &r, &[1.0, 0.0], 2.0, 1e-9).unwrap();
        assert!((inside[0] - 1.0).abs() < 1e-6);
        assert_eq!(bounded(vec![3.0, 4.0], 1.0), vec![0.6, 0.8]);
    }

    #[test]
    fn a_residual_that_stops_falling_stalls() {
        assert!(!stalled(&[1.0, 0.5]));
        assert!(!stalled(&[1.0, 0.5, 0.4]));
        assert!(!stalled(&[0.1099, 0.1056, 0.1029, 0.1025]));
        assert!(stalled(&[0.1010, 0.1007, 0.1006]));
    }

    #[test]
    fn a_warm_jacobian_serves_only_the_same_rows_nearby() {
        let warm = || Warm {
            z: vec![0.0, 0.0],
            rows: vec![1, 4],
            jac: Some(DMatrix::identity(2, 2)),
        };
        assert!(warm().take(&[1, 4], &[0.9, -0.9]).is_some());
        assert!(warm().take(&[1, 5], &[0.0, 0.0]).is_none());
        assert!(warm().take(&[1, 4], &[1.5, 0.0]).is_none());
        assert!(warm().take(&[1, 4], &[0.0]).is_none());
        let mut w = warm();
        assert!(w.take(&[1, 4], &[0.0, 0.0]).is_some());
        assert!(!w.is_set(), "taken once");
    }
}
