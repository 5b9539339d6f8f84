//! Landmark conventions: where on a body each named landmark and contour goes, relative to the
//! detected parts, learned from any body whose landmarks are known (a reference model) and
//! applied to any other.
//!
//! A landmark is a *probe*: a ray from a part's axis at parameter `u` in a direction fixed in
//! the axis's frame (shoulders, elbows, knees, nape, ...), the surface point farthest in a
//! direction among the vertices near a part's extremity (hand tips, toes, heels), a ray from
//! the head's centre (head top), or the detected crotch. A contour is a plane through a point of a part's frame with a normal
//! fixed in that frame; its points are the section ring around the axis.

use super::body::{Feature, Part};
use crate::geom::Real;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

mod build;
mod learn;
mod merge;

/// How one landmark is found.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Probe {
    /// The first surface hit of a ray from the axis of `part` at `u`, direction `dir` in the
    /// axis frame (t, v, w); `radius` is how far (fraction of height) the surface was.
    Ray {
        /// The part.
        part: Part,
        /// The feature the ray's origin is placed from.
        anchor: Feature,
        /// Distance of the origin past the feature, fraction of height.
        offset: Real,
        /// Unit direction in the frame.
        dir: [Real; 3],
        /// Hit distance on the body it was learned from, as a fraction of its height.
        radius: Real,
        /// More features the origin is placed from, each with the origin's distance past it
        /// (fraction of height): the origin goes to the mean of all the placements the part
        /// has ([`also_of`]).
        #[serde(default, skip_serializing_if = "Vec::is_empty")]
        also: Vec<(Feature, Real)>,
    },
    /// The vertex farthest along `dir` (frame of `part` at its extremity) among the vertices
    /// whose surface distance from the extremity lies in `window` (fractions of height).
    Extreme {
        /// The part.
        part: Part,
        /// Unit direction in the frame.
        dir: [Real; 3],
        /// Surface distances from the extremity, fractions of height.
        window: [Real; 2],
    },
    /// The head top: the surface hit of a ray from the head's centre, direction `dir` in the
    /// torso's frame at the head (t from the neck to the head's centre). The crown is nearly
    /// flat from front to back, so the vertex farthest in a fixed direction (an
    /// [`Probe::Extreme`]) slides along it with a few degrees of turn (30-60 mm on the
    /// `makehuman-wide` bodies); a ray's hit moves with the turn alone.
    Head {
        /// Unit direction in the frame.
        dir: [Real; 3],
        /// Hit distance on the body it was learned from, as a fraction of its height.
        radius: Real,
    },
    /// The first downward-facing surface straight above the gap between the legs, at the
    /// torso axis's depth moved `front` (fraction of height) to the front.
    Crotch {
        /// Offset to the front of the torso axis, fraction of height.
        front: Real,
    },
}

/// How one contour is cut.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Cut {
    /// The part whose axis the contour goes around.
    pub part: Part,
    /// The feature the contour is placed from.
    pub anchor: Feature,
    /// Distance past the feature along the axis, fraction of height.
    pub offset: Real,
    /// Plane normal in the axis frame at the cut.
    pub normal: [Real; 3],
    /// Offset of the plane's point from the axis, in the frame, fraction of height.
    pub shift: [Real; 3],
    /// The cut's distance past each feature of its part, fractions of height (learned cuts;
    /// a merge chooses [`Cut::along`] from them).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub spans: Vec<(Feature, Real)>,
    /// The plane's normal in the axis frame at each feature of its part (learned cuts; a
    /// merge chooses [`Cut::facing`] from them).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub normals: Vec<(Feature, [Real; 3])>,
    /// Where along the axis the cut goes: the mean of these placements' distances (empty:
    /// `offset` past `anchor`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub along: Vec<Along>,
    /// How the plane faces, instead of `normal` in the frame at the cut.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub facing: Option<Facing>,
    /// How the normal turns with the body's build.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trend: Option<Trend>,
    /// A chest's height above the fold under the chest ([`Body::chest_fold`] near where the
    /// cut's point is placed), fraction of height: the cut's point goes there when the body
    /// has the fold.
    ///
    /// [`Body::chest_fold`]: super::body::Body::chest_fold
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fold: Option<Real>,
    /// How `fold` changes with the fold's sharpness ([`Fold::sharpness`]): a learned cut
    /// holds its body's sharpness (slope 0), a merged one the line through its bodies' when
    /// that predicts each from the others better than their mean.
    ///
    /// [`Fold::sharpness`]: super::fold::Fold::sharpness
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fold_trend: Option<FoldTrend>,
}

