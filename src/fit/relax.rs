//! The relaxation step of mesh fitting: a sparse least-squares solve that balances keeping
//! each face's shape (thesis eq. 3.10, with the edges compared after the best local rotation,
//! as-rigid-as-possible) against reaching the projection, contour and landmark targets.
//!
//! For fixed targets and rotations the energy
//! `alpha * sum_e |(x_i - x_j) - R_e (r_i - r_j)|^2 + sum_i w_i |x_i - t_i|^2`
//! is quadratic with the same matrix `alpha * L + diag(w)` for x, y and z: three conjugate
//! gradient solves, warm-started from the current positions.

use crate::geom::{Mat3, Real, Vec3};
use rayon::prelude::*;

/// The mesh's edge graph in compressed-row form (each undirected edge stored both ways).
#[derive(Debug, Clone)]
pub struct Graph {
    offsets: Vec<u32>,
    neighbors: Vec<u32>,
}

impl Graph {
    /// Builds the graph of `edges` over `n` vertices.
    pub fn new(n: usize, edges: &[(u32, u32)]) -> Graph {
        let mut deg = vec![0u32; n + 1];
        for &(a, b) in edges {
            deg[a as usize + 1] += 1;
            deg[b as usize + 1] += 1;
        }
        for i in 0..n {
            deg[i + 1] += deg[i];
        }
        let mut fill = deg.clone();
        let mut neighbors = vec![0u32; deg[n] as usize];
        for &(a, b) in edges {
            neighbors[fill[a as usize] as usize] = b;
            fill[a as usize] += 1;
            neighbors[fill[b as usize] as usize] = a;
            fill[b as usize] += 1;
        }
        Graph {
            offsets: deg,
            neighbors,
        }
    }

    /// Neighbours of vertex `i`.
    pub fn of(&self, i: usize) -> &[u32] {
        &self.neighbors[self.offsets[i] as usize..self.offsets[i + 1] as usize]
    }

    /// Number of vertices.
    pub fn len(&self) -> usize {
        self.offsets.len() - 1
    }

