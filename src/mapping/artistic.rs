//! Artistic parameters: the examples' annotations (`weight`, `muscle`, `orcish`, ...) mapped
//! to coordinates, by linear regression, by a radial basis function network (the thesis's
//! proposal, section 4.9.6) and by a ridge regression on products and hinges of the
//! annotations ([`poly`], which follows how MakeHuman mixes its targets), each with its
//! leave-one-out error so a user can see which one generalizes on their data.

pub mod poly;

use super::regression::LinearMap;
use crate::error::{Error, Result};
use crate::geom::Real;
use nalgebra::{DMatrix, DVector};
use poly::PolyMap;
use std::collections::BTreeMap;

/// Which mapping to evaluate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Method {
    /// Linear regression.
    Linear,
    /// Gaussian RBF network with a linear tail.
    Rbf,
    /// Ridge regression on the annotations, their hinges and their products ([`poly`]).
    Polynomial,
}

/// A Gaussian RBF network with a linear tail: `f(a) = sum_j w_j exp(-|a - a_j|^2 / (2 eps^2)) + c0 + C a`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Rbf {
    /// The centres (the examples' annotations).
    pub centres: Vec<Vec<Real>>,
    /// Kernel width.
    pub width: Real,
    /// Centre weights, N x q row-major.
    pub weights: Vec<Real>,
    /// Tail coefficients, (p + 1) x q row-major (constant first).
    pub tail: Vec<Real>,
    /// Outputs q.
    pub outputs: usize,
}

/// Regularization of the RBF system, relative to the kernel's diagonal.
const RBF_SMOOTHING: Real = 1e-3;

impl Rbf {
    /// Fits the network to `x` (N inputs of p) and `y` (N outputs of q).
    ///
    /// # Errors
    /// [`Error::Invalid`] when the system is singular (duplicate annotations).
    pub fn fit(x: &[Vec<Real>], y: &[Vec<Real>]) -> Result<Rbf> {
        let n = x.len();
        let p = x.first().map_or(0, Vec::len);
        let q = y.first().map_or(0, Vec::len);
        // Width: 1.5 times the mean distance to the nearest other example.
        let nn: Real = (0..n)
            .map(|i| {
                (0..n)
                    .filter(|&j| j != i)
                    .map(|j| dist(&x[i], &x[j]))
                    .fold(Real::INFINITY, Real::min)
            })
            .filter(|d| d.is_finite())
            .sum::<Real>()
            / n.max(1) as Real;
        let width = (1.5 * nn).max(1e-6);
        let phi = |a: &[Real], b: &[Real]| (-dist(a, b).powi(2) / (2.0 * width * width)).exp();
        let dim = n + p + 1;
        let mut a = DMatrix::zeros(dim, dim);
        for i in 0..n {
            for j in 0..n {
                a[(i, j)] = phi(&x[i], &x[j]) + if i == j { RBF_SMOOTHING } else { 0.0 };
            }
            a[(i, n)] = 1.0;
            a[(n, i)] = 1.0;
            for k in 0..p {
                a[(i, n + 1 + k)] = x[i][k];
                a[(n + 1 + k, i)] = x[i][k];
            }
        }
        let lu = a.lu();
        let mut weights = vec![0.0; n * q];
        let mut tail = vec![0.0; (p + 1) * q];
        for c in 0..q {
            let mut rhs = DVector::zeros(dim);
            for i in 0..n {
                rhs[i] = y[i][c];
            }
            let sol = lu.solve(&rhs).ok_or_else(|| {
                Error::invalid(
                    "RBF mapping",
                    "the annotation system is singular",
                    "give examples distinct annotations",
                )
            })?;
            for i in 0..n {
                weights[i * q + c] = sol[i];
            }
            for k in 0..=p {
                tail[k * q + c] = sol[n + k];
            }
        }
        Ok(Rbf {
            centres: x.to_vec(),
            width,
            weights,
            tail,
            outputs: q,
        })
    }