/// A chest's height above its fold as a line against the fold's sharpness. Under a bust the
/// fold is sharp and the MakeHuman chest ring lies near it or above it; under pectorals it is
/// soft and the ring lies 1-2.5 cm below it: on the 24 full-topology bodies the mean predicts
/// each body's height from the others' with 1.5 cm of root mean square error, this line with
/// 1.2 cm, and the five with a bust within 0.9 cm instead of 1.8-2.9 (at 3-5 cm of girth per
/// centimetre of height there, what decides their tape).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FoldTrend {
    /// The sharpness `fold` holds at (the mean over a merged cut's bodies).
    pub sharpness: Real,
    /// Change of `fold` per unit of sharpness.
    pub slope: Real,
    /// The least and greatest sharpness the line was fitted to: a body's is brought into it.
    pub range: [Real; 2],
}

impl FoldTrend {
    /// The height above the fold (fraction of height) for a fold of `sharpness`, from `fold`
    /// at [`FoldTrend::sharpness`].
    pub fn past(&self, fold: Real, sharpness: Real) -> Real {
        // Not `clamp`: a range read from a file must not be able to panic.
        fold + self.slope * (sharpness.max(self.range[0]).min(self.range[1]) - self.sharpness)
    }
}

/// One way of placing a cut along its part's axis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Along {
    /// The cut's `offset` past its `anchor`.
    Offset,
    /// A fraction of the way between two features.
    Between(Between),
}

/// A distance along an axis as a fraction of the way from one feature to another.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Between {
    /// The feature at fraction 0.
    pub from: Feature,
    /// The feature at fraction 1.
    pub to: Feature,
    /// The fraction (may lie outside [0, 1]).
    pub at: Real,
}

/// A plane normal given in the axis frame at a feature.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Facing {
    /// The feature whose frame it is.
    pub at: Feature,
    /// The unit normal in that frame.
    pub normal: [Real; 3],
}

/// A measurement of a body's build that does not depend on its scale, orientation or
/// position. Bodies' contours lean with their build (see [`Cut::trend`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Measure {
    /// Where a part's feature lies, fraction of height: along a limb's axis from its
    /// extremity, or above the lowest point for the torso's.
    Place {
        /// The part.
        part: Part,
        /// The feature.
        feature: Feature,
    },
    /// The torso's depth (front to back) `tenth` tenths of the way from the crotch to the
    /// neck, fraction of height.
    TorsoDepth {
        /// Tenths of the way, 0-9.
        tenth: u8,
    },
    /// The torso's depth over its width there.
    TorsoShape {
        /// Tenths of the way, 0-9.
        tenth: u8,
    },
    /// The body's height, in model units: the one measurement that is not a proportion.
    /// On the MakeHuman set the low upper-arm contours lean with it (MakeHuman's height
    /// changes the shape, not only the size); a trend keeps it within the range of the
    /// bodies it was learned on, so bodies in other units lean at most like the tallest or
    /// shortest of them.
    Stature,
}

/// One measurement of a body.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Proportion {
    /// What was measured.
    pub of: Measure,
    /// Its value.
    pub value: Real,
}

/// A normal's change with one of the body's measurements: the normal used is the cut's (or
/// its facing's) plus `slope` times the body's measurement less `mean`, made unit again.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Trend {
    /// The measurement.
    pub by: Measure,
    /// Its mean over the bodies the trend was learned on.
    pub mean: Real,
    /// Its least and greatest value on them: a body's measurement is brought into it, so
    /// that the line is not followed past the bodies it was fitted to.
    pub range: [Real; 2],
    /// Change of the normal per unit of the measurement, in the normal's frame.
    pub slope: [Real; 3],
}