    /// True for an empty graph.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Per-vertex rotations that best map the rest one-rings `rest` onto the current ones `cur`
/// (the ARAP local step: SVD of each ring's covariance).
pub fn local_rotations(g: &Graph, rest: &[Vec3], cur: &[Vec3]) -> Vec<Mat3> {
    (0..g.len())
        .into_par_iter()
        .map(|i| {
            let mut s = Mat3::zeros();
            for &j in g.of(i) {
                let (e0, e1) = (rest[i] - rest[j as usize], cur[i] - cur[j as usize]);
                s += e1 * e0.transpose();
            }
            let svd = s.svd(true, true);
            match (svd.u, svd.v_t) {
                (Some(u), Some(vt)) => {
                    let mut r = u * vt;
                    if r.determinant() < 0.0 {
                        let mut uu = u;
                        let k = (0..3)
                            .min_by(|&a, &b| {
                                svd.singular_values[a].total_cmp(&svd.singular_values[b])
                            })
                            .unwrap_or(2);
                        uu.column_mut(k).neg_mut();
                        r = uu * vt;
                    }
                    r
                }
                _ => Mat3::identity(),
            }
        })
        .collect()
}

/// Solves `(alpha * L + diag(w)) x = alpha * b + w .* t` for each coordinate, where `L` is the
/// uniform graph Laplacian and `b_i = sum_j (R_i + R_j) / 2 (r_i - r_j)`. `x` holds the warm
/// start and receives the solution. Returns the conjugate-gradient iterations used.
///
/// `stiff[i]` scales the stiffness of the edges at vertex `i` (an edge weighs the mean of its
/// two ends), so the fit can stiffen the mesh locally where it folded.
#[allow(clippy::too_many_arguments)]
pub fn solve(
    g: &Graph,
    rest: &[Vec3],
    rotations: &[Mat3],
    alpha: Real,
    stiff: &[Real],
    weights: &[Real],
    targets: &[Vec3],
    x: &mut [Vec3],
) -> usize {
    let n = g.len();
    let ew = |i: usize, j: usize| alpha * 0.5 * (stiff[i] + stiff[j]);
    let rhs: Vec<Vec3> = (0..n)
        .into_par_iter()
        .map(|i| {
            let mut b = Vec3::zeros();
            for &j in g.of(i) {
                let j = j as usize;
                b += (rotations[i] + rotations[j]) * (rest[i] - rest[j]) * (0.5 * ew(i, j));
            }
            b + targets[i] * weights[i]
        })
        .collect();
    let diag: Vec<Real> = (0..n)
        .map(|i| g.of(i).iter().map(|&j| ew(i, j as usize)).sum::<Real>() + weights[i])
        .collect();
    let mut iters = 0;
    for k in 0..3 {
        let b: Vec<Real> = rhs.iter().map(|v| v[k]).collect();
        let mut xk: Vec<Real> = x.iter().map(|v| v[k]).collect();
        iters += cg(g, alpha, stiff, &diag, &b, &mut xk);
        for (v, xv) in x.iter_mut().zip(&xk) {
            v[k] = *xv;
        }
    }
    iters
}

fn matvec(g: &Graph, alpha: Real, stiff: &[Real], diag: &[Real], x: &[Real], out: &mut [Real]) {
    out.par_iter_mut()
        .enumerate()
        .with_min_len(512)
        .for_each(|(i, o)| {
            let s: Real = g
                .of(i)
                .iter()
                .map(|&j| alpha * 0.5 * (stiff[i] + stiff[j as usize]) * x[j as usize])
                .sum();
            *o = diag[i] * x[i] - s;
        });
}

/// Jacobi-preconditioned conjugate gradients on the SPD system.
fn cg(g: &Graph, alpha: Real, stiff: &[Real], diag: &[Real], b: &[Real], x: &mut [Real]) -> usize {
    let n = b.len();
    let mut ax = vec![0.0; n];
    matvec(g, alpha, stiff, diag, x, &mut ax);
    let mut r: Vec<Real> = (0..n).map(|i| b[i] - ax[i]).collect();
    let bnorm = b.iter().map(|v| v * v).sum::<Real>().sqrt().max(1e-30);
    let mut z: Vec<Real> = (0..n).map(|i| r[i] / diag[i]).collect();
    let mut p = z.clone();
    let mut rz: Real = r.iter().zip(&z).map(|(a, b)| a * b).sum();
    let mut ap = vec![0.0; n];
    for it in 0..500 {
        let rnorm = r.iter().map(|v| v * v).sum::<Real>().sqrt();
        if rnorm <= 1e-10 * bnorm {
            return it;
        }
        matvec(g, alpha, stiff, diag, &p, &mut ap);
        let pap: Real = p.iter().zip(&ap).map(|(a, b)| a * b).sum();
        if pap <= 0.0 {
            return it;
        }
        let a = rz / pap;
        for i in 0..n {
            x[i] += a * p[i];
            r[i] -= a * ap[i];
            z[i] = r[i] / diag[i];
        }
        let rz2: Real = r.iter().zip(&z).map(|(a, b)| a * b).sum();
        let beta = rz2 / rz;
        rz = rz2;
        for i in 0..n {
            p[i] = z[i] + beta * p[i];
        }
    }
    500
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn rigid_motion_is_free_and_targets_pull() {
        let rest = vec![
            Vec3::new(0., 0., 0.),
            Vec3::new(1., 0., 0.),
            Vec3::new(0., 1., 0.),
            Vec3::new(0., 0., 1.),
        ];
        let g = Graph::new(4, &[(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)]);
        // A rotated and moved copy as the targets: the solution is the copy itself.
        let r = *crate::geom::Quat::from_euler_angles(0.3, 0.2, -0.4)
            .to_rotation_matrix()
            .matrix();
        let t: Vec<Vec3> = rest
            .iter()
            .map(|p| r * p + Vec3::new(1.0, 2.0, 3.0))
            .collect();
        let mut x = rest.clone();
        for _ in 0..30 {
            let rots = local_rotations(&g, &rest, &x);
            solve(&g, &rest, &rots, 10.0, &[1.0; 4], &[1.0; 4], &t, &mut x);
        }
        for (a, b) in x.iter().zip(&t) {
            assert_relative_eq!(a, b, epsilon = 1e-6);
        }
    }
}
