//! Body parameters, the sample skeleton's bones, and where the generator places each joint.
//!
//! Every length is a fraction of the stature, taken from common anthropometric proportions
//! (hip joint at 0.53 H, knee at 0.285 H, shoulder at about 0.82 H), then bent by the
//! parameters. The rest pose is an A-pose: arms 50 degrees below horizontal, forearms slightly
//! forward, legs slightly apart, feet on the ground (y = 0), facing +Z, the body's left at +X.

use crate::geom::{Real, Vec3};
use rand::Rng;
use serde::Serialize;
use std::collections::BTreeMap;

/// Bone names and parents, in joint order (MakeHuman game-engine names).
pub const BONES: [(&str, Option<usize>); 23] = [
    ("Root", None),
    ("pelvis", Some(ROOT)),
    ("spine_01", Some(PELVIS)),
    ("spine_02", Some(SPINE_01)),
    ("spine_03", Some(SPINE_02)),
    ("neck_01", Some(SPINE_03)),
    ("head", Some(NECK)),
    ("clavicle_l", Some(SPINE_03)),
    ("upperarm_l", Some(CLAVICLE_L)),
    ("lowerarm_l", Some(UPPERARM_L)),
    ("hand_l", Some(LOWERARM_L)),
    ("clavicle_r", Some(SPINE_03)),
    ("upperarm_r", Some(CLAVICLE_R)),
    ("lowerarm_r", Some(UPPERARM_R)),
    ("hand_r", Some(LOWERARM_R)),
    ("thigh_l", Some(PELVIS)),
    ("calf_l", Some(THIGH_L)),
    ("foot_l", Some(CALF_L)),
    ("ball_l", Some(FOOT_L)),
    ("thigh_r", Some(PELVIS)),
    ("calf_r", Some(THIGH_R)),
    ("foot_r", Some(CALF_R)),
    ("ball_r", Some(FOOT_R)),
];

/// Number of bones of the sample skeleton.
pub const BONE_COUNT: usize = BONES.len();

/// Joint index of `Root` (on the ground between the feet).
pub const ROOT: usize = 0;
/// Joint index of `pelvis`.
pub const PELVIS: usize = 1;
/// Joint index of `spine_01`.
pub const SPINE_01: usize = 2;
/// Joint index of `spine_02`.
pub const SPINE_02: usize = 3;
/// Joint index of `spine_03`.
pub const SPINE_03: usize = 4;
/// Joint index of `neck_01`.
pub const NECK: usize = 5;
/// Joint index of `head`.
pub const HEAD: usize = 6;
/// Joint index of `clavicle_l`.
pub const CLAVICLE_L: usize = 7;
/// Joint index of `upperarm_l`.
pub const UPPERARM_L: usize = 8;
/// Joint index of `lowerarm_l`.
pub const LOWERARM_L: usize = 9;
/// Joint index of `hand_l`.
pub const HAND_L: usize = 10;
/// Joint index of `clavicle_r`.
pub const CLAVICLE_R: usize = 11;
/// Joint index of `upperarm_r`.
pub const UPPERARM_R: usize = 12;
/// Joint index of `lowerarm_r`.
pub const LOWERARM_R: usize = 13;
/// Joint index of `hand_r`.
pub const HAND_R: usize = 14;
/// Joint index of `thigh_l`.
pub const THIGH_L: usize = 15;
/// Joint index of `calf_l`.
pub const CALF_L: usize = 16;
/// Joint index of `foot_l`.
pub const FOOT_L: usize = 17;
/// Joint index of `ball_l`.
pub const BALL_L: usize = 18;
/// Joint index of `thigh_r`.
pub const THIGH_R: usize = 19;
/// Joint index of `calf_r`.
pub const CALF_R: usize = 20;
/// Joint index of `foot_r`.
pub const FOOT_R: usize = 21;
/// Joint index of `ball_r`.
pub const BALL_R: usize = 22;

/// Arm angle below horizontal in the rest A-pose (degrees).
pub const A_POSE_ARM_DEG: Real = 50.0;

/// The shape parameters of one body: the ground truth an example is generated from.
/// Factors are 1 for the reference body.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BodyParams {
    /// Standing height, ground to the top of the head (m).
    pub stature_m: Real,
    /// Radius factor of torso and limbs (fat and frame).
    pub girth: Real,
    /// Extra bulge of biceps, forearms, thighs, calves and shoulders (factor).
    pub muscle: Real,
    /// Belly protrusion in [0, 1] (0: flat).
    pub belly: Real,
    /// Shoulder width factor.
    pub shoulders: Real,
    /// Hip width factor.
    pub hips: Real,
    /// Chest size factor (width and depth of the rib cage).
    pub chest: Real,
    /// Leg length factor (the torso takes up the difference: stature is kept).
    pub legs: Real,
    /// Arm length factor.
    pub arms: Real,
    /// Head size factor.
    pub head: Real,
    /// Jaw size factor.
    pub jaw: Real,
}

