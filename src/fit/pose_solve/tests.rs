//! Tests of [`super::solve`] on a small blended limb.

use super::*;
use crate::geom::Mat4;
use crate::rig::{Bone, Skeleton, SkinWeights, Transform};

/// A root with a three-bone limb along x, vertices around the limb blended between
/// neighbouring bones near each joint, and a few torso vertices on the root.
pub(super) fn limb() -> (Rig, Vec<Vec3>) {
    let bone = |n: &str, p: Option<usize>, x: f64| Bone {
        name: n.into(),
        parent: p,
        rest: Transform::from_translation(Vec3::new(x, 0.0, 0.0)),
    };
    let sk = Skeleton::new(
        vec![
            bone("root", None, 0.0),
            bone("a", Some(0), 0.2),
            bone("b", Some(1), 0.5),
            bone("c", Some(2), 0.4),
        ],
        Mat4::identity(),
        None,
    )
    .unwrap();
    let mut rest = Vec::new();
    let mut rows = Vec::new();
    for i in 0..=44 {
        let x = 0.2 + i as f64 * 0.025;
        for k in 0..6 {
            let t = k as f64 * std::f64::consts::TAU / 6.0;
            rest.push(Vec3::new(x, 0.06 * t.cos(), 0.05 * t.sin()));
            // Blend over 5 cm either side of the joints at x = 0.7 and 1.1.
            let w = |j: f64| ((x - j) / 0.1 + 0.5).clamp(0.0, 1.0);
            let (wb, wc) = (w(0.7), w(1.1));
            rows.push(vec![(1u16, 1.0 - wb), (2, wb * (1.0 - wc)), (3, wb * wc)]);
        }
    }
    for p in [
        Vec3::new(0.0, 0.3, 0.1),
        Vec3::new(0.05, -0.3, -0.1),
        Vec3::new(-0.1, 0.0, 0.2),
    ] {
        rest.push(p);
        rows.push(vec![(0, 1.0)]);
    }
    let (skin, _) = SkinWeights::from_influences(rows);
    (Rig::new(sk, skin).unwrap(), rest)
}

/// One marker of weight 1 on each vertex, at `points`.
pub(super) fn on(points: &[Vec3]) -> Vec<Marker> {
    points
        .iter()
        .enumerate()
        .map(|(v, p)| Marker::vertex(v as u32, *p, 1.0))
        .collect()
}

#[test]
fn recovers_every_bone_of_a_blended_limb_at_once() {
    let (rig, rest) = limb();
    let mut truth = Pose::rest(&rig.skeleton);
    let q = |x: f64, y: f64, z: f64| Quat::from_scaled_axis(Vec3::new(x, y, z));
    truth.rotate(0, &q(0.1, -0.2, 0.05));
    truth.translate(0, &Vec3::new(0.1, -0.05, 0.2));
    truth.bones[0].scale *= 1.1;
    truth.rotate(1, &q(0.3, 0.1, 0.5));
    truth.rotate(2, &q(-0.2, 0.4, 0.6));
    truth.rotate(3, &q(0.5, 0.0, -0.3));
    let target = rig.deform(&rest, &truth);
    let markers = on(&target);
    let free = SolveConfig {
        prior_axial: 0.0,
        ..SolveConfig::default()
    };
    let start = Pose::rest(&rig.skeleton);
    let got = solve(&rig, &rest, &markers, &start, &[], &free);
    let worst = rig
        .deform(&rest, &got)
        .iter()
        .zip(&target)
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, f64::max);
    assert!(worst < 1e-5, "worst vertex {worst} m");
    // The limb's twist is seen by the off-axis vertices: the rotations themselves come back.
    for b in 1..4 {
        let angle = got.bones[b].rotation.angle_to(&truth.bones[b].rotation);
        assert!(angle < 1e-4, "bone {b}: {angle} rad");
    }
}

#[test]
fn a_shorter_leg_is_stretched_not_bent() {
    let (rig, rest) = limb();
    // A limb shorter than the rig's above and below its middle joint, bent there.
    let mut truth = Pose::rest(&rig.skeleton);
    truth.stretch(1, 0.85);
    truth.stretch(2, 0.9);
    let bend = 0.3;
    truth.rotate(2, &Quat::from_scaled_axis(Vec3::new(0.0, 0.0, bend)));
    let markers = on(&rig.deform(&rest, &truth));
    let start = Pose::rest(&rig.skeleton);
    let free = SolveConfig {
        prior_axial: 0.0,
        stretch_legs: LegStretch::Kept,
        ..SolveConfig::default()
    };
    let legs = SolveConfig {
        stretch_legs: LegStretch::EachBone,
        ..free
    };
    let got = solve(&rig, &rest, &markers, &start, &[2], &legs);
    for (b, s) in [(1, 0.85), (2, 0.9), (3, 1.0)] {
        let got = got.bones[b].stretch;
        assert!((got - s).abs() < 1e-4, "bone {b} stretch {got}, truth {s}");
    }
    let angle = |p: &Pose| p.bones[2].rotation.angle_to(&start.bones[2].rotation);
    assert!((angle(&got) - bend).abs() < 1e-4, "bent {}", angle(&got));
    // Its length kept, the rig cannot meet the shorter limb and bends the joint further.
    let kept = solve(&rig, &rest, &markers, &start, &[2], &free);
    assert!(kept.bones.iter().all(|b| b.stretch == 1.0));
    assert!(angle(&kept) > bend + 0.005, "bent {}", angle(&kept));
    let worst = rig
        .deform(&rest, &kept)
        .iter()
        .zip(&rig.deform(&rest, &truth))
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, f64::max);
    assert!(worst > 0.01, "worst vertex {worst} m");
}

#[test]
fn a_pose_that_already_fits_is_kept() {
    let (rig, rest) = limb();
    let pose = Pose::rest(&rig.skeleton);
    let markers = on(&rest);
    let got = solve(&rig, &rest, &markers, &pose, &[], &SolveConfig::default());
    assert_eq!(got, pose);
}

#[test]
fn a_whole_leg_takes_one_stretch() {
    let (rig, rest) = limb();
    let mut truth = Pose::rest(&rig.skeleton);
    truth.stretch(1, 0.8);
    truth.stretch(2, 0.8);
    truth.rotate(2, &Quat::from_scaled_axis(Vec3::new(0.0, 0.0, 0.3)));
    let markers = on(&rig.deform(&rest, &truth));
    let cfg = SolveConfig {
        prior_axial: 0.0,
        stretch_legs: LegStretch::WholeLeg,
        ..SolveConfig::default()
    };
    let start = Pose::rest(&rig.skeleton);
    let got = solve(&rig, &rest, &markers, &start, &[2], &cfg);
    let (a, b) = (got.bones[1].stretch, got.bones[2].stretch);
    assert_eq!(a, b, "one stretch for thigh and calf");
    assert!((a - 0.8).abs() < 1e-4, "stretch {a}");
}
