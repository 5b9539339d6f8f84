//! The relaxation step of mesh fitting: a sparse least-squares solve that balances keeping
//! each face's shape (thesis eq. 3.10, with the edges compared after the best local rotation,
//! as-rigid-as-possible) against reaching the projection, contour and landmark targets.
//!
//! For fixed targets and rotations the energy
//! `alpha * sum_e |(x_i - x_j) - R_e (r_i - r_j)|^2 + sum_i w_i |x_i - t_i|^2`
//! is quadratic with the same matrix `alpha * L + diag(w)` for x, y and z: one sparse
//! Cholesky factorization, three right-hand sides.

use crate::geom::{Mat3, Real, Vec3};
use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Llt, SymbolicLlt};
use faer::sparse::{SparseColMat, Triplet};
use faer::{Mat, Side};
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

/// The linear solve of the relaxation: a sparse Cholesky factorization (faer) of
/// `alpha * L_k + diag(w)`, whose sparsity pattern is the mesh's and never changes, so the
/// symbolic analysis (fill-reducing ordering, elimination tree) is done once per fit and only
/// the numeric factorization is redone per iteration. Direct rather than iterative: the system
/// is dominated by the Laplacian at high stiffness, where conjugate gradients crawl on a 13k
/// vertex mesh.
#[derive(Debug, Default)]
pub struct Solver {
    symbolic: Option<SymbolicLlt<usize>>,
}

/// A vanishing pull of every vertex to where it is, so a piece of mesh with no target at all
/// still has a unique (unmoved) solution.
const ANCHOR: Real = 1e-9;

impl Solver {
    /// A solver with no cached analysis.
    pub fn new() -> Self {
        Self::default()
    }

    /// Solves `(alpha * L_k + diag(w)) x = alpha * b + w .* t` for x, y and z, where `L_k` is
    /// the graph Laplacian with edge weights `(stiff_i + stiff_j) / 2` and
    /// `b_i = sum_j k_ij (R_i + R_j) / 2 (r_i - r_j)`. `x` holds the current positions and
    /// receives the solution (unchanged if the factorization fails).
    #[allow(clippy::too_many_arguments)]
    pub fn solve(
        &mut self,
        g: &Graph,
        rest: &[Vec3],
        rotations: &[Mat3],
        alpha: Real,
        stiff: &[Real],
        weights: &[Real],
        targets: &[Vec3],
        x: &mut [Vec3],
    ) -> bool {
        let n = g.len();
        let ew = |i: usize, j: usize| alpha * 0.5 * (stiff[i] + stiff[j]);
        let mut trip = Vec::with_capacity(n + g.neighbors.len() / 2);
        let mut rhs = Mat::<Real>::zeros(n, 3);
        for i in 0..n {
            let mut b = Vec3::zeros();
            let mut d = weights[i] + ANCHOR * alpha;
            for &j in g.of(i) {
                let j = j as usize;
                let k = ew(i, j);
                b += (rotations[i] + rotations[j]) * (rest[i] - rest[j]) * (0.5 * k);
                d += k;
                if j < i {
                    trip.push(Triplet::new(i, j, -k));
                }
            }
            trip.push(Triplet::new(i, i, d));
            let r = b + targets[i] * weights[i] + x[i] * (ANCHOR * alpha);
            for c in 0..3 {
                rhs[(i, c)] = r[c];
            }
        }
        let Ok(mat) = SparseColMat::<usize, Real>::try_new_from_triplets(n, n, &trip) else {
            return false;
        };
        if self.symbolic.is_none() {
            self.symbolic = SymbolicLlt::try_new(mat.symbolic(), Side::Lower).ok();
        }
        let Some(sym) = self.symbolic.clone() else {
            return false;
        };
        let Ok(llt) = Llt::try_new_with_symbolic(sym, mat.as_ref(), Side::Lower) else {
            return false;
        };
        llt.solve_in_place(rhs.as_mut());
        for (i, p) in x.iter_mut().enumerate() {
            *p = Vec3::new(rhs[(i, 0)], rhs[(i, 1)], rhs[(i, 2)]);
        }
        true
    }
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
        let mut solver = Solver::new();
        for _ in 0..100 {
            let rots = local_rotations(&g, &rest, &x);
            assert!(solver.solve(&g, &rest, &rots, 1.0, &[1.0; 4], &[1.0; 4], &t, &mut x));
        }
        for (a, b) in x.iter().zip(&t) {
            assert_relative_eq!(a, b, epsilon = 1e-6);
        }
    }
}