    /// Evaluates the network.
    pub fn apply(&self, a: &[Real]) -> Vec<Real> {
        let q = self.outputs;
        let mut out: Vec<Real> = (0..q).map(|c| self.tail[c]).collect();
        for (k, ak) in a.iter().enumerate() {
            for (c, o) in out.iter_mut().enumerate() {
                *o += self.tail[(k + 1) * q + c] * ak;
            }
        }
        for (j, cj) in self.centres.iter().enumerate() {
            let w = (-dist(a, cj).powi(2) / (2.0 * self.width * self.width)).exp();
            for (c, o) in out.iter_mut().enumerate() {
                *o += self.weights[j * q + c] * w;
            }
        }
        out
    }
}

fn dist(a: &[Real], b: &[Real]) -> Real {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<Real>()
        .sqrt()
}

/// Annotations -> coordinates, both ways, with their leave-one-out errors.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ArtisticMapping {
    /// Annotation names, the inputs' order.
    pub names: Vec<String>,
    /// The examples' mean annotation (used for names a request leaves out).
    pub mean: Vec<Real>,
    /// Smallest and largest value of each annotation among the examples.
    pub range: Vec<(Real, Real)>,
    /// Linear regression.
    pub linear: LinearMap,
    /// RBF network.
    pub rbf: Rbf,
    /// Polynomial map (absent from databases mapped before it existed).
    #[serde(default)]
    pub poly: Option<PolyMap>,
    /// Leave-one-out RMS per-vertex error (mm) of the linear map.
    pub loo_linear_mm: Real,
    /// Leave-one-out RMS per-vertex error (mm) of the RBF network.
    pub loo_rbf_mm: Real,
    /// Leave-one-out RMS per-vertex error (mm) of the polynomial map, its ridges chosen on
    /// each fold's training examples alone.
    #[serde(default)]
    pub loo_poly_mm: Option<Real>,
}

/// Ridge of the linear regression (annotations are in [0, 1]).
const LINEAR_RIDGE: Real = 1e-6;

