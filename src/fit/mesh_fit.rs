//! Mesh fitting (thesis 3.2.2): project every reference vertex to the closest point of the
//! example's surface, then relax (eqs. 3.10-3.12); repeat until the error stops changing.
//!
//! Projection uses the example's [`Bvh`] and only accepts surface points that face the same
//! way as the vertex (within [`MeshFitConfig::max_normal_angle`]), so a vertex on the inner
//! thigh does not snap to the other leg; only vertices that moved since their last projection
//! are projected again. Relaxation ([`super::relax`]) keeps each face's shape as rigid as
//! possible, pulls contour vertices onto the example's contour plane (eq. 3.11) and landmark
//! vertices onto the example's landmarks. The stiffness starts high and falls, so the mesh
//! first follows the example as a whole, then takes its details. Folded triangles are counted
//! against the skeleton-fitted mesh; the rotation-aware edge term keeps them at zero.

use super::relax::{self, Graph};
use crate::bvh::{Bvh, Facing};
use crate::error::Result;
use crate::geom::{Real, Vec3};
use crate::job::Job;
use crate::landmarks::Plane;
use crate::mesh::face_normal;
use rayon::prelude::*;

/// Settings of the mesh fit.
#[derive(Debug, Clone, Copy)]
pub struct MeshFitConfig {
    /// Most project-and-relax iterations.
    pub max_iterations: usize,
    /// Stop when no vertex moves more than this in an iteration (m).
    pub tolerance: Real,
    /// Edge stiffness at the first iteration, relative to the projection weight 1.
    pub stiffness_start: Real,
    /// Edge stiffness reached at the end of the schedule.
    pub stiffness_end: Real,
    /// Iterations over which the stiffness falls from start to end (geometrically).
    pub schedule: usize,
    /// Weight of a contour vertex's pull onto its contour plane.
    pub contour_weight: Real,
    /// Weight of a landmark vertex's pull onto the example's landmark.
    pub landmark_weight: Real,
    /// Largest angle between a vertex normal and the example's face normal for a projection.
    pub max_normal_angle: Real,
    /// Farthest projection accepted (m); beyond it the vertex follows its neighbours only.
    pub max_distance: Real,
    /// A vertex is projected again once it moved this far from its last projection (m).
    pub reproject_distance: Real,
}

impl Default for MeshFitConfig {
    fn default() -> Self {
        MeshFitConfig {
            max_iterations: 40,
            tolerance: 1e-4,
            stiffness_start: 4.0,
            stiffness_end: 0.05,
            schedule: 12,
            contour_weight: 1.0,
            landmark_weight: 4.0,
            max_normal_angle: 70f64.to_radians(),
            max_distance: 0.15,
            reproject_distance: 2e-4,
        }
    }
}

/// A contour of the reference with its example plane.
#[derive(Debug, Clone)]
pub struct ContourTarget {
    /// Reference vertices of the contour.
    pub vertices: Vec<u32>,
    /// The example's contour plane (least-squares plane of its contour points).
    pub plane: Plane,
}

/// What the mesh fit produced.
#[derive(Debug, Clone)]
pub struct MeshFit {
    /// Fitted positions (reference topology, posed like the example).
    pub positions: Vec<Vec3>,
    /// Energy E(M) (eq. 3.12, squared form) after each iteration.
    pub errors: Vec<Real>,
    /// Iterations run.
    pub iterations: usize,
    /// Triangles whose normal turned by more than 90 degrees from the skeleton-fitted mesh.
    pub flips: usize,
    /// Closest-point queries made (re-projection skips vertices that did not move).
    pub queries: usize,
}

/// What the mesh fit works on.
#[derive(Debug, Clone, Copy)]
pub struct MeshFitInput<'a> {
    /// The skeleton-fitted reference (the "original" faces of eq. 3.10).
    pub start: &'a [Vec3],
    /// The reference's triangles.
    pub tris: &'a [[u32; 3]],
    /// The reference's edges.
    pub edges: &'a [(u32, u32)],
    /// The example's surface.
    pub bvh: &'a Bvh,
    /// Contours with the example's planes.
    pub contours: &'a [ContourTarget],
    /// Landmark vertices and the example's landmark points.
    pub landmarks: &'a [(u32, Vec3)],
}

