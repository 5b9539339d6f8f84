//! The Gram route: B^T B = V S^2 V^T, components U = B V S^-1, written over B in place.

use super::select::{self, Selection};
use super::{PcaConfig, PcaModel};
use crate::error::{Error, Result};
use crate::job::Job;
use faer::diag::Diag;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::evd::{self, EvdError};
use faer::linalg::matmul::matmul;
use faer::linalg::matmul::triangular::{self, BlockStructure};
use faer::linalg::triangular_solve::solve_lower_triangular_in_place;
use faer::reborrow::{Reborrow, ReborrowMut};
use faer::{Accum, Auto, Mat, MatMut, MatRef, Par, Side};
use rayon::prelude::*;

/// Rows of B processed per block by the in-place back-projection and the standardized Gram
/// matrix (a block of 4096 rows x k columns is at most a few tens of MB).
const ROW_BLOCK: usize = 4096;

/// The parallelism faer uses (its global setting: rayon's pool by default).
pub(crate) fn par() -> Par {
    faer::get_global_parallelism()
}

/// Rows per parallel task of the back-projection: whole row blocks, but at least one task per
/// thread, so that a small B (M = 2000) keeps both cores busy too.
///
/// Why the products split B's rows themselves (each product sequential) rather than use
/// faer's parallelism: at M = 2000, N = 100 faer ran the Gram matrix on one thread (0.65 ms
/// with one thread or two) and the back-projection scaled poorly (2.1 -> 1.65 ms).
fn row_chunk(m: usize) -> usize {
    let threads = rayon::current_num_threads().max(1);
    ROW_BLOCK.min(m.div_ceil(threads)).max(1)
}

/// Most row ranges the Gram matrix is split into (each holds an N x N accumulator).
const GRAM_PARTS: usize = 8;
/// Fewest rows per range of the Gram matrix.
const GRAM_PART_MIN_ROWS: usize = 1000;

/// G = B^T B for B (M x N column-major), both triangles filled.
pub(crate) fn gram(b: &[f64], m: usize, n: usize) -> Mat<f64> {
    gram_weighted(b, m, n, None)
}

/// G = (W B)^T (W B) with W = diag(`w`) (one weight per row; none: W = I), both triangles
/// filled.
fn gram_weighted(b: &[f64], m: usize, n: usize, w: Option<&[f64]>) -> Mat<f64> {
    let bm = MatRef::from_column_major_slice(b, m, n);
    // G = sum over row ranges of B_r^T B_r: a fixed number of contiguous ranges (set by M
    // alone, never by the thread count or work stealing), each summing its row blocks in
    // order into its own N x N accumulator, the accumulators then added in order, so every
    // machine computes the same sums. Only the lower triangle is computed (half the flops),
    // then mirrored.
    let parts = m.div_ceil(GRAM_PART_MIN_ROWS).clamp(1, GRAM_PARTS);
    let per = m.div_ceil(parts);
    let partial = |p: usize| {
        let mut g = Mat::<f64>::zeros(n, n);
        let end = m.min((p + 1) * per);
        // The weighted rows of one block (allocated only when there are weights).
        let mut scaled = Mat::<f64>::zeros(if w.is_some() { ROW_BLOCK.min(per) } else { 0 }, n);
        for r0 in (p * per..end).step_by(ROW_BLOCK) {
            let r = ROW_BLOCK.min(end - r0);
            let blk = match w {
                None => bm.subrows(r0, r),
                Some(w) => {
                    for j in 0..n {
                        let col = &b[j * m + r0..j * m + r0 + r];
                        for (i, (x, wi)) in col.iter().zip(&w[r0..r0 + r]).enumerate() {
                            scaled[(i, j)] = x * wi;
                        }
                    }
                    scaled.as_ref().subrows(0, r)
                }
            };
            triangular::matmul(
                g.as_mut(),
                BlockStructure::TriangularLower,
                Accum::Add,
                blk.transpose(),
                BlockStructure::Rectangular,
                blk,
                BlockStructure::Rectangular,
                1.0,
                Par::Seq,
            );
        }
        g
    };
    let acc: Vec<Mat<f64>> = (0..parts).into_par_iter().map(partial).collect();
    let mut g = acc
        .into_iter()
        .reduce(|a, b| a + b)
        .unwrap_or_else(|| Mat::zeros(n, n));
    for j in 0..n {
        for i in 0..j {
            g[(i, j)] = g[(j, i)];
        }
    }
    g
}

