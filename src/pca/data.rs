//! The data matrix X (M = 3V rows, N columns, one example per column) and its centring.

use crate::error::{Error, Result};
use crate::geom::Vec3;
use faer::MatMut;
use faer::reborrow::ReborrowMut;
use rayon::prelude::*;

/// N examples of dimension M as an M x N column-major matrix (the thesis's X, table 3.2):
/// column j holds example j's coordinates `x0 y0 z0 x1 y1 z1 ...` (section 3.1, "Representing
/// Model Data").
#[derive(Debug, Clone, PartialEq)]
pub struct DataMatrix {
    rows: usize,
    cols: usize,
    data: Vec<f64>,
}

impl DataMatrix {
    /// Builds X from N models of one topology (each a slice of V positions).
    ///
    /// # Errors
    /// [`Error::Invalid`] for fewer than 2 models, no vertices, a model whose vertex count
    /// differs from the first one's (naming both counts), or a non-finite coordinate (naming
    /// the model and the vertex).
    pub fn from_models(models: &[&[Vec3]]) -> Result<Self> {
        check_count(models.len())?;
        let v = models[0].len();
        if v == 0 {
            return Err(Error::invalid(
                "PCA input",
                "model 0 has no vertices",
                "analyze normalized models in the reference topology",
            ));
        }
        let rows = 3 * v;
        let mut data = Vec::with_capacity(rows * models.len());
        for (j, m) in models.iter().enumerate() {
            if m.len() != v {
                return Err(Error::invalid(
                    format!("PCA input model {j}"),
                    format!("has {} vertices but model 0 has {v}", m.len()),
                    "every model must be normalized to the same reference topology",
                ));
            }
            for (i, p) in m.iter().enumerate() {
                if !(p.x.is_finite() && p.y.is_finite() && p.z.is_finite()) {
                    return Err(Error::invalid(
                        format!("PCA input model {j}"),
                        format!("vertex {i} has a non-finite coordinate ({p:?})"),
                        "re-run the normalizer on that model or drop it",
                    ));
                }
                data.extend_from_slice(&[p.x, p.y, p.z]);
            }
        }
        Ok(DataMatrix {
            rows,
            cols: models.len(),
            data,
        })
    }

    /// Wraps an M x N column-major buffer.
    ///
    /// # Errors
    /// [`Error::Invalid`] when `data.len() != rows * cols`, for fewer than 2 columns, no rows,
    /// or a non-finite entry.
    pub fn from_column_major(rows: usize, cols: usize, data: Vec<f64>) -> Result<Self> {
        check_count(cols)?;
        if rows == 0 || Some(data.len()) != rows.checked_mul(cols) {
            return Err(Error::invalid(
                "PCA input",
                format!(
                    "a {rows} x {cols} matrix needs {} values, got {}",
                    rows.saturating_mul(cols),
                    data.len()
                ),
                "pass M = 3V rows and one column per example",
            ));
        }
        if let Some(i) = data.iter().position(|x| !x.is_finite()) {
            return Err(Error::invalid(
                format!("PCA input example {}", i / rows),
                format!("coordinate {} is not finite", i % rows),
                "drop or repair that example",
            ));
        }
        Ok(DataMatrix { rows, cols, data })
    }

    /// M, the dimension (3 x vertices for models).
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// N, the number of examples.
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// The column-major values.
    pub fn as_slice(&self) -> &[f64] {
        &self.data
    }

    /// Example `j` (one column).
    pub fn column(&self, j: usize) -> &[f64] {
        &self.data[j * self.rows..(j + 1) * self.rows]
    }

    /// The buffer, giving up the matrix.
    pub fn into_vec(self) -> Vec<f64> {
        self.data
    }

    /// The mean example mu (eq. 3.2).
    pub fn mean(&self) -> Vec<f64> {
        let mut mu = vec![0.0; self.rows];
        for c in self.data.chunks_exact(self.rows) {
            mu.iter_mut().zip(c).for_each(|(m, x)| *m += x);
        }
        let inv = 1.0 / self.cols as f64;
        mu.iter_mut().for_each(|m| *m *= inv);
        mu
    }

    /// Subtracts the mean in place, turning X into B (eq. 3.3); returns the mean and B's buffer.
    pub fn into_centered(self) -> (Vec<f64>, Vec<f64>) {
        let mut b = self.data;
        let mu = centre_in_place(&mut b, self.rows, self.cols);
        (mu, b)
    }

    /// B as a new buffer (X is kept), with the mean.
    pub fn centered(&self) -> (Vec<f64>, Vec<f64>) {
        let mut b = self.data.clone();
        let mu = centre_in_place(&mut b, self.rows, self.cols);
        (mu, b)
    }
}

/// Bytes of B one centring task holds (its rows of every column), so that a block is summed
/// and then subtracted while it is still in the core's cache.
const CENTRE_BLOCK_BYTES: usize = 256 * 1024;

