//! Model quality: compactness C(k), generalization G(k) and specificity S(k) (Davies; Styner
//! et al. 2003), for the k a caller lists.
//!
//! - C(k): the fraction of the variance held by the first k components (and that variance).
//! - G(k): leave-one-out. Each example is left out in turn, a PCA is fitted to the others, and
//!   the left-out example is reconstructed from its first k components; G(k) is the mean over
//!   examples of the mean per-vertex distance between the example and its reconstruction, in mm.
//!   A set left out of N has at most N - 2 components, so G(k) for larger k uses them all.
//! - S(k): `draws` models are sampled with y_i ~ N(0, lambda_i) on the first k components;
//!   S(k) is the mean, over the samples, of the mean per-vertex distance to the nearest
//!   training example, in mm. The draws come from a seeded ChaCha8 stream, and the same
//!   standard normals are used for every k, so the curve is smooth and reproducible.

use super::gram::{self, eigen_desc};
use super::select::MM_PER_UNIT;
use super::{DataMatrix, PcaModel};
use crate::error::{Error, Result};
use crate::job::Job;
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatRef, Par};
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Which k to evaluate and how to sample.
#[derive(Debug, Clone, PartialEq)]
pub struct QualityConfig {
    /// The component counts, ascending, each at least 1.
    pub ks: Vec<usize>,
    /// Sampled models per k for the specificity.
    pub draws: usize,
    /// Seed of the sampling stream.
    pub seed: u64,
}

impl QualityConfig {
    /// Every k from 1 to `max_k`, 1000 draws, seed 0.
    pub fn curves(max_k: usize) -> Self {
        QualityConfig {
            ks: (1..=max_k.max(1)).collect(),
            draws: 1000,
            seed: 0,
        }
    }

    /// Just `k`, 1000 draws, seed 0.
    pub fn at(k: usize) -> Self {
        QualityConfig {
            ks: vec![k.max(1)],
            draws: 1000,
            seed: 0,
        }
    }
}

/// The three measures at each listed k.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Quality {
    /// The component counts.
    pub k: Vec<usize>,
    /// C(k): fraction of the variance in the first k components.
    pub compactness: Vec<f64>,
    /// The variance in the first k components, in mm^2 (sum of eigenvalues).
    pub variance_mm2: Vec<f64>,
    /// G(k), mean over the left-out examples, mm.
    pub generalization_mm: Vec<f64>,
    /// Standard deviation of G(k) over the examples, mm.
    pub generalization_sd_mm: Vec<f64>,
    /// Per k (outer) and example (inner): that example's leave-one-out error, mm.
    pub generalization_per_example_mm: Vec<Vec<f64>>,
    /// S(k), mean over the samples, mm.
    pub specificity_mm: Vec<f64>,
    /// Standard deviation of S(k) over the samples, mm.
    pub specificity_sd_mm: Vec<f64>,
    /// Samples per k.
    pub draws: usize,
    /// Seed of the sampling stream.
    pub seed: u64,
}

impl Quality {
    /// The index of `k` in [`Quality::k`].
    pub fn index_of(&self, k: usize) -> Option<usize> {
        self.k.iter().position(|&x| x == k)
    }
}

fn check_ks(ks: &[usize], model: &PcaModel) -> Result<()> {
    let r = model.eigenvalues().len();
    if ks.is_empty() || ks.windows(2).any(|w| w[1] <= w[0]) || ks[0] == 0 {
        return Err(Error::invalid(
            "model quality",
            "the component counts must be ascending and at least 1",
            "list k = 1, 2, ... up to the number of components",
        ));
    }
    if ks[ks.len() - 1] > r {
        return Err(Error::invalid(
            "model quality",
            format!(
                "k = {} asked for, the data has {r} components",
                ks[ks.len() - 1]
            ),
            format!("ask for k up to {r}"),
        ));
    }
    Ok(())
}

/// C(k) for each k: (fraction, variance in mm^2).
pub fn compactness(model: &PcaModel, ks: &[usize]) -> Vec<(f64, f64)> {
    let ev = model.eigenvalues();
    let total: f64 = ev.iter().sum();
    ks.iter()
        .map(|&k| {
            let s: f64 = ev[..k.min(ev.len())].iter().sum();
            (s / total, s * MM_PER_UNIT * MM_PER_UNIT)
        })
        .collect()
}

