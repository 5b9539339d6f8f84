//! Skin weights from the shape: a vertex follows the bones whose parts it lies on.
//!
//! For each vertex, every bone's nearest part surface is measured; a bone `d` farther than the
//! nearest one gets `exp(-d / SOFTNESS)`. Where two bones' parts meet (knees, elbows, hips)
//! the weights cross over smoothly; a short diffusion over the mesh evens out the seams, and
//! the heaviest four are kept.

use super::body::{BONE_COUNT, BONES};
use super::shape::BodyShape;
use crate::geom::{Real, Vec3};
use crate::rig::SkinWeights;

/// Distance (m) over which a bone's influence falls to 1/e past the nearest bone's part.
pub const SOFTNESS: Real = 0.022;

/// Passes of neighbour averaging after the distance weights.
pub const DIFFUSION: usize = 4;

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
    let side = bone_sides();
    for (row, p) in dense.iter_mut().zip(positions) {
        shape.bone_distances(p, &mut d);
        let dmin = d.iter().copied().fold(Real::INFINITY, Real::min);
        for (w, &db) in row.iter_mut().zip(&d) {
            let x = (db - dmin) / SOFTNESS;
            *w = if x < 8.0 { (-x).exp() } else { 0.0 };
        }
        // A limb's bones fade out towards the body's midline (x = 0; every body is symmetric
        // at rest): where the thighs and glutes meet, the pelvis holds the skin, and neither
        // leg drags the other side's along.
        for (w, &side) in row.iter_mut().zip(&side) {
            if side != 0 {
                *w *= fade(p.x * Real::from(side));
            }
        }
        normalize(row);
    }
    for _ in 0..DIFFUSION {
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
    for (row, p) in dense.iter_mut().zip(positions) {
        // Again after the averaging, which carried some influence back over the midline.
        for (w, &side) in row.iter_mut().zip(&side) {
            if side != 0 {
                *w *= fade(p.x * Real::from(side));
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

/// Distance (m) from the midline over which a limb's influence fades in.
const MIDLINE: Real = 0.05;

/// A limb's share at signed distance `x` from the midline (positive on its own side): 0 up
/// to the midline, rising smoothly to 1 at [`MIDLINE`].
fn fade(x: Real) -> Real {
    let t = (x / MIDLINE).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// +1 for the left limbs' bones, -1 for the right's, 0 for the body's midline.
fn bone_sides() -> [i8; BONE_COUNT] {
    let mut s = [0i8; BONE_COUNT];
    for (b, (name, _)) in BONES.iter().enumerate() {
        s[b] = if name.ends_with("_l") {
            1
        } else if name.ends_with("_r") {
            -1
        } else {
            0
        };
    }
    s
}

fn normalize(row: &mut [Real; BONE_COUNT]) {
    let s: Real = row.iter().sum();
    if s > 0.0 {
        row.iter_mut().for_each(|w| *w /= s);
    }
}
