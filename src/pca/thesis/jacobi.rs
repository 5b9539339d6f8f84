//! Cyclic Jacobi eigendecomposition of a symmetric matrix (Rutishauser's Handbook
//! algorithm, as in the thesis's Newmat library): sweeps of plane rotations that zero each
//! off-diagonal element in turn, with a threshold during the first three sweeps.

use super::SymEigen;
use crate::error::{Error, Result};
use crate::job::Job;

/// Sweeps before giving up (convergence is quadratic; 6-12 sweeps are typical).
const MAX_SWEEPS: usize = 50;

/// The eigenvalues (descending) and eigenvectors of the symmetric `m x m` row-major matrix `c`.
///
/// # Errors
/// [`Error::Invalid`] when `c` is not m x m or does not converge in 50 sweeps;
/// [`Error::Cancelled`] (checked every sweep).
///
/// # Performance
/// About 6 M^3 flops per sweep, single-threaded (as the thesis ran it); the eigenvectors are
/// accumulated as rows so every rotation touches contiguous memory there.
pub fn jacobi(c: &[f64], m: usize, job: &Job) -> Result<SymEigen> {
    if c.len() != m * m || m == 0 {
        return Err(Error::invalid(
            "Jacobi",
            format!("{} values for a {m} x {m} matrix", c.len()),
            "pass a square row-major matrix",
        ));
    }
    let mut a = c.to_vec();
    // vt row p is eigenvector p (the Handbook's V, transposed).
    let mut vt = vec![0.0; m * m];
    for p in 0..m {
        vt[p * m + p] = 1.0;
    }
    let mut d: Vec<f64> = (0..m).map(|p| a[p * m + p]).collect();
    let mut b = d.clone();
    let mut z = vec![0.0; m];
    for sweep in 1..=MAX_SWEEPS {
        job.check()?;
        job.progress(sweep, MAX_SWEEPS, "Jacobi sweeps");
        let mut sm = 0.0;
        for p in 0..m {
            sm += a[p * m + p + 1..(p + 1) * m]
                .iter()
                .map(|x| x.abs())
                .sum::<f64>();
        }
        if sm == 0.0 {
            return Ok(SymEigen::sorted(d, vt));
        }
        let tresh = if sweep < 4 {
            0.2 * sm / (m * m) as f64
        } else {
            0.0
        };
        for p in 0..m.saturating_sub(1) {
            for q in p + 1..m {
                let apq = a[p * m + q];
                let g = 100.0 * apq.abs();
                // After four sweeps, an element too small to change the diagonal is zeroed.
                if sweep > 4 && d[p].abs() + g == d[p].abs() && d[q].abs() + g == d[q].abs() {
                    a[p * m + q] = 0.0;
                    continue;
                }
                if apq.abs() <= tresh {
                    continue;
                }
                let h = d[q] - d[p];
                let t = if h.abs() + g == h.abs() {
                    apq / h
                } else {
                    let theta = 0.5 * h / apq;
                    let t = 1.0 / (theta.abs() + (1.0 + theta * theta).sqrt());
                    if theta < 0.0 { -t } else { t }
                };
                let cs = 1.0 / (1.0 + t * t).sqrt();
                let s = t * cs;
                let tau = s / (1.0 + cs);
                let h = t * apq;
                z[p] -= h;
                z[q] += h;
                d[p] -= h;
                d[q] += h;
                a[p * m + q] = 0.0;
                let rot = |g: f64, h: f64| (g - s * (h + g * tau), h + s * (g - h * tau));
                // The upper triangle only: a[j][p], a[j][q] for j < p; a[p][j], a[j][q] for
                // p < j < q; a[p][j], a[q][j] for j > q.
                for j in 0..p {
                    let (x, y) = rot(a[j * m + p], a[j * m + q]);
                    a[j * m + p] = x;
                    a[j * m + q] = y;
                }
                for j in p + 1..q {
                    let (x, y) = rot(a[p * m + j], a[j * m + q]);
                    a[p * m + j] = x;
                    a[j * m + q] = y;
                }
                let (rp, rq) = a.split_at_mut(q * m);
                for j in q + 1..m {
                    let (x, y) = rot(rp[p * m + j], rq[j]);
                    rp[p * m + j] = x;
                    rq[j] = y;
                }
                let (vp, vq) = vt.split_at_mut(q * m);
                for (x, y) in vp[p * m..(p + 1) * m].iter_mut().zip(&mut vq[..m]) {
                    (*x, *y) = rot(*x, *y);
                }
            }
        }
        for p in 0..m {
            b[p] += z[p];
            d[p] = b[p];
            z[p] = 0.0;
        }
    }
    Err(Error::invalid(
        "Jacobi",
        format!("no convergence after {MAX_SWEEPS} sweeps"),
        "the matrix may hold non-finite values",
    ))
}
