//! The constrained mapping: move measurements to targets in cm while pinning others, inside
//! the PCA space.
//!
//! Work is done in whitened coordinates `z = y / sigma`, where the smallest change `|dz|` is the
//! most plausible one (the Mahalanobis norm of the data), so unpinned measurements follow the
//! data's correlations. Each step solves the linearized constraints `J dz = r` for the
//! minimum-norm `dz` (`r` = what the targets and pins still miss, measured on the synthesized
//! mesh). The first step uses the regression of measurements on the examples' coordinates
//! (Allen et al. 2003); the following are Gauss-Newton steps with the measurements' own
//! Jacobian (finite differences at the mean, learned once), updated by Broyden's rule as the
//! body moves. Components that would leave `|z_i| <= bound` are clamped at the bound and
//! dropped from the next steps; the solution says which. A solve that stalls more than 2 mm
//! short of its targets (or lets a pin drift that far) with nothing clamped is retried in
//! stages (a third of the way, two thirds, all), and a solve can start from the Jacobian the
//! previous one left ([`Warm`]).

use super::ShapeSpace;
use super::regression::LinearMap;
use crate::error::{Error, Result};
use crate::geom::{Real, Vec3};
use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;
use std::collections::BTreeMap;

mod expected;
mod staged;
mod step;
pub use step::Warm;
use step::{add_bounded, damped_step, finite, stalled};
pub use step::{bounded, mahalanobis_radius};

/// Settings of a solve.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SolveConfig {
    /// The plausibility bound, in standard deviations as of one dimension (3: the share of a
    /// Gaussian population within 3 sigma, 99.73%), on the body's Mahalanobis distance from
    /// the mean ([`mahalanobis_radius`]): the data's own measure of how unusual a body is.
    pub bound: Real,
    /// Most Gauss-Newton steps. A solve that pushes components to the bound can crawl (each
    /// step cut to the trust region gains about 1%) and still converge: on the MakeHuman
    /// bodies arm length -3 cm needed up to 60 on 5 of 24 bodies.
    pub max_steps: usize,
    /// Stop when every target and pin is met within this (cm).
    pub tolerance_cm: Real,
}

impl Default for SolveConfig {
    fn default() -> Self {
        SolveConfig {
            // Five standard deviations as of one dimension (6.6 in whitened units for seven
            // components): on the MakeHuman bodies, the heaviest, left out of a database of
            // the other 23, lies beyond their 4-sigma radius (chosen looking at that
            // leave-one-out). The bound is a guard against absurd bodies (a 10 m stature),
            // not a model of who exists: 24 examples do not tell where the population ends.
            bound: 5.0,
            max_steps: 60,
            tolerance_cm: 0.02,
        }
    }
}

/// The learned part of the mapping: the regression start and the measurement Jacobian.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ConstrainedMapping {
    /// Measurements (cm, kg, ...) as a linear function of whitened coordinates `z`, fitted to
    /// the examples.
    pub regression: LinearMap,
    /// d(measurement)/dz at the mean, P x k row-major.
    pub jacobian: Vec<Real>,
    /// Number of measurements P.
    pub measurements: usize,
}

/// A request: targets and pins by measurement name.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Request {
    /// Measurements to move, with their targets (in the measurement's unit).
    pub targets: BTreeMap<String, Real>,
    /// Measurements to keep at their current value.
    pub pinned: Vec<String>,
}

/// What a solve reached.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Solution {
    /// The coordinates found.
    pub y: Vec<Real>,
    /// (name, target, reached) for each target.
    pub targets: Vec<(String, Real, Real)>,
    /// (name, before, after) for each pin.
    pub pinned: Vec<(String, Real, Real)>,
    /// Every measurement before and after: (name, before, after).
    pub measurements: Vec<(String, Real, Real)>,
    /// True when the body ended on (or within 2% of) the plausibility bound.
    pub at_bound: bool,
    /// The body's Mahalanobis distance from the mean (whitened units), and the bound's.
    pub distance: (Real, Real),
    /// Steps taken.
    pub steps: usize,
    /// True when every target and pin is met within the tolerance.
    pub converged: bool,
}