/// Fits `input.start` onto the example surface.
///
/// # Errors
/// [`crate::Error::Cancelled`] between iterations.
///
/// # Performance
/// Per iteration: one closest-point query per moved vertex and three conjugate-gradient solves
/// on the vertex graph; a 1.2k-vertex reference takes a few milliseconds per iteration.
pub fn fit(input: &MeshFitInput, cfg: &MeshFitConfig, job: &Job) -> Result<MeshFit> {
    let MeshFitInput {
        start,
        tris,
        edges,
        bvh,
        contours,
        landmarks,
    } = *input;
    let n = start.len();
    let g = Graph::new(n, edges);
    let mut x = start.to_vec();
    let mut contour_of: Vec<Option<usize>> = vec![None; n];
    for (c, ct) in contours.iter().enumerate() {
        for &v in &ct.vertices {
            if (v as usize) < n {
                contour_of[v as usize] = Some(c);
            }
        }
    }
    let mut landmark_of: Vec<Option<Vec3>> = vec![None; n];
    for &(v, p) in landmarks {
        if (v as usize) < n {
            landmark_of[v as usize] = Some(p);
        }
    }
    // Per-vertex damping of the targets: lowered where a triangle folded, so the shape term
    // wins there (thin features of a detailed example, e.g. ears, that a coarse reference
    // cannot follow without folding).
    let mut damp = vec![1.0; n];
    let mut stiff = vec![1.0; n];
    let mut solver = relax::Solver::new();
    let mut projected_at: Vec<Option<Vec3>> = vec![None; n];
    let mut hit: Vec<Option<Vec3>> = vec![None; n];
    let mut errors = Vec::new();
    let mut queries = 0;
    let mut iterations = 0;
    let decay = (cfg.stiffness_end / cfg.stiffness_start).powf(1.0 / cfg.schedule.max(1) as Real);
    for it in 0..cfg.max_iterations {
        job.check()?;
        iterations = it + 1;
        let alpha = (cfg.stiffness_start * decay.powi(it as i32)).max(cfg.stiffness_end);
        let normals = vertex_normals(&x, tris);
        // Project the vertices that moved.
        let todo: Vec<usize> = (0..n)
            .filter(|&i| projected_at[i].is_none_or(|p| (p - x[i]).norm() > cfg.reproject_distance))
            .collect();
        queries += todo.len();
        let found: Vec<(usize, Option<Vec3>)> = todo
            .par_iter()
            .map(|&i| {
                let h = Facing::new(&normals[i], cfg.max_normal_angle)
                    .and_then(|f| bvh.closest_facing(&x[i], &f, cfg.max_distance))
                    .or_else(|| bvh.closest_within(&x[i], cfg.max_distance * 0.25));
                (i, h.map(|h| h.point))
            })
            .collect();
        for (i, h) in found {
            hit[i] = h;
            projected_at[i] = Some(x[i]);
        }
        // Targets: surface point, moved onto the contour plane, blended with the landmark.
        let mut w = vec![0.0; n];
        let mut t = vec![Vec3::zeros(); n];
        for i in 0..n {
            let mut acc = Vec3::zeros();
            let mut ws = 0.0;
            if let Some(h) = hit[i] {
                acc += h;
                ws += 1.0;
            }
            if let Some(c) = contour_of[i] {
                let base = hit[i].unwrap_or(x[i]);
                acc += contours[c].plane.project(&base) * cfg.contour_weight;
                ws += cfg.contour_weight;
            }
            if let Some(l) = landmark_of[i] {
                acc += l * cfg.landmark_weight;
                ws += cfg.landmark_weight;
            }
            if ws > 0.0 {
                t[i] = acc / ws;
                w[i] = ws;
            }
        }
        let before = x.clone();
        let rots = relax::local_rotations(&g, start, &x);
        let mut reverted = false;
        // Local stiffening relaxes again over the iterations, so a region that had to be held
        // back can follow the surface once its neighbours have settled.
        for (d, k) in damp.iter_mut().zip(stiff.iter_mut()) {
            *d = (*d * RECOVERY).min(1.0);
            *k = (*k / RECOVERY).max(1.0);
        }
        for _try in 0..MAX_UNFOLD_TRIES {
            let wd: Vec<Real> = w.iter().zip(&damp).map(|(a, b)| a * b).collect();
            x.copy_from_slice(&before);
            let solved = solver.solve(&g, start, &rots, alpha, &stiff, &wd, &t, &mut x);
            let folded = if solved {
                folded_triangles(start, &x, tris)
            } else {
                Vec::new()
            };
            if !solved {
                x.copy_from_slice(&before);
                reverted = true;
            }
            if folded.is_empty() {
                break;
            }
            if _try + 1 == MAX_UNFOLD_TRIES {
                // Never accept a folded state: keep the last one without folds.
                x.copy_from_slice(&before);
                reverted = true;
                break;
            }
            for tri in folded {
                for &v in &tris[tri] {
                    let v = v as usize;
                    damp[v] = (damp[v] * 0.25).max(MIN_DAMP);
                    stiff[v] = (stiff[v] * 4.0).min(MAX_STIFF);
                    for &u in g.of(v) {
                        let u = u as usize;
                        damp[u] = (damp[u] * 0.5).max(MIN_DAMP);
                        stiff[u] = (stiff[u] * 2.0).min(MAX_STIFF);
                    }
                }
            }
        }
        errors.push(energy(&g, start, &x, &rots, alpha, &w, &t));
        // The final count comes from the last accepted state.
        let moved = x
            .iter()
            .zip(&before)
            .map(|(a, b)| (a - b).norm())
            .fold(0.0, Real::max);
        job.progress(it + 1, cfg.max_iterations, "mesh fit");
        if it + 1 >= cfg.schedule && moved < cfg.tolerance && !reverted {
            break;
        }
    }
    let flips = count_flips(start, &x, tris);
    Ok(MeshFit {
        positions: x,
        errors,
        iterations,
        flips,
        queries,
    })
}

