//! The analyzer (thesis section 3.1): PCA over N normalized models of one topology.
//!
//! X is M x N (M = 3V coordinates, one example per column), mu its mean (eq. 3.2),
//! B = X - mu (eq. 3.3). The components are the eigenvectors of the covariance
//! C = B B^T / (N - 1) (eq. 3.4), found without ever forming the M x M matrix C: from the
//! N x N Gram matrix B^T B = V S^2 V^T the components are U = B V S^-1 and the eigenvalues of
//! C are S^2 / (N - 1) ([`Pca::fit`]). Numerical zeros (at most N - 1 eigenvalues can be
//! non-zero) are dropped, eigenvalues come sorted descending, and each component's sign is
//! fixed so that its largest-magnitude entry is positive.
//!
//! A = [`PcaModel::components`] is **k x M** (row i is component i, contiguous), as in the
//! thesis: y = A (x - mu) (eq. 3.1) and x = mu + A^T y (eq. 3.8).
//!
//! - [`select`]: the m-method (eqs. 3.5-3.6) and the other selection rules.
//! - [`quality`]: compactness, generalization and specificity curves.
//! - [`expand`]: the database expansion suggestion for a new model.
//! - [`thesis`]: the thesis's comparators (Jacobi, Householder + QL on the covariance) and its
//!   random test data (section 4.1.1).

pub mod data;
pub mod expand;
mod gram;
pub mod leak;
pub mod quality;
pub mod select;
pub mod thesis;

pub use data::DataMatrix;
pub use expand::{Expansion, Regions};
pub use quality::{Quality, QualityConfig};
pub use select::{MM_PER_UNIT, Rule, Selection};

use crate::error::{Error, Result};
use crate::geom::Vec3;
use crate::job::Job;

/// How to fit.
#[derive(Debug, Clone, PartialEq)]
pub struct PcaConfig {
    /// The selection rule (default: every component of at least [`DEFAULT_MIN_STD_MM`]).
    pub rule: Rule,
    /// Keep at most this many components.
    pub max_components: Option<usize>,
    /// Also report what the other rules would keep ([`Selection::alternatives`]). Costs one
    /// more M x N^2 product (the standardized Gram matrix).
    pub alternatives: bool,
}

/// The default selection: every component that moves the surface by at least this much
/// (per-vertex RMS standard deviation, mm). The thesis's 99% energy keeps a single component on
/// real bodies (overall size holds 99.2% of the variance of the 24 MakeHuman bodies), which
/// makes a database of one slider; a component that moves the body by under a millimetre is
/// one no artist can see. On the MakeHuman set this keeps 7 (low topology) and 10 (full).
pub const DEFAULT_MIN_STD_MM: f64 = 1.0;

impl Default for PcaConfig {
    fn default() -> Self {
        PcaConfig {
            rule: Rule::MinStd {
                mm: DEFAULT_MIN_STD_MM,
            },
            max_components: None,
            alternatives: false,
        }
    }
}

/// A fitted PCA space.
#[derive(Debug, Clone, PartialEq)]
pub struct PcaModel {
    mean: Vec<f64>,
    /// k x M, row-major.
    components: Vec<f64>,
    eigenvalues: Vec<f64>,
    energy: Vec<f64>,
    /// N x k, row-major.
    coords: Vec<f64>,
    selection: Selection,
    standardized: Option<Vec<f64>>,
}

/// The fitting entry points.
#[derive(Debug, Clone, Copy)]
pub struct Pca;

impl Pca {
    /// Fits a PCA to N models of one topology (each V positions).
    ///
    /// # Errors
    /// As [`DataMatrix::from_models`] (fewer than 2 models, differing vertex counts, NaN) and
    /// [`Pca::fit_owned`].
    ///
    /// # Performance
    /// Copies the positions once into the M x N matrix B, then as [`Pca::fit_owned`].
    pub fn fit(models: &[&[Vec3]], cfg: &PcaConfig, job: &Job) -> Result<PcaModel> {
        Self::fit_owned(DataMatrix::from_models(models)?, cfg, job)
    }