impl BodyParams {
    /// The reference body: 1.75 m, every factor 1, a slight belly.
    pub fn reference() -> Self {
        BodyParams {
            stature_m: 1.75,
            girth: 1.0,
            muscle: 1.0,
            belly: 0.25,
            shoulders: 1.0,
            hips: 1.0,
            chest: 1.0,
            legs: 1.0,
            arms: 1.0,
            head: 1.0,
            jaw: 1.0,
        }
    }

    /// The intuitive annotations of the reference (all 0.5).
    pub fn reference_annotations() -> BTreeMap<String, Real> {
        ANNOTATIONS.iter().map(|n| (n.to_string(), 0.5)).collect()
    }

    /// Draws a body: four intuitive traits in [0, 1] (`height`, `weight`, `muscle`, `orcish`,
    /// returned as the annotations) drive the parameters, plus independent noise so the
    /// traits do not explain everything.
    pub fn sample(rng: &mut impl Rng) -> (Self, BTreeMap<String, Real>) {
        let mut u = || rng.random::<Real>();
        let (height, weight, muscle, orcish) = (u(), u(), u(), u());
        let mut n = || 2.0 * rng.random::<Real>() - 1.0;
        let p = BodyParams {
            stature_m: 1.50 + 0.45 * height,
            girth: 0.86 + 0.34 * weight + 0.08 * orcish + 0.03 * n(),
            muscle: 0.85 + 0.35 * muscle + 0.04 * n(),
            belly: (1.25 * weight - 0.25 + 0.15 * n()).clamp(0.0, 1.0),
            shoulders: 0.90 + 0.12 * muscle + 0.10 * orcish + 0.04 * n(),
            hips: 0.90 + 0.12 * weight + 0.06 * n(),
            chest: 0.92 + 0.10 * muscle + 0.06 * weight + 0.04 * n(),
            legs: 0.97 - 0.05 * orcish + 0.03 * n(),
            arms: 0.97 + 0.10 * orcish + 0.03 * n(),
            head: 1.06 - 0.08 * height - 0.04 * orcish + 0.03 * n(),
            jaw: 0.95 + 0.35 * orcish + 0.05 * n(),
        };
        let ann = [height, weight, muscle, orcish];
        (
            p,
            ANNOTATIONS
                .iter()
                .zip(ann)
                .map(|(k, v)| (k.to_string(), v))
                .collect(),
        )
    }
}

/// The annotation names every sample carries (each in [0, 1]).
pub const ANNOTATIONS: [&str; 4] = ["height", "weight", "muscle", "orcish"];

/// Where the generator puts every joint of one body at rest, and the extra points the shape
/// and the landmarks hang from.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    /// The body's parameters.
    pub params: BodyParams,
    /// Rest world position of each bone's head, in joint order.
    pub heads: [Vec3; BONE_COUNT],
    /// End of each bone's segment (the child joint, or for leaves the tip of the part):
    /// what skin weights and contours measure along.
    pub ends: [Vec3; BONE_COUNT],
    /// Top of the skull.
    pub head_top: Vec3,
    /// Tip of each mitten (left, right).
    pub hand_tips: [Vec3; 2],
    /// Tip of each foot (left, right).
    pub toe_tips: [Vec3; 2],
    /// Back of each heel on the ground (left, right).
    pub heels: [Vec3; 2],
}

