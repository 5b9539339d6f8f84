//! The solve a user gets: warm-started from the previous one, and retried in stages when it
//! stalls short of its targets.

use super::{ConstrainedMapping, Request, ShapeSpace, Solution, SolveConfig, Warm};
use crate::error::Result;
use crate::geom::Real;

impl ConstrainedMapping {
    /// [`ConstrainedMapping::solve`], starting from the Jacobian `warm` kept by the previous
    /// solve when it was for the same measurements at a nearby body (a slider dragged a step
    /// further), and leaving this solve's Jacobian there for the next one.
    ///
    /// # Errors
    /// As [`ConstrainedMapping::solve`].
    pub fn solve_warm(
        &self,
        space: &ShapeSpace,
        y0: &[Real],
        request: &Request,
        cfg: &SolveConfig,
        warm: &mut Warm,
    ) -> Result<Solution> {
        let before = space.measure(y0).values;
        let sol = self.solve_from(space, y0, &before, &before, request, cfg, warm)?;
        let material = sol.target_error() > RETRY_MISS || sol.pinned_drift() > RETRY_MISS;
        if sol.converged || !material || sol.at_bound || sol.targets.is_empty() {
            return Ok(sol);
        }
        // A solve that stalled well short of its targets with no component at the bound met a
        // kink of the girths (a tape changing section pieces) on the way: go in stages, each
        // from the last, holding the pins at the start body's values throughout.
        let mut y = y0.to_vec();
        let mut staged = None;
        for s in 1..=HOMOTOPY_STAGES {
            let f = s as Real / HOMOTOPY_STAGES as Real;
            let targets = sol
                .targets
                .iter()
                .map(|(n, t, _)| {
                    let i = space.measurement_index(n).unwrap_or(0);
                    (n.clone(), before[i] + (t - before[i]) * f)
                })
                .collect();
            let stage = Request {
                targets,
                pinned: request.pinned.clone(),
            };
            let start = space.measure(&y).values;
            let st = self.solve_from(space, &y, &start, &before, &stage, cfg, warm)?;
            y.clone_from(&st.y);
            staged = Some(st);
        }
        Ok(match staged {
            Some(st) if residual(&st) < residual(&sol) => Solution {
                steps: st.steps + sol.steps,
                ..st
            },
            _ => sol,
        })
    }
}

/// Stages of the retry of a stalled solve.
const HOMOTOPY_STAGES: usize = 3;

/// A stalled solve is retried only when it misses a target, or lets a pin drift, by more than
/// this (cm): half the ISO 20685-1 allowance for lengths. Smaller stalls (a slider's 1 cm step
/// ending 0.1 mm off) are as good as a user can see, and a retry would triple their time.
const RETRY_MISS: Real = 0.2;

/// Root-sum-square of what a solution misses: targets and pin drifts.
fn residual(s: &Solution) -> Real {
    s.targets
        .iter()
        .map(|(_, t, r)| (t - r).powi(2))
        .chain(s.pinned.iter().map(|(_, a, b)| (a - b).powi(2)))
        .sum::<Real>()
        .sqrt()
}