impl Solution {
    /// Largest |reached - target| over the targets (measurement units).
    pub fn target_error(&self) -> Real {
        self.targets
            .iter()
            .map(|(_, t, r)| (t - r).abs())
            .fold(0.0, Real::max)
    }

    /// Largest drift of a pinned measurement (measurement units).
    pub fn pinned_drift(&self) -> Real {
        self.pinned
            .iter()
            .map(|(_, a, b)| (a - b).abs())
            .fold(0.0, Real::max)
    }
}

/// Measurements a request pins by default, so a slider moves what it says: moving a length
/// (stature, a limb) pins every girth, so the body grows without getting fatter, while the
/// other lengths follow the data's proportions; moving a girth pins every length, so the body
/// gets fuller without changing height, while the other girths follow the data's correlations
/// (a fuller waist comes with fuller hips). Volume, mass and BMI always follow.
pub fn default_pins(space: &ShapeSpace, targets: &BTreeMap<String, Real>) -> Vec<String> {
    use crate::measure::Kind;
    let defs = space.measurer().definitions();
    let is_girth = |k: &Kind| matches!(k, Kind::Girth(_));
    let is_length = |k: &Kind| matches!(k, Kind::Stature | Kind::Path(_) | Kind::Height(_));
    let moves_length = defs
        .iter()
        .any(|d| targets.contains_key(&d.name) && is_length(&d.kind));
    let moves_girth = defs
        .iter()
        .any(|d| targets.contains_key(&d.name) && is_girth(&d.kind));
    defs.iter()
        .filter(|d| !targets.contains_key(&d.name))
        .filter(|d| (moves_length && is_girth(&d.kind)) || (moves_girth && is_length(&d.kind)))
        .map(|d| d.name.clone())
        .collect()
}

/// Coordinates `y` brought within the plausibility bound of `bound` standard deviations
/// ([`SolveConfig::bound`]), scaled towards the mean if they lie outside.
pub fn within_bound(space: &ShapeSpace, y: Vec<Real>, bound: Real) -> Vec<Real> {
    let sigma = space.sigma();
    let z: Vec<Real> = y.iter().zip(sigma).map(|(a, s)| a / s).collect();
    let radius = mahalanobis_radius(bound, sigma.len());
    bounded(z, radius)
        .iter()
        .zip(sigma)
        .map(|(a, s)| a * s)
        .collect()
}

/// A body this close to the bound (as a fraction of its radius) is held by it: a step that
/// leaves the ball is brought back onto it, which disturbs what the step had met, so a solve
/// against the bound stalls just inside it.
const AT_BOUND: Real = 0.98;

/// Relative finite-difference step in whitened units.
const FD_STEP: Real = 0.05;
/// Ridge of the regression in whitened units (the examples' z have unit variance).
const RIDGE: Real = 1e-3;

impl ConstrainedMapping {
    /// Learns the mapping from the examples' coordinates `examples` (N vectors of k).
    ///
    /// # Errors
    /// [`Error::Invalid`] with fewer than 3 examples or coordinates of the wrong length.
    pub fn learn(space: &ShapeSpace, examples: &[Vec<Real>]) -> Result<ConstrainedMapping> {
        let k = space.dim();
        if examples.len() < 3 || examples.iter().any(|y| y.len() < k) {
            return Err(Error::invalid(
                "constrained mapping",
                format!("{} examples", examples.len()),
                "analyze at least 3 examples",
            ));
        }
        let z: Vec<Vec<Real>> = examples
            .iter()
            .map(|y| (0..k).map(|i| y[i] / space.sigma()[i]).collect())
            .collect();
        let m: Vec<Vec<Real>> = examples
            .iter()
            .map(|y| finite(space.measure(y).values))
            .collect();
        let regression = LinearMap::fit(&z, &m, RIDGE)?;
        let base = finite(space.measure(&vec![0.0; k]).values);
        let p = base.len();
        let mut jacobian = vec![0.0; p * k];
        for i in 0..k {
            let mut y = vec![0.0; k];
            y[i] = FD_STEP * space.sigma()[i];
            let plus = finite(space.measure(&y).values);
            y[i] = -FD_STEP * space.sigma()[i];
            let minus = finite(space.measure(&y).values);
            for r in 0..p {
                jacobian[r * k + i] = (plus[r] - minus[r]) / (2.0 * FD_STEP);
            }
        }
        Ok(ConstrainedMapping {
            regression,
            jacobian,
            measurements: p,
        })
    }