fn energy(
    g: &Graph,
    rest: &[Vec3],
    x: &[Vec3],
    rots: &[crate::geom::Mat3],
    alpha: Real,
    w: &[Real],
    t: &[Vec3],
) -> Real {
    (0..g.len())
        .into_par_iter()
        .map(|i| {
            let mut e = w[i] * (x[i] - t[i]).norm_squared();
            for &j in g.of(i) {
                let j = j as usize;
                if j > i {
                    let d = (x[i] - x[j]) - (rots[i] + rots[j]) * (rest[i] - rest[j]) * 0.5;
                    e += alpha * d.norm_squared();
                }
            }
            e
        })
        .sum()
}

fn vertex_normals(x: &[Vec3], tris: &[[u32; 3]]) -> Vec<Vec3> {
    let mut n = vec![Vec3::zeros(); x.len()];
    for t in tris {
        let [a, b, c] = t.map(|i| i as usize);
        let w = (x[b] - x[a]).cross(&(x[c] - x[a]));
        n[a] += w;
        n[b] += w;
        n[c] += w;
    }
    n
}

/// Bounds of the local stiffening, so the system stays well conditioned.
const MIN_DAMP: Real = 1e-3;
const MAX_STIFF: Real = 1e3;

/// Per-iteration factor by which local damping and stiffening return towards 1.
const RECOVERY: Real = 1.5;

/// Re-solves of one iteration allowed while triangles fold.
const MAX_UNFOLD_TRIES: usize = 12;

fn folds(a: &[Vec3], b: &[Vec3], t: &[u32; 3]) -> bool {
    let [i, j, k] = t.map(|v| v as usize);
    let na = face_normal(&a[i], &a[j], &a[k]);
    let nb = face_normal(&b[i], &b[j], &b[k]);
    na != Vec3::zeros() && nb.dot(&na) < 0.0
}

fn folded_triangles(a: &[Vec3], b: &[Vec3], tris: &[[u32; 3]]) -> Vec<usize> {
    (0..tris.len()).filter(|&t| folds(a, b, &tris[t])).collect()
}

/// Triangles of `tris` whose normal on `b` points against their normal on `a`.
pub fn count_flips(a: &[Vec3], b: &[Vec3], tris: &[[u32; 3]]) -> usize {
    tris.iter().filter(|t| folds(a, b, t)).count()
}