    /// Fits a PCA to a data matrix, leaving it untouched.
    ///
    /// # Errors
    /// As [`Pca::fit_owned`].
    ///
    /// # Performance
    /// One copy of X (the centring writes B), then as [`Pca::fit_owned`].
    pub fn fit_matrix(data: &DataMatrix, cfg: &PcaConfig, job: &Job) -> Result<PcaModel> {
        on_pool(|| {
            let (mean, b) = data.centered();
            gram::fit_centered(mean, b, data.rows(), data.cols(), cfg, job)
        })
    }

    /// Fits a PCA to a data matrix it consumes: B, then the components, are written over X's
    /// buffer, so the peak memory is X plus the N x N Gram matrix and small blocks.
    ///
    /// # Errors
    /// [`Error::Invalid`] for a bad selection rule or data with no variance;
    /// [`Error::Cancelled`] when the job is cancelled (checked between the stages).
    ///
    /// # Performance
    /// O(M N^2): the Gram matrix (M N^2 flops, lower triangle only), an N x N symmetric
    /// eigendecomposition, and the back-projection B V (2 M N k flops), all through faer's
    /// blocked, multi-threaded kernels. N = 500, M = 60000 (k = 470) took 0.53 s on two
    /// cores, numpy's fastest route 0.65 s in the same sitting (BENCHMARKS.md, `## PCA`).
    pub fn fit_owned(data: DataMatrix, cfg: &PcaConfig, job: &Job) -> Result<PcaModel> {
        on_pool(|| {
            let (m, n) = (data.rows(), data.cols());
            let (mean, b) = data.into_centered();
            gram::fit_centered(mean, b, m, n, cfg, job)
        })
    }
}

/// Runs `f` on a thread of rayon's pool (in place when already on one).
///
/// Why: a fit makes five parallel passes with sequential work between them. Called from
/// outside the pool, each pass queues its work for the pool, wakes a worker and puts the
/// caller to sleep until the pass ends; on the pool, the calling thread takes part in each
/// pass itself and only its partner has to wake. N = 100, M = 2000, alternating runs: 3.19-3.66 ms median
/// outside, 2.93-3.09 ms on the pool.
fn on_pool<R: Send>(f: impl FnOnce() -> R + Send) -> R {
    rayon::scope(|_| f())
}

impl PcaModel {
    /// Assembles a model from stored parts (the database file), checking every shape.
    ///
    /// # Errors
    /// [`Error::Invalid`] naming the part whose size does not fit the others, an eigenvalue
    /// that is not positive and finite or not descending, or a non-finite value.
    pub fn from_parts(
        mean: Vec<f64>,
        components: Vec<f64>,
        eigenvalues: Vec<f64>,
        coords: Vec<f64>,
        selection: Selection,
        standardized: Option<Vec<f64>>,
    ) -> Result<Self> {
        let bad = |msg: String| {
            Error::invalid(
                "PCA model",
                msg,
                "the database is inconsistent; run `populace analyze` again",
            )
        };
        let (m, k) = (mean.len(), selection.kept);
        if m == 0 {
            return Err(bad("the mean is empty".into()));
        }
        if k == 0 || k > eigenvalues.len() {
            return Err(bad(format!(
                "{k} components kept but {} eigenvalues stored",
                eigenvalues.len()
            )));
        }
        if components.len() != k * m {
            return Err(bad(format!(
                "components hold {} values, expected {k} x {m}",
                components.len()
            )));
        }
        if coords.is_empty() || !coords.len().is_multiple_of(k) {
            return Err(bad(format!(
                "example coordinates hold {} values, not a multiple of {k}",
                coords.len()
            )));
        }
        if eigenvalues.iter().any(|l| !(l.is_finite() && *l > 0.0))
            || eigenvalues.windows(2).any(|w| w[1] > w[0])
        {
            return Err(bad(
                "eigenvalues must be positive, finite and descending".into()
            ));
        }
        if !(all_finite(&mean) && all_finite(&components) && all_finite(&coords)) {
            return Err(bad(
                "a non-finite value in the mean, components or coordinates".into(),
            ));
        }
        let energy = select::cumulative_energy(&eigenvalues);
        Ok(PcaModel {
            mean,
            components,
            eigenvalues,
            energy,
            coords,
            selection,
            standardized,
        })
    }