    /// Moves the body at `y0` to meet `request`.
    ///
    /// # Errors
    /// [`Error::Invalid`] for an unknown measurement name or one that cannot be measured.
    pub fn solve(
        &self,
        space: &ShapeSpace,
        y0: &[Real],
        request: &Request,
        cfg: &SolveConfig,
    ) -> Result<Solution> {
        self.solve_warm(space, y0, request, cfg, &mut Warm::default())
    }

    /// One solve from `y0` (measured: `start`), pins held at `before` (the measurements of
    /// the body the request started from: `start` itself unless staged).
    #[allow(clippy::too_many_arguments)] // The two measurement sets differ only when staged.
    fn solve_from(
        &self,
        space: &ShapeSpace,
        y0: &[Real],
        start: &[Real],
        before: &[Real],
        request: &Request,
        cfg: &SolveConfig,
        warm: &mut Warm,
    ) -> Result<Solution> {
        let k = space.dim();
        let sigma = space.sigma();
        let defs = space.measurer().definitions();
        // Constraint rows: targets, then pins.
        let mut rows: Vec<(usize, Real)> = Vec::new();
        for (name, &t) in &request.targets {
            let i = space.measurement_index(name)?;
            if !start[i].is_finite() {
                return Err(Error::invalid(
                    format!("target {name}"),
                    "cannot be measured on this body",
                    "check its landmarks and contours",
                ));
            }
            rows.push((i, t));
        }
        let n_targets = rows.len();
        for name in &request.pinned {
            let i = space.measurement_index(name)?;
            if before[i].is_finite() && !request.targets.contains_key(name) {
                rows.push((i, before[i]));
            }
        }
        let radius = mahalanobis_radius(cfg.bound, k);
        let mut z: Vec<Real> = bounded(
            (0..k)
                .map(|i| y0.get(i).copied().unwrap_or(0.0) / sigma[i])
                .collect(),
            radius,
        );
        let mut which = vec![false; defs.len()];
        for &(i, _) in &rows {
            which[i] = true;
        }
        let measure_z = |z: &[Real]| {
            let y: Vec<Real> = z.iter().zip(sigma).map(|(a, s)| a * s).collect();
            space.measure_values(&y, &which)
        };
        let resid = |m: &[Real]| DVector::from_fn(rows.len(), |i, _| rows[i].1 - m[rows[i].0]);
        // The start body is `y0` itself unless a coordinate was clamped: reuse its measurements.
        let unclamped = y0.len() <= k
            && y0
                .iter()
                .zip(sigma)
                .map(|(y, s)| (y / s).powi(2))
                .sum::<Real>()
                .sqrt()
                <= radius;
        let mut m = if unclamped {
            start.to_vec()
        } else {
            measure_z(&z)
        };
        let mut r = resid(&m);
        let row_ids: Vec<usize> = rows.iter().map(|r| r.0).collect();
        let warm_jac = warm.take(&row_ids, &z);
        // The regression's step first (Allen et al.'s linear model of the examples): it also
        // helps after a warm start, the examples' correlations being a good first guess.
        let reg = DMatrix::from_fn(rows.len(), k, |a, b| self.regression.gradient(rows[a].0)[b]);
        if let Some(dz) = damped_step(&reg, &r, &z, radius, 1e-6) {
            let z_new = add_bounded(&z, &dz, radius);
            let m_new = measure_z(&z_new);
            let r_new = resid(&m_new);
            if r_new.norm() < r.norm() {
                (z, m, r) = (z_new, m_new, r_new);
            }
        }
        // Then Levenberg-Marquardt on the true measurements, with their Jacobian at this body
        // (one-sided differences) kept current by Broyden's rule.
        let fd_jacobian = |z: &[Real], m: &[Real]| {
            // One body per column, measured in parallel. The body is linear in z, so each
            // column's body is this body plus one scaled component: one pass over it, not k.
            let y: Vec<Real> = z.iter().zip(sigma).map(|(a, s)| a * s).collect();
            let x = space.synthesize(&y);
            let cols: Vec<Vec<Real>> = (0..k)
                .into_par_iter()
                .map(|b| {
                    let h = FD_STEP * sigma[b];
                    let moved: Vec<Vec3> = x
                        .iter()
                        .zip(space.component(b).chunks_exact(3))
                        .map(|(p, c)| p + h * Vec3::new(c[0], c[1], c[2]))
                        .collect();
                    space
                        .measurer()
                        .measure_selected(&moved, Some(&which))
                        .values
                })
                .collect();
            DMatrix::from_fn(rows.len(), k, |a, b| {
                (cols[b][rows[a].0] - m[rows[a].0]) / FD_STEP
            })
        };
        let (mut jac, mut fresh) = match warm_jac {
            Some(j) => (j, false),
            None => (fd_jacobian(&z, &m), true),
        };
        let initial_mu = |jac: &DMatrix<Real>| {
            1e-4 * (jac * jac.transpose()).trace().max(1e-12) / rows.len().max(1) as Real
        };
        let mut mu = initial_mu(&jac);
        let mut steps = 0;
        let mut converged = r.iter().all(|v| v.abs() <= cfg.tolerance_cm);
        // Residual norms after the last steps, to stop when they no longer fall. A step cut to
        // the trust region starts the window again: the residual then falls slowly because
        // the target is far, not because the constraints conflict.
        let mut history = vec![r.norm()];
        while !converged && steps < cfg.max_steps {
            steps += 1;
            let mut accepted = false;
            let mut limited = false;
            for _ in 0..8 {
                let Some(dz) = damped_step(&jac, &r, &z, radius, mu) else {
                    break;
                };
                limited = dz.norm() >= step::MAX_STEP * (1.0 - 1e-9);
                let z_new = add_bounded(&z, &dz, radius);
                let m_new = measure_z(&z_new);
                let r_new = resid(&m_new);
                if r_new.norm() < r.norm() {
                    let dzv = DVector::from_fn(k, |i, _| z_new[i] - z[i]);
                    let dm = &r - &r_new;
                    let n2 = dzv.norm_squared();
                    if n2 > 1e-18 {
                        jac += (&dm - &jac * &dzv) * dzv.transpose() / n2;
                    }
                    (z, m, r) = (z_new, m_new, r_new);
                    mu = (mu / 3.0).max(1e-12);
                    accepted = true;
                    fresh = false;
                    break;
                }
                mu *= 4.0;
            }
            converged = r.iter().all(|v| v.abs() <= cfg.tolerance_cm);
            if !accepted {
                // Broyden's estimate may have drifted from the true Jacobian: measure it again
                // here once before giving up.
                if fresh {
                    break;
                }
                jac = fd_jacobian(&z, &m);
                mu = initial_mu(&jac);
                fresh = true;
                continue;
            }
            if limited {
                history.clear();
            }
            history.push(r.norm());
            if stalled(&history) {
                break;
            }
        }
        *warm = Warm {
            z: z.clone(),
            rows: row_ids,
            jac: Some(jac),
        };
        let distance = z.iter().map(|x| x * x).sum::<Real>().sqrt();
        let y: Vec<Real> = (0..k).map(|i| z[i] * sigma[i]).collect();
        let m = space.measure(&y).values;
        let name = |i: usize| defs[i].name.clone();
        Ok(Solution {
            targets: rows[..n_targets]
                .iter()
                .map(|&(i, t)| (name(i), t, m[i]))
                .collect(),
            pinned: rows[n_targets..]
                .iter()
                .map(|&(i, _)| (name(i), before[i], m[i]))
                .collect(),
            measurements: (0..defs.len())
                .map(|i| (name(i), before[i], m[i]))
                .collect(),
            y,
            at_bound: distance >= radius * AT_BOUND,
            distance: (distance, radius),
            steps,
            converged,
        })
    }
}
