//! The thesis's genetic algorithm for mapping a measurement to components (section 3.3.1).
//!
//! A specimen `s` weighs the coordinates `y` of one example, `c = s * y` (element-wise); its
//! body is `x = A^T c + mu`. Fitness (eq. 3.19) is `f(s) = |t - p| + sum_i |p_i - p'_i|`: the
//! distance of the learned measurement `p` from its target `t` (120% of the example's value)
//! plus how much every other measurement moved. Defaults are the thesis's Table 4.5:
//! population 1000, 100 crossovers and 100 random specimens per generation, mutation 50%.
//! The best specimen is kept until a better one appears (elitism), so best fitness never rises.

use super::ShapeSpace;
use crate::error::{Error, Result};
use crate::geom::Real;
use crate::job::Job;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use std::time::Instant;

/// The measurements the thesis mapped (section 4.8): height, arm length and stomach girth. A
/// run penalizes changes of the others among these (eq. 3.19's `p_i`); its report still shows
/// what every measurement did.
pub const THESIS_PARAMETERS: [&str; 3] = ["stature", "arm_length", "waist"];

/// Settings of the GA (the thesis's Table 4.5 by default).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GaConfig {
    /// Specimens per generation.
    pub population: usize,
    /// Children made by crossover per generation.
    pub crossovers: usize,
    /// Fresh random specimens per generation.
    pub randoms: usize,
    /// Probability that a specimen is mutated.
    pub mutation: Real,
    /// Generations.
    pub iterations: usize,
    /// Target as a multiple of the example's value.
    pub target_factor: Real,
    /// Random seed.
    pub seed: u64,
    /// The other parameters `p_i` of eq. 3.19 (default: [`THESIS_PARAMETERS`]).
    pub others: Vec<String>,
}

impl Default for GaConfig {
    fn default() -> Self {
        GaConfig {
            population: 1000,
            crossovers: 100,
            randoms: 100,
            mutation: 0.5,
            iterations: 100,
            target_factor: 1.2,
            seed: 7,
            others: THESIS_PARAMETERS.iter().map(|s| s.to_string()).collect(),
        }
    }
}

/// What a GA run found.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct GaResult {
    /// The measurement learned.
    pub parameter: String,
    /// Its value on the example and its target.
    pub start: Real,
    /// The target.
    pub target: Real,
    /// The best specimen (weights of the example's coordinates).
    pub weights: Vec<Real>,
    /// The coordinates it gives, `s * y`.
    pub coords: Vec<Real>,
    /// Best fitness after each generation.
    pub best_fitness: Vec<Real>,
    /// Seconds per generation.
    pub seconds: Vec<Real>,
    /// Specimens scored per generation: the new and the mutated (the unchanged survivors
    /// keep their scores).
    pub scored: Vec<usize>,
    /// Every measurement: (name, value on the example, value of the best body).
    pub measurements: Vec<(String, Real, Real)>,
}

impl GaResult {
    /// The same result with other timings (for comparing runs).
    pub fn with_seconds(mut self, seconds: &[Real]) -> Self {
        self.seconds = seconds.to_vec();
        self
    }

    /// Largest change (cm) of a measurement other than the learned one: the crosstalk.
    pub fn crosstalk_cm(&self) -> Real {
        self.measurements
            .iter()
            .filter(|(n, a, b)| *n != self.parameter && a.is_finite() && b.is_finite())
            .map(|(_, a, b)| (b - a).abs())
            .fold(0.0, Real::max)
    }
}

