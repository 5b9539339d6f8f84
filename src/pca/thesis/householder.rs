//! Householder tridiagonalization (Handbook `tred2`) followed by the QL algorithm with
//! implicit shifts (`tql2`), the thesis's fast eigenmethod. The loops are arranged so that
//! every inner loop runs along a row of the row-major matrices (the textbook versions walk
//! columns, which is several times slower at M = 2000).

use super::SymEigen;
use crate::error::{Error, Result};
use crate::job::Job;

/// QL iterations allowed per eigenvalue.
const MAX_ITER: usize = 60;

/// The eigenvalues (descending) and eigenvectors of the symmetric `m x m` row-major matrix `c`.
///
/// # Errors
/// [`Error::Invalid`] when `c` is not m x m or QL does not converge; [`Error::Cancelled`].
///
/// # Performance
/// About 4/3 M^3 flops for the reduction, 4/3 M^3 for accumulating Q and about 3 M^3 for the
/// QL rotations of the eigenvectors; single-threaded, as in the thesis.
pub fn householder_ql(c: &[f64], m: usize, job: &Job) -> Result<SymEigen> {
    if c.len() != m * m || m == 0 {
        return Err(Error::invalid(
            "Householder",
            format!("{} values for a {m} x {m} matrix", c.len()),
            "pass a square row-major matrix",
        ));
    }
    let mut a = c.to_vec();
    let mut d = vec![0.0; m];
    let mut e = vec![0.0; m];
    tred2(&mut a, m, &mut d, &mut e, job)?;
    // Q^T: its rows are the columns the QL rotations combine.
    let mut zt = vec![0.0; m * m];
    for i in 0..m {
        for j in 0..m {
            zt[j * m + i] = a[i * m + j];
        }
    }
    drop(a);
    tql2(&mut d, &mut e, &mut zt, m, job)?;
    Ok(SymEigen::sorted(d, zt))
}

/// Reduces `a` to tridiagonal form (diagonal `d`, sub-diagonal `e[1..]`) and replaces it with
/// the orthogonal Q of the reduction.
fn tred2(a: &mut [f64], n: usize, d: &mut [f64], e: &mut [f64], job: &Job) -> Result<()> {
    let mut p = vec![0.0; n];
    for i in (1..n).rev() {
        if i.is_multiple_of(64) {
            job.check()?;
            job.progress(n - i, 2 * n, "Householder reduction");
        }
        let l = i - 1;
        let mut h = 0.0;
        if l > 0 {
            let scale: f64 = a[i * n..i * n + l + 1].iter().map(|x| x.abs()).sum();
            if scale == 0.0 {
                e[i] = a[i * n + l];
            } else {
                for k in 0..=l {
                    a[i * n + k] /= scale;
                    h += a[i * n + k] * a[i * n + k];
                }
                let f = a[i * n + l];
                let g = if f >= 0.0 { -h.sqrt() } else { h.sqrt() };
                e[i] = scale * g;
                h -= f * g;
                a[i * n + l] = f - g;
                // p = A u over the lower triangle (u = row i), by rows.
                let (top, rest) = a.split_at_mut(i * n);
                let u = &rest[..=l];
                p[..=l].iter_mut().for_each(|x| *x = 0.0);
                for j in 0..=l {
                    let row = &top[j * n..j * n + j + 1];
                    let mut s = 0.0;
                    for k in 0..j {
                        s += row[k] * u[k];
                        p[k] += row[k] * u[j];
                    }
                    p[j] += s + row[j] * u[j];
                }
                let mut f = 0.0;
                for j in 0..=l {
                    top[j * n + i] = u[j] / h;
                    e[j] = p[j] / h;
                    f += e[j] * u[j];
                }
                let hh = f / (h + h);
                for j in 0..=l {
                    e[j] -= hh * u[j];
                }
                for j in 0..=l {
                    let (f, g) = (u[j], e[j]);
                    let row = &mut top[j * n..j * n + j + 1];
                    for k in 0..=j {
                        row[k] -= f * e[k] + g * u[k];
                    }
                }
            }
        } else {
            e[i] = a[i * n + l];
        }
        d[i] = h;
    }
    d[0] = 0.0;
    e[0] = 0.0;
    // Accumulate Q.
    let mut g = vec![0.0; n];
    for i in 0..n {
        if i.is_multiple_of(64) {
            job.check()?;
            job.progress(n + i, 2 * n, "Householder accumulation");
        }
        if d[i] != 0.0 {
            // g_j = sum_k a[i][k] a[k][j], then a[k][j] -= g_j a[k][i], both by rows.
            g[..i].iter_mut().for_each(|x| *x = 0.0);
            for k in 0..i {
                let aik = a[i * n + k];
                let row = &a[k * n..k * n + i];
                g[..i].iter_mut().zip(row).for_each(|(x, r)| *x += aik * r);
            }
            for k in 0..i {
                let aki = a[k * n + i];
                let row = &mut a[k * n..k * n + i];
                row.iter_mut().zip(&g[..i]).for_each(|(r, x)| *r -= x * aki);
            }
        }
        d[i] = a[i * n + i];
        a[i * n + i] = 1.0;
        for j in 0..i {
            a[j * n + i] = 0.0;
            a[i * n + j] = 0.0;
        }
    }
    Ok(())
}

/// Eigenvalues of the tridiagonal (d, e) by QL with implicit shifts, rotating the rows of
/// `zt` (Q^T) into the eigenvectors.
fn tql2(d: &mut [f64], e: &mut [f64], zt: &mut [f64], n: usize, job: &Job) -> Result<()> {
    for i in 1..n {
        e[i - 1] = e[i];
    }
    e[n - 1] = 0.0;
    for l in 0..n {
        if l.is_multiple_of(64) {
            job.check()?;
        }
        let mut iter = 0;
        loop {
            let mut m = l;
            while m + 1 < n {
                let dd = d[m].abs() + d[m + 1].abs();
                if e[m].abs() + dd == dd {
                    break;
                }
                m += 1;
            }
            if m == l {
                break;
            }
            iter += 1;
            if iter > MAX_ITER {
                return Err(Error::invalid(
                    "Householder",
                    format!("QL did not converge for eigenvalue {l}"),
                    "the matrix may hold non-finite values",
                ));
            }
            let mut g = (d[l + 1] - d[l]) / (2.0 * e[l]);
            let mut r = g.hypot(1.0);
            g = d[m] - d[l] + e[l] / (g + r.copysign(g));
            let (mut s, mut c, mut p) = (1.0, 1.0, 0.0);
            let mut underflow = false;
            for i in (l..m).rev() {
                let f = s * e[i];
                let b = c * e[i];
                r = f.hypot(g);
                e[i + 1] = r;
                if r == 0.0 {
                    d[i + 1] -= p;
                    e[m] = 0.0;
                    underflow = true;
                    break;
                }
                s = f / r;
                c = g / r;
                g = d[i + 1] - p;
                r = (d[i] - g) * s + 2.0 * c * b;
                p = s * r;
                d[i + 1] = g + p;
                g = c * r - b;
                let (zi, zi1) = zt.split_at_mut((i + 1) * n);
                for (x, y) in zi[i * n..].iter_mut().zip(&mut zi1[..n]) {
                    let f = *y;
                    *y = s * *x + c * f;
                    *x = c * *x - s * f;
                }
            }
            if underflow {
                continue;
            }
            d[l] -= p;
            e[l] = g;
            e[m] = 0.0;
        }
    }
    Ok(())
}