/// A landmark convention.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Convention {
    /// Where it was learned.
    pub source: String,
    /// Landmark probes by name.
    pub landmarks: BTreeMap<String, Probe>,
    /// Contour cuts by name.
    pub contours: BTreeMap<String, Cut>,
    /// The measurements of the body it was learned on (learned conventions; a merge learns
    /// [`Cut::trend`] from them).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub build: Vec<Proportion>,
}

/// The side of a name (`l_...` left, `r_...` right).
fn side(name: &str) -> Option<usize> {
    if name.starts_with("l_") {
        Some(0)
    } else if name.starts_with("r_") {
        Some(1)
    } else {
        None
    }
}

/// Landmarks that are extreme points of the surface in some direction: the ends of the limbs
/// (on the MakeHuman set the bony points along the limbs are found better by rays, and the
/// head top by a ray from the head's centre: [`Probe::Head`]).
pub fn is_extreme(name: &str) -> bool {
    name.ends_with("hand_tip") || name.ends_with("_toe") || name.ends_with("_heel")
}

/// The part a standard landmark or contour name belongs to.
pub fn part_of(name: &str) -> Option<Part> {
    let arm = [Part::LeftArm, Part::RightArm];
    let leg = [Part::LeftLeg, Part::RightLeg];
    let base = name.get(2..).unwrap_or("");
    match (side(name), base) {
        (Some(s), "shoulder" | "elbow" | "wrist" | "hand_tip" | "upper_arm" | "forearm") => {
            Some(arm[s])
        }
        (Some(s), "hip" | "knee" | "ankle" | "heel" | "toe" | "thigh" | "mid_thigh" | "calf") => {
            Some(leg[s])
        }
        _ => match name {
            "head_top" | "nape" | "throat" | "crotch" | "neck" | "chest" | "waist" | "hips" => {
                Some(Part::Torso)
            }
            _ => None,
        },
    }
}

/// The feature a standard landmark or contour is placed from: the one whose distance to it
/// varies least between bodies (measured on the MakeHuman set: the toe tip for the foot and
/// shin, the narrowest knee section for the knee, the crotch's height for the thigh, the wrist
/// for the forearm and elbow, the shoulder's growth for the upper arm, the crotch for the
/// trunk, the head top for the neck).
pub fn anchor_of(name: &str) -> Option<Feature> {
    let base = if side(name).is_some() {
        name.get(2..).unwrap_or("")
    } else {
        name
    };
    Some(match base {
        "hand_tip" | "toe" | "heel" | "ankle" | "calf" => Feature::Tip,
        "wrist" | "elbow" | "forearm" => Feature::Wrist,
        "shoulder" | "upper_arm" => Feature::Shoulder,
        "knee" => Feature::Knee,
        "hip" | "thigh" | "mid_thigh" => Feature::CrotchLevel,
        "crotch" | "hips" | "waist" | "chest" => Feature::Crotch,
        "head_top" => Feature::Top,
        "nape" | "throat" | "neck" => Feature::NeckBase,
        _ => return None,
    })
}

/// Features a standard landmark's ray origin is placed from besides its [`anchor_of`], the
/// mean of the placements taken: the ankle's from the toe tip (the steadiest on the MakeHuman
/// set) and from the leg's narrowest section above the heel. Feet are not in proportion to
/// the height (children's and short bodies' are longer for it: the toe tip's offset put their
/// ankle 2-3 cm ahead of the bone), while the narrowest section slips on a smooth ankle with
/// no waist above the heel (the built-in samples: 4 cm); each halves the other's error.
pub fn also_of(name: &str) -> &'static [Feature] {
    let base = if side(name).is_some() {
        name.get(2..).unwrap_or("")
    } else {
        name
    };
    match base {
        "ankle" => &[Feature::Ankle],
        _ => &[],
    }
}

/// Parts in [`Part`] order.
pub const PARTS: [Part; 5] = [
    Part::Torso,
    Part::LeftArm,
    Part::RightArm,
    Part::LeftLeg,
    Part::RightLeg,
];

#[cfg(test)]
mod tests;
