//! One step of the constrained solve: the damped minimum-norm step, the stall test, and the
//! Jacobian a solve hands to the next.

use super::SolveConfig;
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

/// The damped minimum-norm step `dz = J^T (J J^T + mu I)^-1 r` over the components that are not
/// held at the bound by it, scaled into the trust region.
pub(super) fn damped_step(
    jac: &DMatrix<Real>,
    r: &DVector<Real>,
    z: &[Real],
    cfg: &SolveConfig,
    mu: Real,
) -> Option<DVector<Real>> {
    let k = z.len();
    let mut free = vec![true; k];
    for _ in 0..3 {
        let jf = DMatrix::from_fn(
            jac.nrows(),
            k,
            |a, b| if free[b] { jac[(a, b)] } else { 0.0 },
        );
        let gram = &jf * jf.transpose() + DMatrix::identity(jac.nrows(), jac.nrows()) * mu;
        let dz = jf.transpose() * gram.cholesky()?.solve(r);
        // Components at the bound that the step pushes further out are held.
        let mut changed = false;
        for i in 0..k {
            if free[i] && z[i].abs() >= cfg.bound - 1e-12 && dz[i] * z[i] > 0.0 {
                free[i] = false;
                changed = true;
            }
        }
        if !changed {
            let n = dz.norm();
            return Some(if n > MAX_STEP {
                dz * (MAX_STEP / n)
            } else {
                dz
            });
        }
    }
    None
}

pub(super) fn add_clamped(z: &[Real], dz: &DVector<Real>, bound: Real) -> Vec<Real> {
    z.iter()
        .zip(dz.iter())
        .map(|(a, d)| (a + d).clamp(-bound, bound))
        .collect()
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