/// Runs the GA for measurement `parameter` from the example at coordinates `y`.
///
/// # Errors
/// [`Error::Invalid`] for an unknown measurement, a population of 0, or a learned measurement
/// that cannot be measured on the example; [`Error::Cancelled`] between generations.
///
/// # Performance
/// One synthesis (of the vertices the measurements read) and one measurement per new or
/// mutated specimen per generation, in parallel.
pub fn run(
    space: &ShapeSpace,
    y: &[Real],
    parameter: &str,
    cfg: &GaConfig,
    job: &Job,
) -> Result<GaResult> {
    let target_i = space.measurement_index(parameter)?;
    if cfg.population == 0 {
        return Err(Error::invalid(
            "GA",
            "population of 0",
            "use a population of at least 1",
        ));
    }
    let defs = space.measurer().definitions().to_vec();
    let mut others = vec![false; defs.len()];
    for o in &cfg.others {
        others[space.measurement_index(o)?] = true;
    }
    let base = space.measure(y).values;
    let start = base[target_i];
    if !start.is_finite() {
        return Err(Error::invalid(
            format!("GA {parameter}"),
            "the measurement is not defined on this model",
            "check its landmarks and contours",
        ));
    }
    let target = start * cfg.target_factor;
    let k = y.len().min(space.dim());
    let mut which = others.clone();
    which[target_i] = true;
    let fitness = |s: &[Real]| -> Real {
        let c: Vec<Real> = (0..k).map(|i| s[i] * y[i]).collect();
        let m = space.measure_values(&c, &which);
        let mut f = (target - m[target_i]).abs();
        for i in 0..m.len() {
            if i != target_i && others[i] && base[i].is_finite() {
                f += if m[i].is_finite() {
                    (base[i] - m[i]).abs()
                } else {
                    1e3
                };
            }
        }
        if f.is_finite() { f } else { Real::MAX }
    };
    let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
    let random_specimen = |rng: &mut ChaCha8Rng| -> Vec<Real> {
        (0..k).map(|_| rng.random_range(-1.0..3.0)).collect()
    };
    let mut pop: Vec<Vec<Real>> = std::iter::once(vec![1.0; k])
        .chain((1..cfg.population).map(|_| random_specimen(&mut rng)))
        .collect();
    let mut scores: Vec<Real> = pop.par_iter().map(|s| fitness(s)).collect();
    let mut best_fitness = Vec::with_capacity(cfg.iterations);
    let mut seconds = Vec::with_capacity(cfg.iterations);
    let mut scored = Vec::with_capacity(cfg.iterations);
    for it in 0..cfg.iterations {
        job.check()?;
        let t0 = Instant::now();
        let mut order: Vec<usize> = (0..pop.len()).collect();
        order.sort_by(|&a, &b| scores[a].total_cmp(&scores[b]).then(a.cmp(&b)));
        let keep = cfg
            .population
            .saturating_sub(cfg.crossovers + cfg.randoms)
            .max(1);
        let survivors: Vec<Vec<Real>> = order.iter().take(keep).map(|&i| pop[i].clone()).collect();
        let surv_scores: Vec<Real> = order.iter().take(keep).map(|&i| scores[i]).collect();
        let tournament = |rng: &mut ChaCha8Rng| -> usize {
            let (a, b) = (rng.random_range(0..keep), rng.random_range(0..keep));
            if surv_scores[a] <= surv_scores[b] {
                a
            } else {
                b
            }
        };
        let mut next = survivors.clone();
        // A survivor that is not mutated keeps its score: fitness is a function of the
        // specimen alone, so only the new and the changed are scored (about 600 of 1000 with
        // the thesis's settings).
        let mut known: Vec<Option<Real>> = surv_scores.iter().copied().map(Some).collect();
        while next.len() < keep + cfg.crossovers && next.len() < cfg.population {
            let (a, b) = (tournament(&mut rng), tournament(&mut rng));
            let child: Vec<Real> = (0..k)
                .map(|g| {
                    if rng.random_bool(0.5) {
                        survivors[a][g]
                    } else {
                        survivors[b][g]
                    }
                })
                .collect();
            next.push(child);
        }
        while next.len() < cfg.population {
            next.push(random_specimen(&mut rng));
        }
        known.resize(next.len(), None);
        // Mutation spares the best specimen (elitism).
        for (s, known) in next.iter_mut().zip(known.iter_mut()).skip(1) {
            if rng.random_bool(cfg.mutation.clamp(0.0, 1.0)) && k > 0 {
                let g = rng.random_range(0..k);
                let step: Real = rng.random_range(-0.5..0.5);
                s[g] += step;
                *known = None;
            }
        }
        pop = next;
        scored.push(known.iter().filter(|k| k.is_none()).count());
        scores = pop
            .par_iter()
            .zip(&known)
            .map(|(s, k)| k.unwrap_or_else(|| fitness(s)))
            .collect();
        let best = scores.iter().copied().fold(Real::INFINITY, Real::min);
        best_fitness.push(best);
        seconds.push(t0.elapsed().as_secs_f64());
        job.progress(
            it + 1,
            cfg.iterations,
            format!("GA {parameter}: best fitness {best:.3}"),
        );
    }
    let bi = (0..pop.len())
        .min_by(|&a, &b| scores[a].total_cmp(&scores[b]))
        .unwrap_or(0);
    let weights = pop[bi].clone();
    let coords: Vec<Real> = (0..k).map(|i| weights[i] * y[i]).collect();
    let after = space.measure(&coords).values;
    let measurements = defs
        .iter()
        .zip(base.iter().zip(&after))
        .map(|(d, (a, b))| (d.name.clone(), *a, *b))
        .collect();
    Ok(GaResult {
        parameter: parameter.to_string(),
        start,
        target,
        weights,
        coords,
        best_fitness,
        seconds,
        scored,
        measurements,
    })
}