    /// The same space with another selection: `rule` and `cap` applied to the stored
    /// eigenvalues, keeping the first components (so fit once with every component, e.g.
    /// `Rule::Energy { threshold: 1.0 }`, then choose).
    ///
    /// # Errors
    /// [`Error::Invalid`] for a bad rule, a standardized rule when the fit did not compute
    /// the standardized eigenvalues, or a rule asking for more components than this model keeps.
    pub fn reselect(&self, rule: &Rule, cap: Option<usize>, alternatives: bool) -> Result<Self> {
        let sel = select::select(
            rule,
            cap,
            &self.eigenvalues,
            self.standardized.as_deref(),
            self.vertex_count(),
            alternatives,
        )?;
        let (k0, k) = (self.kept(), sel.kept);
        if k > k0 {
            return Err(Error::invalid(
                "component selection",
                format!("{rule} keeps {k} components but the fit kept only {k0}"),
                "fit with every component (energy 1.0), then select",
            ));
        }
        let n = self.example_count();
        let coords = (0..n)
            .flat_map(|j| self.example_coords(j)[..k].iter().copied())
            .collect();
        Ok(PcaModel {
            mean: self.mean.clone(),
            components: self.components[..k * self.dimension()].to_vec(),
            eigenvalues: self.eigenvalues.clone(),
            energy: self.energy.clone(),
            coords,
            selection: sel,
            standardized: self.standardized.clone(),
        })
    }

    /// The eigenvalues of the standardized data (correlation-matrix PCA), when the fit
    /// computed them (standardized rule or alternatives).
    pub fn standardized_eigenvalues(&self) -> Option<&[f64]> {
        self.standardized.as_deref()
    }

    /// M, the dimension (3 x vertices).
    pub fn dimension(&self) -> usize {
        self.mean.len()
    }

    /// V, the vertex count (M / 3 for models; data that are not 3D points has no vertices).
    pub fn vertex_count(&self) -> usize {
        self.mean.len() / 3
    }

    /// k, the number of components kept.
    pub fn kept(&self) -> usize {
        self.selection.kept
    }

    /// N, the number of examples fitted.
    pub fn example_count(&self) -> usize {
        self.coords.len() / self.kept()
    }

    /// The mean mu (M values).
    pub fn mean(&self) -> &[f64] {
        &self.mean
    }

    /// A, k x M row-major: component i is `components()[i*M..(i+1)*M]`, unit length.
    pub fn components(&self) -> &[f64] {
        &self.components
    }

    /// Component `i` (M values).
    pub fn component(&self, i: usize) -> &[f64] {
        let m = self.dimension();
        &self.components[i * m..(i + 1) * m]
    }

    /// Every non-zero eigenvalue of the covariance B B^T / (N - 1), descending (units^2);
    /// the first [`PcaModel::kept`] belong to the kept components.
    pub fn eigenvalues(&self) -> &[f64] {
        &self.eigenvalues
    }

    /// Cumulative energy of [`PcaModel::eigenvalues`] (eqs. 3.5-3.6, as fractions).
    pub fn energy(&self) -> &[f64] {
        &self.energy
    }

    /// The examples' coordinates y, N x k row-major.
    pub fn coords(&self) -> &[f64] {
        &self.coords
    }

    /// Example `j`'s coordinates y_j = A (x_j - mu).
    pub fn example_coords(&self, j: usize) -> &[f64] {
        let k = self.kept();
        &self.coords[j * k..(j + 1) * k]
    }

    /// What was kept and why.
    pub fn selection(&self) -> &Selection {
        &self.selection
    }

    /// y = A (x - mu) (eq. 3.1) for a model in the fitted topology.
    ///
    /// # Errors
    /// [`Error::Invalid`] when the vertex count differs or a coordinate is not finite.
    pub fn project(&self, positions: &[Vec3]) -> Result<Vec<f64>> {
        if 3 * positions.len() != self.dimension() {
            return Err(Error::invalid(
                "PCA projection",
                format!(
                    "the model has {} vertices but the PCA space has {}",
                    positions.len(),
                    self.vertex_count()
                ),
                "project models normalized to the database's reference topology",
            ));
        }
        let flat: Vec<f64> = positions.iter().flat_map(|p| [p.x, p.y, p.z]).collect();
        self.project_flat(&flat)
    }

