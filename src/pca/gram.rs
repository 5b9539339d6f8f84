//! The Gram route: B^T B = V S^2 V^T, components U = B V S^-1, written over B in place.

use super::select::{self, Selection};
use super::{PcaConfig, PcaModel};
use crate::error::{Error, Result};
use crate::job::Job;
use faer::linalg::matmul::matmul;
use faer::linalg::matmul::triangular::{self, BlockStructure};
use faer::linalg::triangular_solve::solve_lower_triangular_in_place;
use faer::{Accum, Mat, MatMut, MatRef, Par, Side};

/// Rows of B processed per block by the in-place back-projection and the standardized Gram
/// matrix (a block of 4096 rows x k columns is at most a few tens of MB).
const ROW_BLOCK: usize = 4096;

/// The parallelism faer uses (its global setting: rayon's pool by default).
pub(crate) fn par() -> Par {
    faer::get_global_parallelism()
}

/// G = B^T B for B (M x N column-major), both triangles filled.
pub(crate) fn gram(b: &[f64], m: usize, n: usize) -> Mat<f64> {
    let bm = MatRef::from_column_major_slice(b, m, n);
    let mut g = Mat::<f64>::zeros(n, n);
    // Only the lower triangle is computed (half the flops), then mirrored.
    triangular::matmul(
        g.as_mut(),
        BlockStructure::TriangularLower,
        Accum::Replace,
        bm.transpose(),
        BlockStructure::Rectangular,
        bm,
        BlockStructure::Rectangular,
        1.0,
        par(),
    );
    for j in 0..n {
        for i in 0..j {
            g[(i, j)] = g[(j, i)];
        }
    }
    g
}

/// Eigenvalues (descending) and eigenvectors of a symmetric matrix, keeping only the
/// eigenvalues above the numerical-zero threshold `max * n * 64 eps` (at least one).
///
/// # Errors
/// [`Error::Invalid`] when the eigensolver does not converge or every eigenvalue is zero.
pub(crate) fn eigen_desc(g: MatRef<'_, f64>) -> Result<(Vec<f64>, Mat<f64>)> {
    let n = g.nrows();
    let evd = g.self_adjoint_eigen(Side::Lower).map_err(|e| {
        Error::invalid(
            "PCA eigendecomposition",
            format!("the eigensolver failed: {e:?}"),
            "check the input for extreme values",
        )
    })?;
    let s = evd.S().column_vector();
    let u = evd.U();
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
    let mut g = Mat::<f64>::zeros(n, n);
    let mut tmp = Mat::<f64>::zeros(ROW_BLOCK.min(m), n);
    for r0 in (0..m).step_by(ROW_BLOCK) {
        let r = ROW_BLOCK.min(m - r0);
        for j in 0..n {
            let col = &b[j * m + r0..j * m + r0 + r];
            for (i, x) in col.iter().enumerate() {
                tmp[(i, j)] = x * w[r0 + i];
            }
        }
        let t = tmp.as_ref().subrows(0, r);
        triangular::matmul(
            g.as_mut(),
            BlockStructure::TriangularLower,
            Accum::Add,
            t.transpose(),
            BlockStructure::Rectangular,
            t,
            BlockStructure::Rectangular,
            1.0,
            par(),
        );
    }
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
    for c in 0..k {
        let u = &mut b[c * m..(c + 1) * m];
        let imax = u
            .iter()
            .enumerate()
            .fold((0, 0.0f64), |(bi, bv), (i, x)| {
                if x.abs() > bv { (i, x.abs()) } else { (bi, bv) }
            })
            .0;
        if u[imax] < 0.0 {
            u.iter_mut().for_each(|x| *x = -*x);
            for j in 0..n {
                ys[(c, j)] = -ys[(c, j)];
            }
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

/// Overwrites B's first k columns with B Vk, row block by row block (each block reads its
/// rows of all N columns before writing the first k, so no row is overwritten early).
pub(crate) fn back_project_in_place(b: &mut [f64], m: usize, n: usize, vk: MatRef<'_, f64>) {
    let k = vk.ncols();
    let mut tmp = Mat::<f64>::zeros(ROW_BLOCK.min(m), k);
    for r0 in (0..m).step_by(ROW_BLOCK) {
        let r = ROW_BLOCK.min(m - r0);
        {
            let src = MatRef::from_column_major_slice_with_stride(&b[r0..], r, n, m);
            matmul(
                tmp.as_mut().subrows_mut(0, r),
                Accum::Replace,
                src,
                vk,
                1.0,
                par(),
            );
        }
        let mut dst = MatMut::from_column_major_slice_with_stride_mut(&mut b[r0..], r, k, m);
        dst.copy_from(tmp.as_ref().subrows(0, r));
    }
}