/// Below this order the eigendecomposition runs on one thread: at N = 100 faer's parallel
/// tridiagonalization cost more in synchronization than it saved (1.05-1.3 ms against
/// 0.97 ms sequential, same sitting).
const PAR_EVD_MIN: usize = 256;

/// Eigenvalues (ascending) and eigenvectors of the symmetric `g` (its lower triangle).
fn self_adjoint_evd(g: MatRef<'_, f64>) -> std::result::Result<(Vec<f64>, Mat<f64>), EvdError> {
    let n = g.nrows();
    let par = if n < PAR_EVD_MIN { Par::Seq } else { par() };
    let params: evd::SelfAdjointEvdParams = Auto::<f64>::auto();
    let mut u = Mat::<f64>::zeros(n, n);
    let mut s = Diag::<f64>::zeros(n);
    let scratch =
        evd::self_adjoint_evd_scratch::<f64>(n, evd::ComputeEigenvectors::Yes, par, params.into());
    evd::self_adjoint_evd(
        g,
        s.as_mut(),
        Some(u.as_mut()),
        par,
        MemStack::new(&mut MemBuffer::new(scratch)),
        params.into(),
    )?;
    let sv = s.column_vector();
    Ok(((0..n).map(|i| sv[i]).collect(), u))
}

/// Eigenvalues (descending) and eigenvectors of a symmetric matrix, keeping only the
/// eigenvalues above the numerical-zero threshold `max * n * 64 eps` (at least one).
///
/// # Errors
/// [`Error::Invalid`] when the eigensolver does not converge or every eigenvalue is zero.
pub(crate) fn eigen_desc(g: MatRef<'_, f64>) -> Result<(Vec<f64>, Mat<f64>)> {
    let n = g.nrows();
    let (s, u) = self_adjoint_evd(g).map_err(|e| {
        Error::invalid(
            "PCA eigendecomposition",
            format!("the eigensolver failed: {e:?}"),
            "check the input for extreme values",
        )
    })?;
    let u = u.as_ref();
    let max = (0..n).map(|i| s[i]).fold(0.0f64, f64::max);
    // Rounding leaves the exact zeros (centring removes one dimension; duplicates more) at
    // about eps * max in magnitude, with either sign.
    let tol = max * n as f64 * 64.0 * f64::EPSILON;
    let order: Vec<usize> = (0..n).rev().filter(|&i| s[i] > tol).collect();
    if order.is_empty() {
        return Err(Error::invalid(
            "PCA input",
            "the examples are identical: there is no variance to analyze",
            "give models that differ in shape",
        ));
    }
    let values = order.iter().map(|&i| s[i]).collect();
    let vecs = Mat::from_fn(n, order.len(), |r, c| u[(r, order[c])]);
    Ok((values, vecs))
}

/// The eigenvalues of the standardized data's Gram matrix B^T W B, W = diag(1 / var_i) over
/// the coordinates with non-zero variance.
fn standardized_eigenvalues(b: &[f64], m: usize, n: usize) -> Result<Vec<f64>> {
    let mut var = vec![0.0; m];
    for c in b.chunks_exact(m) {
        var.iter_mut().zip(c).for_each(|(v, x)| *v += x * x);
    }
    let vmax = var.iter().copied().fold(0.0f64, f64::max);
    // A coordinate that does not vary (relative to the most varying one) carries no shape.
    let w: Vec<f64> = var
        .iter()
        .map(|&v| {
            if v > vmax * 1e-20 {
                1.0 / v.sqrt()
            } else {
                0.0
            }
        })
        .collect();
    let g = gram_weighted(b, m, n, Some(&w));
    let (values, _) = eigen_desc(g.as_ref())?;
    Ok(values)
}

