//! Skin weights from the shape: a vertex follows the bones whose parts it lies on.
//!
//! For each vertex, every bone's nearest part surface is measured; a bone `d` farther than the
//! nearest one gets `exp(-d / SOFTNESS)`. Where two bones' parts meet (knees, elbows, hips)
//! the weights cross over smoothly; a short diffusion over the mesh evens out the seams, and
//! the heaviest four are kept.

use super::body::BONE_COUNT;
use super::shape::BodyShape;
use crate::geom::{Real, Vec3};
use crate::rig::SkinWeights;

/// Distance (m) over which a bone's influence falls to 1/e past the nearest bone's part.
pub const SOFTNESS: Real = 0.014;

/// Influences kept per vertex.
pub const KEPT: usize = 4;

/// Skin weights of the vertices `positions` (with mesh neighbours `neighbors`) on the bones
/// of `shape`: at most [`KEPT`] per vertex, every vertex weighted, each row summing to 1.
///
/// # Performance
/// O(V * parts) for the distances, O(E * bones) per diffusion pass.
pub fn skin_weights(shape: &BodyShape, positions: &[Vec3], neighbors: &[Vec<u32>]) -> SkinWeights {
    let n = positions.len();
    let mut dense = vec![[0.0; BONE_COUNT]; n];
    let mut d = [0.0; BONE_COUNT];
    for (row, p) in dense.iter_mut().zip(positions) {
        shape.bone_distances(p, &mut d);
        let dmin = d.iter().copied().fold(Real::INFINITY, Real::min);
        for (w, &db) in row.iter_mut().zip(&d) {
            let x = (db - dmin) / SOFTNESS;
            *w = if x < 8.0 { (-x).exp() } else { 0.0 };
        }
        normalize(row);
    }
    for _ in 0..2 {
        let prev = dense.clone();
        for (v, row) in dense.iter_mut().enumerate() {
            let nb = &neighbors[v];
            if nb.is_empty() {
                continue;
            }
            let inv = 1.0 / nb.len() as Real;
            for (b, w) in row.iter_mut().enumerate() {
                let mean: Real = nb.iter().map(|&u| prev[u as usize][b]).sum::<Real>() * inv;
                *w = 0.5 * *w + 0.5 * mean;
            }
        }
    }
    let rows = dense.iter().map(|row| {
        let mut idx: Vec<usize> = (0..BONE_COUNT).filter(|&b| row[b] > 0.0).collect();
        idx.sort_by(|&a, &b| row[b].total_cmp(&row[a]).then(a.cmp(&b)));
        idx.truncate(KEPT);
        let top = row[idx[0]];
        // Drop slivers of influence: they cost a matrix per vertex and move nothing visibly.
        idx.retain(|&b| row[b] >= 0.02 * top);
        idx.into_iter()
            .map(|b| (b as u16, row[b]))
            .collect::<Vec<_>>()
    });
    SkinWeights::from_influences(rows).0
}

fn normalize(row: &mut [Real; BONE_COUNT]) {
    let s: Real = row.iter().sum();
    if s > 0.0 {
        row.iter_mut().for_each(|w| *w /= s);
    }
}
