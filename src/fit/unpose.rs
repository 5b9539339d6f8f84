//! Back to the rest pose (the thesis's open problem 4.9.4): undo the fitted pose by inverse
//! skinning, so that PCA sees shape, not pose.
//!
//! The fitted pose mixes pose (bone rotations, the root's placement) and shape (bone stretches
//! and the overall scale). [`shape_pose`] keeps only the shape; [`unpose`] maps each fitted
//! vertex `x` to `M_shape(v) * M_fit(v)^-1 * x`, where `M(v) = sum_b w_b K_b` is the vertex's
//! blended skinning matrix. The result is the example's body standing in the reference's rest
//! pose, with its own proportions.

use crate::geom::{Mat4, Vec3, transform_point};
use crate::rig::{Pose, Rig};
use rayon::prelude::*;

/// The shape part of a fitted pose: rest rotations and offsets, the fitted stretches, and the
/// roots' fitted scale.
pub fn shape_pose(rig: &Rig, fitted: &Pose) -> Pose {
    let mut p = Pose::rest(&rig.skeleton);
    for (b, bp) in p.bones.iter_mut().enumerate() {
        bp.stretch = fitted.bones[b].stretch;
        if rig.skeleton.bones()[b].parent.is_none() {
            bp.scale = fitted.bones[b].scale;
        }
    }
    p
}

fn blended(rig: &Rig, skin: &[Mat4], v: usize) -> Mat4 {
    let (js, ws) = rig.skin.influences(v);
    let mut m = Mat4::zeros();
    for (&j, &w) in js.iter().zip(ws) {
        m += skin[j as usize] * w;
    }
    m
}

/// Maps `fitted` positions (posed by `pose`) to `target`'s pose, vertex by vertex.
/// A vertex whose blended matrix is singular keeps its position.
pub fn repose(rig: &Rig, fitted: &[Vec3], pose: &Pose, target: &Pose) -> Vec<Vec3> {
    let kf = rig.skeleton.posed(pose).skin;
    let kt = rig.skeleton.posed(target).skin;
    fitted
        .par_iter()
        .enumerate()
        .map(|(v, x)| {
            let mf = blended(rig, &kf, v);
            match mf.try_inverse() {
                Some(inv) => transform_point(&(blended(rig, &kt, v) * inv), x),
                None => *x,
            }
        })
        .collect()
}

/// `fitted` (posed by `pose`) brought to the rest pose with the fitted shape kept.
pub fn unpose(rig: &Rig, fitted: &[Vec3], pose: &Pose) -> Vec<Vec3> {
    repose(rig, fitted, pose, &shape_pose(rig, pose))
}

/// The height of the ground a body stands on: the mean height of `feet` (vertex indices of
/// the heels and toes), or the lowest vertex when none are given.
pub fn ground_height(positions: &[Vec3], feet: &[u32]) -> f64 {
    let pts: Vec<f64> = feet
        .iter()
        .filter_map(|&v| positions.get(v as usize))
        .map(|p| p.y)
        .collect();
    if pts.is_empty() {
        positions.iter().map(|p| p.y).fold(f64::INFINITY, f64::min)
    } else {
        pts.iter().sum::<f64>() / pts.len() as f64
    }
}

/// Moves `positions` vertically so they stand on the ground at `ground` (as measured by
/// [`ground_height`] with the same `feet`). Normalized bodies stand on the reference's ground
/// plane, as characters do in a game and as MakeHuman places its bodies, so that a taller body
/// grows upwards instead of its legs reaching below the floor.
pub fn stand_on(positions: &mut [Vec3], feet: &[u32], ground: f64) -> f64 {
    let dy = ground - ground_height(positions, feet);
    for p in positions.iter_mut() {
        p.y += dy;
    }
    dy
}