/// Mean per-vertex Euclidean length of a residual of M = 3V values, in mm.
fn mean_vertex_norm_mm(r: &[f64]) -> f64 {
    let v = r.len() / 3;
    let s: f64 = r
        .chunks_exact(3)
        .map(|c| (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt())
        .sum();
    s / v as f64 * MM_PER_UNIT
}

/// Leave-one-out errors for each k in `ks` (outer) and example (inner), in mm.
///
/// Each left-out fit is exact and costs no M x M or M x N work of its own: with B centred on
/// the full mean, the Gram matrix of the other examples centred on their own mean is
/// H G_SS H (H the centring matrix), its eigenvectors give the left-out example's coordinates
/// from G's column j, and the residuals for every k are B W for an N x K weight matrix W.
///
/// # Errors
/// [`Error::Invalid`] for fewer than 3 examples or bad `ks`; [`Error::Cancelled`].
///
/// # Performance
/// One Gram matrix (M N^2), then per example an (N-1) x (N-1) eigendecomposition and an
/// M x N x K product; parallel over the examples.
pub fn generalization(data: &DataMatrix, ks: &[usize], job: &Job) -> Result<Vec<Vec<f64>>> {
    let (m, n) = (data.rows(), data.cols());
    if n < 3 {
        return Err(Error::invalid(
            "model quality",
            format!("{n} examples; leaving one out needs at least 3"),
            "analyze three or more models to measure generalization",
        ));
    }
    if ks.is_empty() || ks[0] == 0 || ks.windows(2).any(|w| w[1] <= w[0]) {
        return Err(Error::invalid(
            "model quality",
            "the component counts must be ascending and at least 1",
            "list k = 1, 2, ... up to the number of components",
        ));
    }
    let kmax = ks[ks.len() - 1];
    let (_, b) = data.centered();
    let g = gram::gram(&b, m, n);
    let c = n as f64 / (n - 1) as f64;
    let done = std::sync::atomic::AtomicUsize::new(0);
    let per_j: Vec<Result<Vec<f64>>> = (0..n)
        .into_par_iter()
        .map(|j| {
            job.check()?;
            let w = loo_weights(g.as_ref(), j, c, kmax)?;
            let mut r = Mat::<f64>::zeros(m, w.ncols());
            let bm = MatRef::from_column_major_slice(&b, m, n);
            matmul(r.as_mut(), Accum::Replace, bm, w.as_ref(), 1.0, Par::Seq);
            let errs = ks
                .iter()
                .map(|&k| mean_vertex_norm_mm(r.col_as_slice(k.min(w.ncols()) - 1)))
                .collect();
            let d = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            job.progress(d, n, "generalization (leave one out)");
            Ok(errs)
        })
        .collect();
    let per_j = per_j.into_iter().collect::<Result<Vec<_>>>()?;
    Ok((0..ks.len())
        .map(|i| per_j.iter().map(|e| e[i]).collect())
        .collect())
}

/// The N x K' weights whose column k-1 gives, as B w, the residual of example `j`
/// reconstructed from the first k components of the PCA of the other examples
/// (K' = min(kmax, that PCA's rank)).
fn loo_weights(g: MatRef<'_, f64>, j: usize, c: f64, kmax: usize) -> Result<Mat<f64>> {
    let n = g.nrows();
    let s: Vec<usize> = (0..n).filter(|&i| i != j).collect();
    let ns = s.len();
    let gss = Mat::from_fn(ns, ns, |a, b| g[(s[a], s[b])]);
    let row_mean: Vec<f64> = (0..ns)
        .map(|a| (0..ns).map(|b| gss[(a, b)]).sum::<f64>() / ns as f64)
        .collect();
    let all_mean = row_mean.iter().sum::<f64>() / ns as f64;
    let gs = Mat::from_fn(ns, ns, |a, b| {
        gss[(a, b)] - row_mean[a] - row_mean[b] + all_mean
    });
    let (sig2, v) = eigen_desc(gs.as_ref())?;
    let kk = kmax.min(sig2.len());
    let gj: Vec<f64> = s.iter().map(|&i| g[(i, j)]).collect();
    let mut w = Mat::<f64>::zeros(n, kk);
    let mut cur = vec![0.0; ns];
    for k in 0..kk {
        let proj: f64 = (0..ns).map(|a| v[(a, k)] * gj[a]).sum::<f64>() * c / sig2[k];
        for a in 0..ns {
            cur[a] -= v[(a, k)] * proj;
        }
        w[(j, k)] = c;
        for (a, &i) in s.iter().enumerate() {
            w[(i, k)] = cur[a];
        }
    }
    Ok(w)
}

/// S(k) for each k in `ks`: (mean, standard deviation) over `draws` samples, in mm.
///
/// # Errors
/// [`Error::Invalid`] for bad `ks`, no draws, or data whose shape differs from the model's;
/// [`Error::Cancelled`].
///
/// # Performance
/// draws x K x N x V distance evaluations, parallel over the draws.
pub fn specificity(
    model: &PcaModel,
    data: &DataMatrix,
    ks: &[usize],
    draws: usize,
    seed: u64,
    job: &Job,
) -> Result<Vec<(f64, f64)>> {
    check_ks(ks, model)?;
    if draws == 0 || data.rows() != model.dimension() {
        return Err(Error::invalid(
            "model quality",
            format!(
                "{draws} draws, data of dimension {} for a model of dimension {}",
                data.rows(),
                model.dimension()
            ),
            "sample at least one model, with the data the model was fitted to",
        ));
    }
    let kmax = ks[ks.len() - 1];
    // Components past the kept ones are not stored; specificity needs their directions.
    if kmax > model.kept() {
        return Err(Error::invalid(
            "model quality",
            format!(
                "specificity at k = {kmax} but the model keeps {}",
                model.kept()
            ),
            "fit with more components (e.g. --max-components) to sample larger k",
        ));
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let z: Vec<f64> = (0..draws * kmax)
        .map(|_| StandardNormal.sample(&mut rng))
        .collect();
    let sd: Vec<f64> = model.eigenvalues()[..kmax]
        .iter()
        .map(|l| l.sqrt())
        .collect();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let per_draw: Vec<Result<Vec<f64>>> = (0..draws)
        .into_par_iter()
        .map(|d| {
            if d.is_multiple_of(16) {
                job.check()?;
            }
            let mut x = model.mean().to_vec();
            let mut out = Vec::with_capacity(ks.len());
            let mut next = 0;
            for k in 1..=kmax {
                let y = z[d * kmax + k - 1] * sd[k - 1];
                x.iter_mut()
                    .zip(model.component(k - 1))
                    .for_each(|(a, u)| *a += y * u);
                if ks[next] == k {
                    let best = (0..data.cols())
                        .map(|j| mean_distance_mm(&x, data.column(j)))
                        .fold(f64::INFINITY, f64::min);
                    out.push(best);
                    next += 1;
                }
            }
            let c = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            if c.is_multiple_of(64) || c == draws {
                job.progress(c, draws, "specificity (sampled models)");
            }
            Ok(out)
        })
        .collect();
    let per_draw = per_draw.into_iter().collect::<Result<Vec<_>>>()?;
    Ok((0..ks.len())
        .map(|i| mean_sd(per_draw.iter().map(|v| v[i])))
        .collect())
}

fn mean_distance_mm(a: &[f64], b: &[f64]) -> f64 {
    let s: f64 = a
        .chunks_exact(3)
        .zip(b.chunks_exact(3))
        .map(|(p, q)| {
            let (dx, dy, dz) = (p[0] - q[0], p[1] - q[1], p[2] - q[2]);
            (dx * dx + dy * dy + dz * dz).sqrt()
        })
        .sum();
    s / (a.len() / 3) as f64 * MM_PER_UNIT
}

/// Mean and sample standard deviation (0 for one value).
pub(crate) fn mean_sd(v: impl Iterator<Item = f64>) -> (f64, f64) {
    let v: Vec<f64> = v.collect();
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = if v.len() > 1 {
        v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    (mean, var.sqrt())
}

/// C, G and S at every k of `cfg` for `model`, fitted to `data`.
///
/// # Errors
/// As [`generalization`] and [`specificity`].
///
/// # Performance
/// Dominated by the specificity's draws x K x N x V distances for large sets.
pub fn evaluate(
    data: &DataMatrix,
    model: &PcaModel,
    cfg: &QualityConfig,
    job: &Job,
) -> Result<Quality> {
    check_ks(&cfg.ks, model)?;
    let c = compactness(model, &cfg.ks);
    let g = generalization(data, &cfg.ks, job)?;
    let s = specificity(model, data, &cfg.ks, cfg.draws, cfg.seed, job)?;
    let gs: Vec<(f64, f64)> = g.iter().map(|e| mean_sd(e.iter().copied())).collect();
    Ok(Quality {
        k: cfg.ks.clone(),
        compactness: c.iter().map(|x| x.0).collect(),
        variance_mm2: c.iter().map(|x| x.1).collect(),
        generalization_mm: gs.iter().map(|x| x.0).collect(),
        generalization_sd_mm: gs.iter().map(|x| x.1).collect(),
        generalization_per_example_mm: g,
        specificity_mm: s.iter().map(|x| x.0).collect(),
        specificity_sd_mm: s.iter().map(|x| x.1).collect(),
        draws: cfg.draws,
        seed: cfg.seed,
    })
}
