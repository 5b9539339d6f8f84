//! The reference's `walk` clip and the examples' poses.
//!
//! The sample skeleton's rest frames are world-aligned (no rest rotations), so a local
//! rotation about X swings a limb forward or back, about Z raises or spreads it, about Y
//! twists it.

use super::body::*;
use crate::geom::{Quat, Real, Vec3, euler_xyz};
use crate::rig::{Channel, ChannelValues, Clip, Interpolation, Pose, Skeleton};
use nalgebra as na;
use rand::Rng;
use serde::Serialize;
use std::collections::BTreeMap;
use std::f64::consts::TAU;

/// Keys of the walk clip (24 intervals over 1 s, the last key equal to the first).
pub const WALK_KEYS: usize = 25;

fn rot(axis: Vec3, deg: Real) -> Quat {
    Quat::from_axis_angle(&na::Unit::new_normalize(axis), deg.to_radians())
}

/// A looping 1 s walk: thighs swing 22 degrees each way, knees bend up to 35 degrees during
/// the swing, arms swing 20 degrees against the legs with elbows bending 0-15 degrees, and
/// the upper spine twists 6 degrees. Rotation channels, LINEAR, first key equal to last.
pub fn walk_clip() -> Clip {
    type Curve = fn(Real) -> Quat;
    let curves: [(usize, Curve); 9] = [
        (THIGH_L, |p| rot(Vec3::x(), -22.0 * p.sin())),
        (THIGH_R, |p| rot(Vec3::x(), 22.0 * p.sin())),
        (CALF_L, |p| rot(Vec3::x(), 35.0 * p.cos().max(0.0))),
        (CALF_R, |p| rot(Vec3::x(), 35.0 * (-p.cos()).max(0.0))),
        (UPPERARM_L, |p| rot(Vec3::x(), 20.0 * p.sin())),
        (UPPERARM_R, |p| rot(Vec3::x(), -20.0 * p.sin())),
        (LOWERARM_L, |p| rot(Vec3::x(), -7.5 + 7.5 * p.sin())),
        (LOWERARM_R, |p| rot(Vec3::x(), -7.5 - 7.5 * p.sin())),
        (SPINE_02, |p| rot(Vec3::y(), 6.0 * p.sin())),
    ];
    let times: Vec<Real> = (0..WALK_KEYS)
        .map(|k| k as Real / (WALK_KEYS - 1) as Real)
        .collect();
    let channels = curves
        .iter()
        .map(|&(bone, f)| {
            let mut q: Vec<Quat> = times[..WALK_KEYS - 1].iter().map(|&t| f(TAU * t)).collect();
            q.push(q[0]);
            Channel {
                bone,
                interpolation: Interpolation::Linear,
                times: times.clone(),
                values: ChannelValues::Rotation(q),
            }
        })
        .collect();
    Clip {
        name: "walk".into(),
        channels,
    }
}

/// An example's pose: the ground truth of how it was posed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PoseParams {
    /// Whole-body turn about +Y at the `Root` (degrees).
    pub yaw_deg: Real,
    /// Per bone, the local rotation `R = Rx(x) Ry(y) Rz(z)` (thesis eq. 3.18) in degrees,
    /// applied in the parent's frame on top of the rest pose.
    pub bones_deg: BTreeMap<String, [Real; 3]>,
}

impl PoseParams {
    /// Draws a pose: arms raised or lowered and swung, elbows and knees bent, legs flexed
    /// and spread, the spine bent and twisted, the body turned.
    pub fn sample(rng: &mut impl Rng) -> Self {
        let mut r = |a: Real, b: Real| rng.random_range(a..b);
        let mut bones = BTreeMap::new();
        let mut put = |b: usize, e: [Real; 3]| {
            bones.insert(BONES[b].0.to_string(), e);
        };
        let raise = r(-12.0, 40.0);
        let raise_r = raise + r(-6.0, 6.0);
        put(UPPERARM_L, [r(-20.0, 20.0), 0.0, raise]);
        put(UPPERARM_R, [r(-20.0, 20.0), 0.0, -raise_r]);
        put(LOWERARM_L, [-r(0.0, 45.0), 0.0, 0.0]);
        put(LOWERARM_R, [-r(0.0, 45.0), 0.0, 0.0]);
        put(THIGH_L, [r(-10.0, 8.0), 0.0, r(-2.0, 7.0)]);
        put(THIGH_R, [r(-10.0, 8.0), 0.0, -r(-2.0, 7.0)]);
        put(CALF_L, [r(0.0, 35.0), 0.0, 0.0]);
        put(CALF_R, [r(0.0, 35.0), 0.0, 0.0]);
        put(SPINE_02, [r(-8.0, 12.0), r(-10.0, 10.0), 0.0]);
        PoseParams {
            yaw_deg: r(-35.0, 35.0),
            bones_deg: bones,
        }
    }

    /// The pose on `skeleton` (the sample skeleton: bones found by name).
    pub fn to_pose(&self, skeleton: &Skeleton) -> Pose {
        let mut pose = Pose::rest(skeleton);
        if let Some(root) = skeleton.find(BONES[ROOT].0) {
            pose.rotate(root, &rot(Vec3::y(), self.yaw_deg));
        }
        for (name, e) in &self.bones_deg {
            if let Some(b) = skeleton.find(name) {
                let m = euler_xyz(e[0].to_radians(), e[1].to_radians(), e[2].to_radians());
                let q = Quat::from_rotation_matrix(&na::Rotation3::from_matrix_unchecked(m));
                pose.rotate(b, &q);
            }
        }
        pose
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn walk_loops_and_swings_the_legs_opposite() {
        let c = walk_clip();
        c.validate(BONE_COUNT).unwrap();
        for ch in &c.channels {
            let ChannelValues::Rotation(q) = &ch.values else {
                panic!("rotation channels only")
            };
            assert_eq!(q[0], q[WALK_KEYS - 1]);
            assert_eq!(ch.interpolation, Interpolation::Linear);
        }
        let l = Layout::new(&BodyParams::reference());
        let sk = super::super::skeleton(&l).unwrap();
        let heads = sk.posed(&c.sample(&sk, 0.25)).heads();
        // A quarter of the way in, the left foot is ahead (+Z) and the right behind.
        assert!(heads[FOOT_L].z > l.heads[FOOT_L].z + 0.1);
        assert!(heads[FOOT_R].z < l.heads[FOOT_R].z - 0.1);
    }
}
