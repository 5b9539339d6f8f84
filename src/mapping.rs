//! Intuitive parameters mapped to principal components (thesis 3.3), so that a slider moves
//! what it says.
//!
//! - [`ga`]: the thesis's genetic algorithm (eq. 3.19), reproduced as designed, with its
//!   convergence recorded; its crosstalk (the thesis's "it also changes a lot of other stuff")
//!   is measured, not hidden.
//! - [`constrained`]: the mapping users get by default: move one measurement to a target in
//!   cm while pinning others, inside the PCA space, from a regression of measurements on the
//!   coordinates (Allen et al. 2003) refined by Gauss-Newton on the true measurements of the
//!   synthesized mesh, with a bound on `|y_i / sigma_i|` so the body stays plausible.
//! - [`artistic`]: annotations (`weight`, `muscle`, `orcish`, ...) to coordinates by linear
//!   regression and by a radial basis function network (the thesis's proposal), each with its
//!   leave-one-out error.
//!
//! All of it works on a [`ShapeSpace`]: the mean, the components and their standard deviations,
//! and a [`Measurer`] for the space's topology.

pub mod artistic;
pub mod constrained;
pub mod ga;
pub mod regression;
pub mod store;
mod support;

use crate::error::{Error, Result};
use crate::geom::{Real, Vec3};
use crate::measure::{Measurements, Measurer};
use std::sync::Arc;
use support::{SPARSE, SUPPORTS_KEPT, Scratch, Support, Supports};

/// A PCA shape space with measurements: what the mappings search.
#[derive(Debug, Clone)]
pub struct ShapeSpace {
    mean: Vec<Real>,
    /// k x M, row-major.
    components: Vec<Real>,
    sigma: Vec<Real>,
    measurer: Measurer,
    /// The support ([`Measurer::support`]) of each selection measured so far.
    supports: Supports,
}

impl ShapeSpace {
    /// A space of `mean` (M = 3V values), `components` (k x M, row-major), component standard
    /// deviations `sigma` (k), measured by `measurer` (built for the same topology).
    ///
    /// # Errors
    /// [`Error::Invalid`] when the sizes disagree.
    pub fn new(
        mean: Vec<Real>,
        components: Vec<Real>,
        sigma: Vec<Real>,
        measurer: Measurer,
    ) -> Result<Self> {
        let m = mean.len();
        if m == 0 || !m.is_multiple_of(3) || components.len() != sigma.len() * m {
            return Err(Error::invalid(
                "shape space",
                format!(
                    "mean of {m} values, {} component values for {} components",
                    components.len(),
                    sigma.len()
                ),
                "build the space from one PCA model",
            ));
        }
        Ok(ShapeSpace {
            mean,
            components,
            sigma,
            measurer,
            supports: Supports::default(),
        })
    }

    /// Component `i` (M values: x, y, z per vertex), one unit of coordinate `y_i`.
    ///
    /// # Panics
    /// When `i >= self.dim()`.
    pub fn component(&self, i: usize) -> &[Real] {
        let m = self.mean.len();
        &self.components[i * m..(i + 1) * m]
    }

    /// Number of components k.
    pub fn dim(&self) -> usize {
        self.sigma.len()
    }

    /// Standard deviation of each component.
    pub fn sigma(&self) -> &[Real] {
        &self.sigma
    }

    /// The measurer.
    pub fn measurer(&self) -> &Measurer {
        &self.measurer
    }

    /// The body at coordinates `y` (missing trailing coordinates are 0): `x = mean + A^T y`.
    ///
    /// # Performance
    /// Memory-bound: one pass over the components ([`crate::pca::combine`]; 0.3 ms for 40k
    /// values x 23 components on one core).
    pub fn synthesize(&self, y: &[Real]) -> Vec<Vec3> {
        crate::pca::combine(&self.mean, &self.components, y)
            .chunks_exact(3)
            .map(|c| Vec3::new(c[0], c[1], c[2]))
            .collect()
    }

    /// The measurements of the body at `y`.
    pub fn measure(&self, y: &[Real]) -> Measurements {
        self.measurer.measure(&self.synthesize(y))
    }

    /// Only the measurements marked in `which` (the others NaN).
    ///
    /// # Performance
    /// Synthesizes only the vertices those measurements read ([`Measurer::support`]): on the
    /// 13k-vertex MakeHuman database, stature with the arm length and the waist reads a tenth
    /// of the body.
    pub fn measure_selected(&self, y: &[Real], which: &[bool]) -> Measurements {
        Measurements {
            definitions: self.measurer.definitions().to_vec(),
            values: self.measure_values(y, which),
        }
    }

    /// [`ShapeSpace::measure_selected`]'s values alone (a search measures thousands of bodies
    /// and needs no copy of the definitions with each).
    pub fn measure_values(&self, y: &[Real], which: &[bool]) -> Vec<Real> {
        match self.support(which) {
            Some(s) => SPARSE.with(|buf| match buf.try_borrow_mut() {
                Ok(mut x) => self.measure_sparse(y, &s, which, &mut x),
                // Re-entered on this thread (a pool's thread taking another search's work
                // while it waits): a buffer of its own.
                Err(_) => self.measure_sparse(y, &s, which, &mut Scratch::default()),
            }),
            None => {
                self.measurer
                    .measure_selected(&self.synthesize(y), Some(which))
                    .values
            }
        }
    }

    /// Measures the body at `y` synthesized at the support `s` only, in `scratch`, whose body
    /// is zeros (or empty) on entry and on return: no allocation or clearing of a whole body
    /// per call.
    fn measure_sparse(
        &self,
        y: &[Real],
        s: &Support,
        which: &[bool],
        scratch: &mut Scratch,
    ) -> Vec<Real> {
        let n = self.mean.len() / 3;
        let x = &mut scratch.body;
        if x.len() != n {
            x.clear();
            x.resize(n, Vec3::zeros());
        }
        s.synthesize_into(y, x, &mut scratch.packed);
        let values = self.measurer.support_values(x, Some(which));
        s.clear(x);
        values
    }

    /// The body at `y` at the vertices the measurements marked in `which` read
    /// ([`Measurer::support_parts`]: of those that are only candidates for the lowest, the
    /// height; the other positions zero), and how many those are; `None` when they read the
    /// whole body. What [`ShapeSpace::measure_values`] measures.
    pub fn synthesize_support(&self, y: &[Real], which: &[bool]) -> Option<(Vec<Vec3>, usize)> {
        let s = self.support(which)?;
        let mut x = vec![Vec3::zeros(); self.mean.len() / 3];
        s.synthesize_into(y, &mut x, &mut Vec::new());
        Some((x, s.written()))
    }

    fn support(&self, which: &[bool]) -> Option<Arc<Support>> {
        let mut cache = self.supports.lock().unwrap_or_else(|e| e.into_inner());
        if let Some((_, s)) = cache.iter().find(|(w, _)| w == which) {
            return s.clone();
        }
        let s = self
            .measurer
            .support_parts(Some(which))
            .map(|(v, h)| Arc::new(Support::new(&self.mean, &self.components, v, h)));
        if cache.len() >= SUPPORTS_KEPT {
            cache.remove(0);
        }
        cache.push((which.to_vec(), s.clone()));
        s
    }

    /// Index of the measurement named `name`.
    ///
    /// # Errors
    /// [`Error::Invalid`] listing the known names.
    pub fn measurement_index(&self, name: &str) -> Result<usize> {
        let defs = self.measurer.definitions();
        crate::measure::find(defs, name)?;
        Ok(defs.iter().position(|d| d.name == name).unwrap_or(0))
    }
}
