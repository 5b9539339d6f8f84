//! Synthesis (thesis 3.1, eq. 3.8): new bodies from coordinates, rigged like the reference.
//!
//! A body is `x = mean + A^T y` in the reference's topology; its skeleton is re-placed at the
//! joints the [`JointRegressor`] finds on it (learned once from the reference), with the
//! reference's skin weights, landmarks and animation clips carried over, so every clip of the
//! reference plays on every synthesized body. Random draws take `y_i ~ N(0, lambda_i)`
//! truncated at `+-k sigma_i`, seeded, optionally keeping a minimum distance between the
//! members of a batch so a crowd does not repeat itself.

use crate::error::{Error, Result};
use crate::geom::{Real, Vec3};
use crate::mapping::ShapeSpace;
use crate::model::{Model, MorphTarget};
use crate::rig::JointRegressor;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

mod rigger;
pub use rigger::{POSED_DEGREES, Rigged, Rigger};

/// Makes rigged bodies from coordinates.
#[derive(Debug, Clone)]
pub struct Synthesizer {
    space: ShapeSpace,
    rigger: Rigger,
}

impl Synthesizer {
    /// A synthesizer over `space`, rigging bodies like `reference` (same topology).
    ///
    /// # Errors
    /// [`Error::Invalid`] when the reference has no rig or its vertex count differs from the
    /// space's.
    pub fn new(space: ShapeSpace, reference: Model) -> Result<Synthesizer> {
        reference.require_rig()?;
        let v = space.synthesize(&[]).len();
        if v != reference.mesh.vertex_count() {
            return Err(Error::invalid(
                "synthesizer",
                format!(
                    "the space has {v} vertices, the reference {}",
                    reference.mesh.vertex_count()
                ),
                "use the reference the database was analyzed with",
            ));
        }
        Ok(Synthesizer {
            space,
            rigger: Rigger::new(reference)?,
        })
    }

    /// The shape space.
    pub fn space(&self) -> &ShapeSpace {
        &self.space
    }

    /// The reference.
    pub fn reference(&self) -> &Model {
        self.rigger.reference()
    }

    /// The joint regressor.
    pub fn regressor(&self) -> &JointRegressor {
        self.rigger.regressor()
    }

    /// The rigger (the reference and its joint regressor).
    pub fn rigger(&self) -> &Rigger {
        &self.rigger
    }

    /// The rigged body at coordinates `y`, named `name`.
    ///
    /// # Errors
    /// [`Error::Invalid`] if the re-placed skeleton is degenerate (it never is for bodies
    /// within the space's range).
    ///
    /// # Performance
    /// One pass over the components plus the joint rings: well under a millisecond for the
    /// 13k-vertex reference (BENCHMARKS.md, `populace bench synth`).
    pub fn synthesize(&self, y: &[Real], name: &str) -> Result<Model> {
        let positions = self.space.synthesize(y);
        self.rig_body(positions, name)
    }

    /// Rigs given positions (this topology) like the reference.
    ///
    /// # Errors
    /// As [`Synthesizer::synthesize`].
    pub fn rig_body(&self, positions: Vec<Vec3>, name: &str) -> Result<Model> {
        self.rigger.rig(positions, name)
    }

    /// The shape space as one rigged model: the mean body with one morph target per component,
    /// scaled by its standard deviation (`component_i * sigma_i`), so a morph weight of 1 is one
    /// standard deviation. Game engines and Blender synthesize by setting morph weights.
    ///
    /// # Errors
    /// As [`Synthesizer::synthesize`].
    pub fn shape_space_model(&self, name: &str) -> Result<Model> {
        let mut m = self.synthesize(&[], name)?;
        let k = self.space.dim();
        let zero = self.space.synthesize(&[]);
        for i in 0..k {
            let mut y = vec![0.0; k];
            y[i] = self.space.sigma()[i];
            let deltas = self
                .space
                .synthesize(&y)
                .iter()
                .zip(&zero)
                .map(|(a, b)| a - b)
                .collect();
            m.morphs.push(MorphTarget {
                name: format!("pc{:02}", i + 1),
                deltas,
            });
        }
        Ok(m)
    }
}

/// Settings of random draws.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DrawConfig {
    /// Truncation: `|y_i| <= k * sigma_i`.
    pub truncate: Real,
    /// Smallest distance between two members of a batch, in whitened units (0 = any).
    pub min_distance: Real,
    /// Seed.
    pub seed: u64,
}

impl Default for DrawConfig {
    fn default() -> Self {
        DrawConfig {
            truncate: 2.5,
            min_distance: 0.0,
            seed: 7,
        }
    }
}

/// Attempts per member before giving up on the minimum distance.
const MAX_TRIES: usize = 1000;

/// Draws `n` coordinate vectors `y_i ~ N(0, sigma_i^2)` truncated at `truncate * sigma_i`, each
/// at least `min_distance` (whitened) from the others. Deterministic for a seed: member `j` of
/// a batch does not depend on how many members are drawn after it.
///
/// # Errors
/// [`Error::Invalid`] when the minimum distance cannot be met (too many members for the space).
pub fn draw(sigma: &[Real], n: usize, cfg: &DrawConfig) -> Result<Vec<Vec<Real>>> {
    let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
    let mut out: Vec<Vec<Real>> = Vec::with_capacity(n);
    let mut whitened: Vec<Vec<Real>> = Vec::with_capacity(n);
    for j in 0..n {
        let mut placed = false;
        for _ in 0..MAX_TRIES {
            let z: Vec<Real> = sigma
                .iter()
                .map(|_| {
                    loop {
                        let v: Real = StandardNormal.sample(&mut rng);
                        if v.abs() <= cfg.truncate {
                            break v;
                        }
                    }
                })
                .collect();
            let far = whitened.iter().all(|w| {
                w.iter()
                    .zip(&z)
                    .map(|(a, b)| (a - b).powi(2))
                    .sum::<Real>()
                    .sqrt()
                    >= cfg.min_distance
            });
            if far {
                out.push(z.iter().zip(sigma).map(|(a, s)| a * s).collect());
                whitened.push(z);
                placed = true;
                break;
            }
        }
        if !placed {
            return Err(Error::invalid(
                "random draw",
                format!(
                    "member {j} could not be placed {:.2} sigma away from the {} others",
                    cfg.min_distance, j
                ),
                "lower --min-distance or draw fewer bodies",
            ));
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_are_seeded_truncated_and_spread() {
        let sigma = [2.0, 1.0, 0.5];
        let cfg = DrawConfig {
            truncate: 2.0,
            min_distance: 0.5,
            seed: 3,
        };
        let a = draw(&sigma, 20, &cfg).unwrap();
        let b = draw(&sigma, 25, &cfg).unwrap();
        assert_eq!(a[..], b[..20], "a prefix does not depend on the count");
        for y in &a {
            for (v, s) in y.iter().zip(&sigma) {
                assert!(v.abs() <= 2.0 * s + 1e-12);
            }
        }
        for i in 0..a.len() {
            for j in 0..i {
                let d: f64 = a[i]
                    .iter()
                    .zip(&a[j])
                    .zip(&sigma)
                    .map(|((x, y), s)| ((x - y) / s).powi(2))
                    .sum::<f64>()
                    .sqrt();
                assert!(d >= 0.5);
            }
        }
        let crowd = DrawConfig {
            min_distance: 10.0,
            ..cfg
        };
        assert!(draw(&sigma, 3, &crowd).is_err());
    }
}