impl Layout {
    /// Places the joints of a body with parameters `p`.
    pub fn new(p: &BodyParams) -> Layout {
        let h = p.stature_m;
        let v = Vec3::new;
        let ankle_y = 0.045 * h;
        let calf_len = 0.240 * h * p.legs;
        let thigh_len = 0.245 * h * p.legs;
        let hip_x = 0.054 * h * p.hips * (0.6 + 0.4 * p.girth);
        let ankle_x = hip_x + 0.028 * h;
        let knee_y = ankle_y + calf_len;
        let hip_y = knee_y + thigh_len;
        let knee_x = hip_x + (ankle_x - hip_x) * thigh_len / (thigh_len + calf_len);
        let head_h = 0.120 * h * p.head;
        let head_y = h - head_h;
        let neck_y = head_y - 0.050 * h;
        let pelvis_y = hip_y + 0.035 * h;
        let span = neck_y - pelvis_y;
        let mut heads = [Vec3::zeros(); BONE_COUNT];
        heads[ROOT] = Vec3::zeros();
        heads[PELVIS] = v(0.0, pelvis_y, -0.004 * h);
        heads[SPINE_01] = v(0.0, pelvis_y + 0.12 * span, -0.010 * h);
        heads[SPINE_02] = v(0.0, pelvis_y + 0.36 * span, -0.012 * h);
        heads[SPINE_03] = v(0.0, pelvis_y + 0.60 * span, -0.010 * h);
        heads[NECK] = v(0.0, neck_y, -0.008 * h);
        heads[HEAD] = v(0.0, head_y, 0.000);
        let a = A_POSE_ARM_DEG.to_radians();
        let upper = 0.186 * h * p.arms;
        let fore = 0.150 * h * p.arms;
        let hand = 0.105 * h * (0.5 + 0.5 * p.arms);
        for (side, s) in [(0usize, 1.0), (1, -1.0)] {
            let (cl, ua, la, ha) = if side == 0 {
                (CLAVICLE_L, UPPERARM_L, LOWERARM_L, HAND_L)
            } else {
                (CLAVICLE_R, UPPERARM_R, LOWERARM_R, HAND_R)
            };
            heads[cl] = v(s * 0.012 * h, neck_y - 0.012 * h, 0.006 * h);
            let shoulder = v(s * 0.104 * h * p.shoulders, neck_y - 0.018 * h, -0.006 * h);
            heads[ua] = shoulder;
            let d_upper = v(s * a.cos(), -a.sin(), 0.0);
            heads[la] = shoulder + d_upper * upper;
            let d_fore = v(s * a.cos(), -a.sin(), 0.22).normalize();
            heads[ha] = heads[la] + d_fore * fore;
            let (th, ca, fo, ba) = if side == 0 {
                (THIGH_L, CALF_L, FOOT_L, BALL_L)
            } else {
                (THIGH_R, CALF_R, FOOT_R, BALL_R)
            };
            heads[th] = v(s * hip_x, hip_y, 0.0);
            heads[ca] = v(s * knee_x, knee_y, 0.006 * h);
            heads[fo] = v(s * ankle_x, ankle_y, -0.004 * h);
            heads[ba] = v(s * (ankle_x + 0.006 * h), 0.016 * h, 0.100 * h);
        }
        let mut ends = [Vec3::zeros(); BONE_COUNT];
        for (b, (_, parent)) in BONES.iter().enumerate() {
            if let Some(p) = parent {
                ends[*p] = heads[b];
            }
        }
        // Bones with several children end at the one their segment leads to.
        ends[ROOT] = heads[PELVIS];
        ends[PELVIS] = heads[SPINE_01];
        ends[SPINE_03] = heads[NECK];
        let head_top = v(0.0, h, 0.004 * h);
        ends[HEAD] = head_top;
        let mut hand_tips = [Vec3::zeros(); 2];
        let mut toe_tips = [Vec3::zeros(); 2];
        let mut heels = [Vec3::zeros(); 2];
        for (side, (la, ha, fo, ba)) in [
            (LOWERARM_L, HAND_L, FOOT_L, BALL_L),
            (LOWERARM_R, HAND_R, FOOT_R, BALL_R),
        ]
        .into_iter()
        .enumerate()
        {
            let d = (heads[ha] - heads[la]).normalize();
            hand_tips[side] = heads[ha] + d * hand;
            ends[ha] = hand_tips[side];
            let f = heads[ba] - heads[fo];
            toe_tips[side] = heads[ba] + Vec3::new(0.0, 0.0, 0.045 * h) + f.x * 0.1 * Vec3::x();
            toe_tips[side].y = 0.012 * h;
            ends[ba] = toe_tips[side];
            heels[side] = v(heads[fo].x, 0.006 * h, heads[fo].z - 0.045 * h);
        }
        Layout {
            params: *p,
            heads,
            ends,
            head_top,
            hand_tips,
            toe_tips,
            heels,
        }
    }

    /// Rest joint heads by bone name (what the manifest records).
    pub fn heads_by_name(&self) -> BTreeMap<String, [Real; 3]> {
        BONES
            .iter()
            .zip(&self.heads)
            .map(|((n, _), h)| (n.to_string(), [h.x, h.y, h.z]))
            .collect()
    }

    /// The unit direction of bone `b`'s segment.
    pub fn dir(&self, b: usize) -> Vec3 {
        (self.ends[b] - self.heads[b])
            .try_normalize(1e-12)
            .unwrap_or_else(Vec3::y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_layout_is_plausible_and_symmetric() {
        let l = Layout::new(&BodyParams::reference());
        let h = 1.75;
        assert!((l.heads[THIGH_L].y / h - 0.53).abs() < 0.01);
        assert!((l.heads[CALF_L].y / h - 0.285).abs() < 0.01);
        assert!((l.heads[UPPERARM_L].y / h - 0.82).abs() < 0.02);
        for (a, b) in [(UPPERARM_L, UPPERARM_R), (HAND_L, HAND_R), (BALL_L, BALL_R)] {
            assert!((l.heads[a].x + l.heads[b].x).abs() < 1e-12);
            assert!(l.heads[a].x > 0.0, "left is +X");
        }
        // Parents come before children, so joint order is a valid glTF joint list.
        for (i, (_, p)) in BONES.iter().enumerate() {
            assert!(p.is_none_or(|p| p < i));
        }
    }

    #[test]
    fn sampled_annotations_are_in_unit_range() {
        use rand::SeedableRng;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for _ in 0..50 {
            let (p, a) = BodyParams::sample(&mut rng);
            assert!(a.values().all(|v| (0.0..=1.0).contains(v)));
            assert!((1.5..=1.95).contains(&p.stature_m));
            assert!((0.0..=1.0).contains(&p.belly));
        }
    }
}