/// Subtracts each row's mean from `b` (rows x cols, column-major) in place and returns the
/// means: the same values as [`DataMatrix::mean`] (each row sums its columns in order), but
/// with the row blocks in parallel and one pass over memory instead of two.
fn centre_in_place(b: &mut [f64], rows: usize, cols: usize) -> Vec<f64> {
    let mut mu = vec![0.0; rows];
    let threads = rayon::current_num_threads().max(1);
    let chunk = (CENTRE_BLOCK_BYTES / (8 * cols))
        .clamp(64, 8192)
        .min(rows.div_ceil(threads))
        .max(1);
    let inv = 1.0 / cols as f64;
    MatMut::from_column_major_slice_mut(b, rows, cols)
        .par_row_chunks_mut(chunk)
        .zip(mu.par_chunks_mut(chunk))
        .for_each(|(mut blk, mu)| {
            for j in 0..cols {
                let c = column(blk.rb_mut(), j);
                mu.iter_mut().zip(c.iter()).for_each(|(m, x)| *m += x);
            }
            mu.iter_mut().for_each(|m| *m *= inv);
            for j in 0..cols {
                let c = column(blk.rb_mut(), j);
                c.iter_mut().zip(mu.iter()).for_each(|(x, m)| *x -= m);
            }
        });
    mu
}

/// Column `j` of a column-major block as a slice.
fn column<'a>(blk: MatMut<'a, f64>, j: usize) -> &'a mut [f64] {
    blk.col_mut(j)
        .try_as_col_major_mut()
        .expect("row blocks of a column-major matrix keep unit row stride")
        .as_slice_mut()
}

fn check_count(n: usize) -> Result<()> {
    if n < 2 {
        return Err(Error::invalid(
            "PCA input",
            format!("{n} model(s); a PCA needs at least 2"),
            "give two or more normalized models",
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layout_mean_and_centring() {
        let a = [Vec3::new(1.0, 2.0, 3.0), Vec3::new(4.0, 5.0, 6.0)];
        let b = [Vec3::new(3.0, 2.0, 1.0), Vec3::new(0.0, 1.0, 2.0)];
        let x = DataMatrix::from_models(&[&a, &b]).unwrap();
        assert_eq!((x.rows(), x.cols()), (6, 2));
        assert_eq!(x.column(1), &[3.0, 2.0, 1.0, 0.0, 1.0, 2.0]);
        assert_eq!(x.mean(), vec![2.0, 2.0, 2.0, 2.0, 3.0, 4.0]);
        let (mu, c) = x.centered();
        let (mu2, c2) = x.clone().into_centered();
        assert_eq!((mu.clone(), c.clone()), (mu2, c2));
        assert_eq!(&c[..6], &[-1.0, 0.0, 1.0, 2.0, 2.0, 2.0]);
    }

    #[test]
    fn the_parallel_centring_gives_the_sequential_mean_bitwise() {
        // Shapes around the block sizes: one row, fewer rows than threads, blocks with a
        // remainder, and wide matrices whose blocks are the 64-row minimum.
        for (rows, cols) in [(1, 2), (3, 5), (1000, 3), (4099, 7), (777, 600)] {
            let data: Vec<f64> = (0..rows * cols)
                .map(|i| ((i * 7919) % 1013) as f64 * 0.37 - 150.0)
                .collect();
            let x = DataMatrix::from_column_major(rows, cols, data.clone()).unwrap();
            let (mu, b) = x.centered();
            assert_eq!(mu, x.mean(), "{rows} x {cols}");
            for (i, (bv, xv)) in b.iter().zip(&data).enumerate() {
                assert_eq!(*bv, xv - mu[i % rows], "{rows} x {cols}, entry {i}");
            }
            assert_eq!(x.into_centered(), (mu, b));
        }
    }

    #[test]
    fn bad_input_is_named() {
        let a = [Vec3::zeros(); 3];
        let b = [Vec3::zeros(); 2];
        let e = DataMatrix::from_models(&[&a, &b]).unwrap_err().to_string();
        assert!(e.contains("model 1") && e.contains("2 vertices") && e.contains("has 3"));
        let e = DataMatrix::from_models(&[&a]).unwrap_err().to_string();
        assert!(e.contains("at least 2"), "{e}");
        let mut c = a;
        c[2].y = f64::NAN;
        let e = DataMatrix::from_models(&[&a, &c]).unwrap_err().to_string();
        assert!(e.contains("vertex 2") && e.contains("model 1"), "{e}");
        assert!(DataMatrix::from_column_major(3, 2, vec![0.0; 5]).is_err());
        let e = DataMatrix::from_column_major(2, 2, vec![0.0, 1.0, f64::INFINITY, 0.0])
            .unwrap_err()
            .to_string();
        assert!(e.contains("example 1") && e.contains("coordinate 0"), "{e}");
    }
}