    /// As [`PcaModel::project`] on M flat coordinates.
    ///
    /// # Errors
    /// [`Error::Invalid`] for a wrong length or a non-finite value.
    pub fn project_flat(&self, x: &[f64]) -> Result<Vec<f64>> {
        if x.len() != self.dimension() {
            return Err(Error::invalid(
                "PCA projection",
                format!(
                    "{} coordinates given, the space has {}",
                    x.len(),
                    self.dimension()
                ),
                "give 3 coordinates per vertex of the reference topology",
            ));
        }
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            return Err(Error::invalid(
                "PCA projection",
                format!("vertex {} has a non-finite coordinate", i / 3),
                "repair or re-normalize the model",
            ));
        }
        let d: Vec<f64> = x.iter().zip(&self.mean).map(|(a, m)| a - m).collect();
        Ok((0..self.kept())
            .map(|i| dot(self.component(i), &d))
            .collect())
    }

    /// x = mu + A^T y (eq. 3.8) as positions; `y` may be shorter than k (the missing
    /// coordinates are 0).
    ///
    /// # Errors
    /// [`Error::Invalid`] when `y` has more than k values or a non-finite one.
    pub fn reconstruct(&self, y: &[f64]) -> Result<Vec<Vec3>> {
        let x = self.reconstruct_flat(y)?;
        Ok(x.chunks_exact(3)
            .map(|c| Vec3::new(c[0], c[1], c[2]))
            .collect())
    }

    /// As [`PcaModel::reconstruct`], as M flat coordinates.
    ///
    /// # Errors
    /// As [`PcaModel::reconstruct`].
    pub fn reconstruct_flat(&self, y: &[f64]) -> Result<Vec<f64>> {
        if y.len() > self.kept() || y.iter().any(|v| !v.is_finite()) {
            return Err(Error::invalid(
                "PCA reconstruction",
                format!(
                    "{} coordinates given (finite values, at most {} expected)",
                    y.len(),
                    self.kept()
                ),
                "give one finite value per kept component",
            ));
        }
        Ok(combine(&self.mean, &self.components, y))
    }
}

/// `mean + sum_i y_i * components[i]` with `components` row-major (one row of `mean.len()`
/// values per coordinate; extra coordinates are ignored).
///
/// # Performance
/// Memory-bound: each component is read once, while the output is built in blocks that stay
/// in the L1 cache (a row-at-a-time loop re-reads and re-writes the whole output once per
/// component); blocks run on all threads for large outputs. About numpy's `mean + A.T @ y`.
pub fn combine(mean: &[f64], components: &[f64], y: &[f64]) -> Vec<f64> {
    use rayon::prelude::*;
    const BLOCK: usize = 1024;
    let m = mean.len();
    let used: Vec<(usize, f64)> = y
        .iter()
        .copied()
        .enumerate()
        .take(components.len() / m.max(1))
        .filter(|(_, v)| *v != 0.0)
        .collect();
    let mut x = mean.to_vec();
    let block = |(b, xs): (usize, &mut [f64])| {
        let start = b * BLOCK;
        for &(i, yi) in &used {
            let row = &components[i * m + start..i * m + start + xs.len()];
            for (a, c) in xs.iter_mut().zip(row) {
                *a += yi * c;
            }
        }
    };
    if m >= 16 * BLOCK {
        x.par_chunks_mut(BLOCK).enumerate().for_each(block);
    } else {
        x.chunks_mut(BLOCK).enumerate().for_each(block);
    }
    x
}

/// The dot product of two equally long slices.
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Whether every value is finite, in 8 independent lanes so that it vectorizes (x * 0 is 0
/// for a finite x and NaN otherwise, and a NaN survives the sums).
fn all_finite(v: &[f64]) -> bool {
    let mut lanes = [0.0f64; 8];
    let mut blocks = v.chunks_exact(8);
    for blk in &mut blocks {
        for (l, x) in lanes.iter_mut().zip(blk) {
            *l += x * 0.0;
        }
    }
    lanes
        .iter()
        .chain(blocks.remainder())
        .all(|x| x.is_finite())
}

#[cfg(test)]
mod tests;
