//! Bodies synthesized at only the vertices a selection of measurements reads
//! ([`crate::measure::Measurer::support`]): the searches measure thousands of bodies three
//! measurements at a time, and on a 13k-vertex database those read a fraction of the body.

use crate::geom::{Real, Vec3};
use std::sync::{Arc, Mutex};

/// The vertices a selection reads, with the mean and each component at them packed
/// (`[component][vertex][xyz]`), so that a synthesis is k passes of `x += y_i c_i` over one
/// short contiguous array (vectorized) instead of gathers from k rows of the whole body; and
/// the vertices of which only the height is read (those that can be lowest), packed likewise
/// with their heights alone.
#[derive(Debug)]
pub(super) struct Support {
    /// The vertices read whole (sorted).
    pub vertices: Vec<u32>,
    /// The vertices of which only the height is read (sorted).
    pub heights: Vec<u32>,
    /// The mean at `vertices` (3 per vertex), then at `heights` (1 per vertex).
    mean: Vec<Real>,
    /// Component i at them, as the mean: `components[i * n..(i + 1) * n]`, n = `mean.len()`.
    components: Vec<Real>,
}

impl Support {
    /// Packs `mean` (M values) and `components` (k x M, row-major) at `vertices` (whole)
    /// and `heights` (y only).
    pub fn new(
        mean: &[Real],
        components: &[Real],
        vertices: Vec<u32>,
        heights: Vec<u32>,
    ) -> Support {
        let gather = |row: &[Real]| -> Vec<Real> {
            let whole = vertices
                .iter()
                .flat_map(|&v| row[3 * v as usize..3 * v as usize + 3].iter().copied());
            whole
                .chain(heights.iter().map(|&v| row[3 * v as usize + 1]))
                .collect()
        };
        Support {
            mean: gather(mean),
            components: components
                .chunks_exact(mean.len().max(1))
                .flat_map(gather)
                .collect(),
            vertices,
            heights,
        }
    }

    /// Sets [`Support::vertices`] of `x` to the body at `y` and the heights of
    /// [`Support::heights`] (their x and z are 0; missing coordinates are 0; the other
    /// vertices are left as they are), using `scratch` for the packed body. Each value is
    /// summed as a whole body's synthesis sums it (the mean, then `y_i c_i` for each non-zero
    /// `y_i` in order), so the positions are the same to the bit.
    pub fn synthesize_into(&self, y: &[Real], x: &mut [Vec3], scratch: &mut Vec<Real>) {
        let n = self.mean.len();
        scratch.clear();
        scratch.extend_from_slice(&self.mean);
        if n > 0 {
            for (c, &yi) in self.components.chunks_exact(n).zip(y) {
                if yi != 0.0 {
                    for (a, b) in scratch.iter_mut().zip(c) {
                        *a += yi * b;
                    }
                }
            }
        }
        let (whole, heights) = scratch.split_at(3 * self.vertices.len());
        for (&v, p) in self.vertices.iter().zip(whole.chunks_exact(3)) {
            x[v as usize] = Vec3::new(p[0], p[1], p[2]);
        }
        for (&v, &h) in self.heights.iter().zip(heights) {
            x[v as usize] = Vec3::new(0.0, h, 0.0);
        }
    }

    /// Sets the vertices this support writes back to zero.
    pub fn clear(&self, x: &mut [Vec3]) {
        for &v in self.vertices.iter().chain(&self.heights) {
            x[v as usize] = Vec3::zeros();
        }
    }

    /// Vertices written.
    pub fn written(&self) -> usize {
        self.vertices.len() + self.heights.len()
    }
}

/// A thread's buffers for sparse measuring: a whole body (zeros outside a measurement) and
/// the packed support's values.
#[derive(Debug, Default)]
pub(super) struct Scratch {
    /// The body, zeros but while in use.
    pub body: Vec<Vec3>,
    /// [`Support::synthesize_into`]'s packed values.
    pub packed: Vec<Real>,
}

/// Supports by selection; a search asks for one or two selections thousands of times.
pub(super) type Supports = Arc<Mutex<Vec<(Vec<bool>, Option<Arc<Support>>)>>>;

/// Selections whose support is remembered.
pub(super) const SUPPORTS_KEPT: usize = 8;

thread_local! {
    /// Each thread's buffers for [`super::ShapeSpace::measure_values`].
    pub(super) static SPARSE: std::cell::RefCell<Scratch> =
        std::cell::RefCell::new(Scratch::default());
}