impl ArtisticMapping {
    /// Learns from each example's annotations and coordinates `y` (orthonormal components,
    /// so `|dy| / sqrt(V)` is the RMS vertex error; `vertices` = V).
    ///
    /// # Errors
    /// [`Error::Invalid`] when no annotation is shared by all examples, or fewer examples than
    /// annotations + 2.
    pub fn learn(
        annotations: &[BTreeMap<String, Real>],
        y: &[Vec<Real>],
        vertices: usize,
    ) -> Result<ArtisticMapping> {
        let names: Vec<String> = annotations
            .first()
            .map(|a| {
                a.keys()
                    .filter(|k| annotations.iter().all(|b| b.contains_key(*k)))
                    .cloned()
                    .collect()
            })
            .unwrap_or_default();
        if names.is_empty() {
            return Err(Error::invalid(
                "artistic mapping",
                "no annotation is given on every example",
                "add the same annotations (e.g. \"weight\": 0.6) to every example's sidecar",
            ));
        }
        let x: Vec<Vec<Real>> = annotations
            .iter()
            .map(|a| names.iter().map(|n| a[n]).collect())
            .collect();
        let linear = LinearMap::fit(&x, y, LINEAR_RIDGE)?;
        let rbf = Rbf::fit(&x, y)?;
        let poly = PolyMap::fit(&x, y).ok();
        let per_vertex = |d2: Real| (d2 / vertices.max(1) as Real).sqrt() * 1e3;
        // Leave-one-out by refitting without each example (N is small).
        let mut e_lin = 0.0;
        let mut e_rbf = 0.0;
        let mut e_poly = 0.0;
        for i in 0..x.len() {
            let xs: Vec<Vec<Real>> = x
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != i)
                .map(|(_, v)| v.clone())
                .collect();
            let ys: Vec<Vec<Real>> = y
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != i)
                .map(|(_, v)| v.clone())
                .collect();
            let d2 = |p: Vec<Real>| {
                p.iter()
                    .zip(&y[i])
                    .map(|(a, b)| (a - b).powi(2))
                    .sum::<Real>()
            };
            e_lin +=
                LinearMap::fit(&xs, &ys, LINEAR_RIDGE).map_or(Real::NAN, |m| d2(m.apply(&x[i])));
            e_rbf += Rbf::fit(&xs, &ys).map_or(Real::NAN, |m| d2(m.apply(&x[i])));
            // The fold's ridges are chosen by leave-one-out inside its 23 examples.
            e_poly += PolyMap::fit(&xs, &ys).map_or(Real::NAN, |m| d2(m.apply(&x[i])));
        }
        let n = x.len() as Real;
        let mean = (0..names.len())
            .map(|k| x.iter().map(|v| v[k]).sum::<Real>() / n)
            .collect();
        let range = (0..names.len())
            .map(|k| {
                x.iter()
                    .map(|v| v[k])
                    .fold((Real::INFINITY, Real::NEG_INFINITY), |(a, b), v| {
                        (a.min(v), b.max(v))
                    })
            })
            .collect();
        Ok(ArtisticMapping {
            names,
            mean,
            range,
            linear,
            rbf,
            loo_poly_mm: poly.as_ref().map(|_| per_vertex(e_poly / n)),
            poly,
            loo_linear_mm: per_vertex(e_lin / n),
            loo_rbf_mm: per_vertex(e_rbf / n),
        })
    }

    /// Coordinates for annotation `values` (names left out take the examples' mean; values
    /// outside the examples' range are clamped to it and listed in the second result).
    pub fn coords(
        &self,
        values: &BTreeMap<String, Real>,
        method: Method,
    ) -> (Vec<Real>, Vec<String>) {
        let mut clamped = Vec::new();
        let a: Vec<Real> = self
            .names
            .iter()
            .enumerate()
            .map(|(k, n)| {
                let v = values.get(n).copied().unwrap_or(self.mean[k]);
                let (lo, hi) = self.range[k];
                if v < lo || v > hi {
                    clamped.push(n.clone());
                }
                v.clamp(lo, hi)
            })
            .collect();
        let y = match (method, &self.poly) {
            (Method::Rbf, _) => self.rbf.apply(&a),
            (Method::Polynomial, Some(p)) => p.apply(&a),
            // A database mapped before the polynomial map existed: the linear one.
            (Method::Linear | Method::Polynomial, _) => self.linear.apply(&a),
        };
        (y, clamped)
    }

    /// Each method's leave-one-out error (mm), for the methods this mapping has.
    pub fn errors(&self) -> Vec<(Method, Real)> {
        let mut v = vec![
            (Method::Linear, self.loo_linear_mm),
            (Method::Rbf, self.loo_rbf_mm),
        ];
        if let (Some(_), Some(e)) = (&self.poly, self.loo_poly_mm) {
            v.push((Method::Polynomial, e));
        }
        v
    }

    /// The method with the smallest leave-one-out error (linear on a tie or when every
    /// error is NaN).
    pub fn best(&self) -> Method {
        self.errors()
            .into_iter()
            .filter(|(_, e)| e.is_finite())
            .reduce(|a, b| if b.1 < a.1 { b } else { a })
            .map_or(Method::Linear, |(m, _)| m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rbf_interpolates_and_both_recover_a_linear_law() {
        let anns: Vec<BTreeMap<String, f64>> = (0..12)
            .map(|i| {
                BTreeMap::from([
                    ("w".to_string(), i as f64 / 11.0),
                    ("m".to_string(), ((i * 7) % 12) as f64 / 11.0),
                ])
            })
            .collect();
        let y: Vec<Vec<f64>> = anns
            .iter()
            .map(|a| vec![2.0 * a["w"] - a["m"], 0.5 * a["m"]])
            .collect();
        let m = ArtisticMapping::learn(&anns, &y, 100).unwrap();
        assert_eq!(m.names, vec!["m", "w"]);
        assert!(m.loo_linear_mm < 1e-3, "{}", m.loo_linear_mm);
        assert!(m.loo_rbf_mm < 1.0, "{}", m.loo_rbf_mm);
        let (c, clamped) = m.coords(
            &BTreeMap::from([("w".to_string(), 0.5), ("m".to_string(), 2.0)]),
            Method::Rbf,
        );
        assert_eq!(clamped, vec!["m".to_string()]);
        assert!((c[1] - 0.5).abs() < 0.05, "{c:?}");
        // An RBF reproduces its centres.
        let r = Rbf::fit(
            &[vec![0.0], vec![1.0], vec![3.0]],
            &[vec![1.0], vec![5.0], vec![-2.0]],
        )
        .unwrap();
        assert!((r.apply(&[1.0])[0] - 5.0).abs() < 0.05);
    }
}