/// Fits from the mean and B (M x N column-major, consumed: the components are written over it).
pub(crate) fn fit_centered(
    mean: Vec<f64>,
    mut b: Vec<f64>,
    m: usize,
    n: usize,
    cfg: &PcaConfig,
    job: &Job,
) -> Result<PcaModel> {
    cfg.rule.check()?;
    job.check()?;
    job.progress(0, 4, "Gram matrix B^T B");
    let g = gram(&b, m, n);
    job.check()?;
    job.progress(1, 4, "eigendecomposition");
    let (sig2, v) = eigen_desc(g.as_ref())?;
    drop(g);
    let denom = (n - 1) as f64;
    let eigenvalues: Vec<f64> = sig2.iter().map(|s| s / denom).collect();
    let standardized = if cfg.rule.needs_standardized() || cfg.alternatives {
        job.progress(2, 4, "standardized Gram matrix");
        Some(standardized_eigenvalues(&b, m, n)?)
    } else {
        None
    };
    job.check()?;
    let selection: Selection = select::select(
        &cfg.rule,
        cfg.max_components,
        &eigenvalues,
        standardized.as_deref(),
        m / 3,
        cfg.alternatives,
    )?;
    let k = selection.kept;
    job.progress(3, 4, "components B V S^-1");
    let sigma: Vec<f64> = sig2[..k].iter().map(|s| s.sqrt()).collect();
    let vk = Mat::from_fn(n, k, |i, c| v[(i, c)] / sigma[c]);
    back_project_in_place(&mut b, m, n, vk.as_ref());
    b.truncate(m * k);
    b.shrink_to_fit();
    // y_j = U^T b_j = S V^T e_j: the coordinates come from the eigenvectors directly.
    let mut ys = Mat::from_fn(k, n, |c, j| sigma[c] * v[(j, c)]);
    // The Gram route's components are orthonormal to about eps (s_1 / s_k)^2. Where that
    // exceeds 1e-12 (ill-conditioned sets, such as bodies whose first component, size, holds
    // 99% of the variance), one Cholesky-QR pass U <- U L^-T, Y <- L^-1 Y (U^T U = L L^T)
    // restores orthonormality to rounding.
    if sig2[0] / sig2[k - 1] * f64::EPSILON > 1e-12 {
        reorthonormalize(&mut b, m, k, ys.as_mut())?;
    }
    // Deterministic signs: each component's largest-magnitude entry is positive.
    let flipped = make_signs_deterministic(&mut b, m);
    for (c, _) in flipped.iter().enumerate().filter(|(_, f)| **f) {
        for j in 0..n {
            ys[(c, j)] = -ys[(c, j)];
        }
    }
    let mut coords = vec![0.0; n * k];
    for j in 0..n {
        for c in 0..k {
            coords[j * k + c] = ys[(c, j)];
        }
    }
    job.progress(4, 4, "done");
    PcaModel::from_parts(mean, b, eigenvalues, coords, selection, standardized)
}

/// Negates each component (a column of length `m` in `u`) whose largest-magnitude entry (the
/// first one, on ties) is negative; returns which were negated. The components run in
/// parallel, each scanned by [`max_abs`] in vector lanes (a scalar argmax was 0.3 ms of the
/// 3-4 ms N = 100, M = 2000 fit).
fn make_signs_deterministic(u: &mut [f64], m: usize) -> Vec<bool> {
    u.par_chunks_mut(m)
        .map(|c| {
            let max = max_abs(c);
            let i = c.iter().position(|x| x.abs() == max).unwrap_or(0);
            let flip = c[i] < 0.0;
            if flip {
                c.iter_mut().for_each(|x| *x = -*x);
            }
            flip
        })
        .collect()
}

