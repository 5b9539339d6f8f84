//! The priors of [`super::solve`]: each bone's weight ([`bone_priors`]) on its turn away from
//! the starting pose ([`turns`]), their part of the objective and of the normal equations.

use super::{SolveConfig, parent_rotation};
use crate::geom::{Real, Vec3};
use crate::rig::{Pose, PosedSkeleton, Rig};
use nalgebra as na;

/// Each bone's local turn from `anchor` to `pose`, in its parent's frame (rad, scaled axis).
pub(super) fn turns(anchor: &Pose, pose: &Pose) -> Vec<Vec3> {
    pose.bones
        .iter()
        .zip(&anchor.bones)
        .map(|(p, a)| (p.rotation * a.rotation.inverse()).scaled_axis())
        .collect()
}

/// The priors' part of the objective: each bone's weight times its squared turn from `anchor`.
pub(super) fn energy(anchor: &Pose, pose: &Pose, prior: &[Real]) -> Real {
    turns(anchor, pose)
        .iter()
        .zip(prior)
        .map(|(t, w)| w * t.norm_squared())
        .sum()
}

/// The priors added to the normal equations `h`, `g` (one world rotation per bone first) at
/// `pose` (`posed`). `prior * |t_b|^2` with `t_b` the turn in the parent's frame; a world step
/// `d_b` turns it by `R_parent^T d_b`, so the gradient (halved, as the markers') is
/// `prior * R_parent t_b` and the curvature `prior * I`.
pub(super) fn add_to_normal_equations(
    rig: &Rig,
    posed: &PosedSkeleton,
    anchor: &Pose,
    pose: &Pose,
    prior: &[Real],
    h: &mut na::DMatrix<Real>,
    g: &mut na::DVector<Real>,
) {
    for (b, t) in turns(anchor, pose).iter().enumerate() {
        let gt = parent_rotation(rig, posed, b) * t * prior[b];
        for k in 0..3 {
            g[3 * b + k] += gt[k];
            h[(3 * b + k, 3 * b + k)] += prior[b];
        }
    }
}

/// Each bone's prior weight: [`SolveConfig::prior_axial`] for the bones whose heads lie on
/// the midline of the rest skeleton (within 1% of its height of the root's sagittal plane),
/// [`SolveConfig::prior_knee`] for `knees`, [`SolveConfig::prior`] for the others.
pub fn bone_priors(rig: &Rig, cfg: &SolveConfig, knees: &[usize]) -> Vec<Real> {
    let heads = rig.skeleton.rest_heads();
    let (lo, hi) = heads
        .iter()
        .fold((Real::MAX, Real::MIN), |(l, h), p| (l.min(p.y), h.max(p.y)));
    let x0 = heads.first().map_or(0.0, |p| p.x);
    heads
        .iter()
        .enumerate()
        .map(|(b, p)| {
            if (p.x - x0).abs() <= 0.01 * (hi - lo) {
                cfg.prior_axial
            } else if knees.contains(&b) {
                cfg.prior_knee
            } else {
                cfg.prior
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::super::solve;
    use super::super::tests::{limb, on};
    use super::*;
    use crate::geom::Quat;

    #[test]
    fn the_midline_and_the_knees_take_their_own_weights() {
        let (rig, _) = limb();
        let cfg = SolveConfig {
            prior_axial: 1e6,
            ..SolveConfig::default()
        };
        // Only the root's head lies on its own sagittal plane; the limb runs along x.
        assert_eq!(bone_priors(&rig, &cfg, &[]), vec![1e6, 0.0, 0.0, 0.0]);
        let knee = SolveConfig {
            prior_knee: 5.0,
            ..cfg
        };
        assert_eq!(bone_priors(&rig, &knee, &[2]), vec![1e6, 0.0, 5.0, 0.0]);
    }

    #[test]
    fn the_energy_is_the_weighted_squared_turn_in_the_parents_frame() {
        let (rig, _) = limb();
        let anchor = Pose::rest(&rig.skeleton);
        let mut pose = anchor.clone();
        pose.rotate(2, &Quat::from_scaled_axis(Vec3::new(0.0, 0.0, 0.3)));
        let t = turns(&anchor, &pose);
        assert!((t[2] - Vec3::new(0.0, 0.0, 0.3)).norm() < 1e-12);
        assert!(t[1].norm() < 1e-12 && t[3].norm() < 1e-12);
        let e = energy(&anchor, &pose, &[0.0, 0.0, 2.0, 7.0]);
        assert!((e - 2.0 * 0.09).abs() < 1e-12, "{e}");
    }

    #[test]
    fn the_midline_is_held_near_the_start_while_the_limb_turns() {
        let (rig, rest) = limb();
        let cfg = SolveConfig {
            prior_axial: 1e6,
            ..SolveConfig::default()
        };
        let mut truth = Pose::rest(&rig.skeleton);
        let q = |x: f64, y: f64, z: f64| Quat::from_scaled_axis(Vec3::new(x, y, z));
        truth.rotate(0, &q(0.0, 0.0, 0.2));
        truth.rotate(2, &q(0.0, 0.0, 0.5));
        let target = rig.deform(&rest, &truth);
        let markers = on(&target);
        let start = Pose::rest(&rig.skeleton);
        let got = solve(&rig, &rest, &markers, &start, &[], &cfg);
        let root_turn = got.bones[0].rotation.angle_to(&start.bones[0].rotation);
        assert!(root_turn < 1e-3, "root turned {root_turn} rad");
        // The limb still bends at the elbow, towards the truth's 0.5 rad.
        let bend = got.bones[2].rotation.angle_to(&start.bones[2].rotation);
        assert!(bend > 0.3, "elbow bent {bend} rad");
    }
}