/// The largest |x| in `v` (0 when empty), in 8 independent lanes so that it vectorizes.
fn max_abs(v: &[f64]) -> f64 {
    let mut lanes = [0.0f64; 8];
    let mut blocks = v.chunks_exact(8);
    for blk in &mut blocks {
        for (l, x) in lanes.iter_mut().zip(blk) {
            let a = x.abs();
            *l = if a > *l { a } else { *l };
        }
    }
    blocks
        .remainder()
        .iter()
        .map(|x| x.abs())
        .chain(lanes)
        .fold(0.0, |a, x| if x > a { x } else { a })
}

/// U <- U L^-T and Y <- L^-1 Y with U^T U = L L^T (U: M x k column-major in `u`).
fn reorthonormalize(u: &mut [f64], m: usize, k: usize, y: MatMut<'_, f64>) -> Result<()> {
    let um = MatRef::from_column_major_slice(u, m, k);
    let mut c = Mat::<f64>::zeros(k, k);
    triangular::matmul(
        c.as_mut(),
        BlockStructure::TriangularLower,
        Accum::Replace,
        um.transpose(),
        BlockStructure::Rectangular,
        um,
        BlockStructure::Rectangular,
        1.0,
        par(),
    );
    let llt = c.llt(Side::Lower).map_err(|e| {
        Error::invalid(
            "PCA components",
            format!("re-orthonormalization failed: {e:?}"),
            "the data is too ill-conditioned; drop near-duplicate examples",
        )
    })?;
    let l = llt.L();
    let ut = MatMut::from_column_major_slice_mut(u, m, k).transpose_mut();
    solve_lower_triangular_in_place(l, ut, par());
    solve_lower_triangular_in_place(l, y, par());
    Ok(())
}

/// Overwrites B's first k columns with B Vk, row block by row block, the blocks in parallel
/// (each block copies its rows of all N columns out before writing the first k of the same
/// rows, so no row is overwritten early and the blocks touch disjoint rows).
pub(crate) fn back_project_in_place(b: &mut [f64], m: usize, n: usize, vk: MatRef<'_, f64>) {
    let k = vk.ncols();
    let chunk = row_chunk(m);
    MatMut::from_column_major_slice_mut(b, m, n)
        .par_row_chunks_mut(chunk)
        .for_each(|mut blk| {
            // The block's rows are copied out first, then the product written over them.
            let rows = blk.rb().to_owned();
            matmul(
                blk.rb_mut().subcols_mut(0, k),
                Accum::Replace,
                rows.as_ref(),
                vk,
                1.0,
                Par::Seq,
            );
        });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn signs_follow_the_first_largest_magnitude_entry() {
        // m = 19: two 8-lane blocks and a remainder; the largest entries sit in a lane, in
        // the remainder, and tie with a later entry of the other sign.
        let m = 19;
        let mut u = vec![0.5; 4 * m];
        u[3] = -2.0; // component 0: largest negative, in a lane -> negated
        u[m + 17] = 3.0; // component 1: largest positive, in the remainder -> kept
        u[2 * m + 18] = -3.0; // component 2: largest negative, last entry -> negated
        u[3 * m + 2] = 4.0; // component 3: a tie, the first one (positive) decides -> kept
        u[3 * m + 9] = -4.0;
        let before = u.clone();
        assert_eq!(
            make_signs_deterministic(&mut u, m),
            vec![true, false, true, false]
        );
        for (c, flipped) in [true, false, true, false].into_iter().enumerate() {
            let sign = if flipped { -1.0 } else { 1.0 };
            for i in c * m..(c + 1) * m {
                assert_eq!(u[i], sign * before[i], "component {c}, entry {i}");
            }
        }
        assert_eq!(max_abs(&[]), 0.0);
        assert_eq!(max_abs(&[-1.0, 0.25]), 1.0);
    }
}
