//! The detected body: limbs and torso with their axes and the features found along them
//! (wrist, ankle, calf, knee, shoulder, crotch level, head top), so that a landmark convention
//! learned on one body applies to another: a landmark is placed at an offset from the feature
//! nearest to it, in fractions of the body's height.

use super::extremities::{self, Extremities};
use super::limbs::{self, Limb};
use super::profile::{self, Profile};
use super::section::Slicer;
use super::surface::Surface;
use super::torso::{self, Torso};
use crate::error::Result;
use crate::geom::{Real, Vec3};
use crate::mesh::Mesh;

/// A part of the body.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "snake_case")]
pub enum Part {
    /// Crotch to head top.
    Torso,
    /// Left arm (+X side).
    LeftArm,
    /// Right arm.
    RightArm,
    /// Left leg.
    LeftLeg,
    /// Right leg.
    RightLeg,
}

/// A point on a part's axis with a frame: `t` along the axis towards the body's centre (up
/// for the torso), `v` the body's front made perpendicular to `t`, `w = t x v`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// The axis point.
    pub origin: Vec3,
    /// Along the axis.
    pub t: Vec3,
    /// Front, across the axis.
    pub v: Vec3,
    /// Third axis.
    pub w: Vec3,
}

impl Frame {
    /// The frame at `origin` with `t` along `t` (any length), `v` the body's front made
    /// perpendicular to it.
    pub fn along(origin: Vec3, t: Vec3) -> Frame {
        let t = t.try_normalize(1e-12).unwrap_or(Vec3::y());
        let f = Vec3::z();
        let v = (f - t * f.dot(&t))
            .try_normalize(1e-6)
            .unwrap_or_else(|| Vec3::y().cross(&t).normalize());
        let w = t.cross(&v);
        Frame { origin, t, v, w }
    }

    /// Local coordinates (along t, v, w) of a direction.
    pub fn local(&self, d: &Vec3) -> [Real; 3] {
        [d.dot(&self.t), d.dot(&self.v), d.dot(&self.w)]
    }

    /// The direction with local coordinates `l`.
    pub fn world(&self, l: &[Real; 3]) -> Vec3 {
        self.t * l[0] + self.v * l[1] + self.w * l[2]
    }
}

/// A feature along a part's axis that landmarks are placed from.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "snake_case")]
pub enum Feature {
    /// The extremity (hand tip, toe tip; distance 0).
    Tip,
    /// An arm's narrowest section past the palm.
    Wrist,
    /// Where an arm's girth first grows past 1.4 times its forearm's: the shoulder's start.
    Shoulder,
    /// A leg's narrowest section past the heel.
    Ankle,
    /// A leg's widest section above the ankle.
    Calf,
    /// A leg's narrowest section above the calf.
    Knee,
    /// Where a leg's axis comes within 2% of the height of the crotch's height.
    CrotchLevel,
    /// The torso's crotch height.
    Crotch,
    /// The torso's mean armpit height.
    Armpit,
    /// The torso's narrowest neck section.
    Neck,
    /// Below the neck, where the torso's girth first reaches 1.25 times the neck's.
    NeckBase,
    /// Above the neck, where the girth first reaches 1.25 times the neck's (the jaw).
    Jaw,
    /// The head top height.
    Top,
}

/// An axis: points in order with their distance, and the features found along it.
#[derive(Debug, Clone)]
pub struct Axis {
    /// Axis points in order of increasing distance (extremity first; crotch first).
    pub points: Vec<Vec3>,
    /// Distance along the axis (height for the torso) of each point.
    pub s: Vec<Real>,
    /// Features and their distances.
    pub features: Vec<(Feature, Real)>,
}

impl Axis {
    /// The distance of `f`, if the part has it.
    pub fn feature(&self, f: Feature) -> Option<Real> {
        self.features.iter().find(|x| x.0 == f).map(|x| x.1)
    }

    /// The feature nearest to distance `s`.
    pub fn nearest_feature(&self, s: Real) -> (Feature, Real) {
        self.features
            .iter()
            .copied()
            .min_by(|a, b| (a.1 - s).abs().total_cmp(&(b.1 - s).abs()))
            .unwrap_or((Feature::Tip, 0.0))
    }

    /// The range of distances the features span.
    pub fn span(&self) -> (Real, Real) {
        let lo = self
            .features
            .iter()
            .map(|f| f.1)
            .fold(Real::INFINITY, Real::min);
        let hi = self
            .features
            .iter()
            .map(|f| f.1)
            .fold(Real::NEG_INFINITY, Real::max);
        (lo.min(self.s[0]), hi.max(self.s[self.s.len() - 1]))
    }

    /// The frame at distance `s` (linear along the points, extrapolated past the ends with
    /// the direction of the last `tail` of the axis).
    pub fn frame_at_s(&self, s: Real, tail: Real) -> Frame {
        let (p, q) = (&self.points, &self.s);
        let n = p.len();
        let dir_over = |a: usize, b: usize| p[b] - p[a];
        if s <= q[0] {
            let j = q.iter().position(|&x| x >= q[0] + tail).unwrap_or(n - 1);
            let d = dir_over(0, j).try_normalize(1e-12).unwrap_or(Vec3::y());
            let k = (q[j] - q[0]).max(1e-12);
            return Frame::along(p[0] + dir_over(0, j) * ((s - q[0]) / k), d);
        }
        if s >= q[n - 1] {
            let j = q.iter().rposition(|&x| x <= q[n - 1] - tail).unwrap_or(0);
            let d = dir_over(j, n - 1);
            let k = (q[n - 1] - q[j]).max(1e-12);
            return Frame::along(p[n - 1] + d * ((s - q[n - 1]) / k), d);
        }
        let i = q.partition_point(|&x| x <= s).saturating_sub(1).min(n - 2);
        let f = (s - q[i]) / (q[i + 1] - q[i]).max(1e-12);
        let origin = p[i] + (p[i + 1] - p[i]) * f;
        // Direction over a window of `tail` around s, so one noisy section does not tilt it.
        let a = q.partition_point(|&x| x < s - tail / 2.0).min(n - 1);
        let b = q
            .partition_point(|&x| x <= s + tail / 2.0)
            .saturating_sub(1);
        let (a, b) = if b > a { (a, b) } else { (i, i + 1) };
        Frame::along(origin, dir_over(a, b))
    }
}

/// The analyzed body.
#[derive(Debug, Clone)]
pub struct Body {
    /// The surface in the detector's frame (front +Z, left +X).
    pub surface: Surface,
    /// The extremities.
    pub extremities: Extremities,
    /// Arms, left then right.
    pub arms: [Limb; 2],
    /// Legs, left then right.
    pub legs: [Limb; 2],
    /// The torso.
    pub torso: Torso,
    /// Axes of the parts, in [`Part`] order.
    pub axes: [Axis; 5],
    /// How well each part was found, in [`Part`] order, in [0, 1].
    pub quality: [Real; 5],
    /// How well each part's profile features were found (1 when found and the left and right
    /// limbs agree), in [`Part`] order; features not listed count 1.
    pub feature_quality: [Vec<(Feature, Real)>; 5],
    /// All triangles binned by height, for contour cuts.
    pub slicer: Slicer,
}

/// Features of a left and right limb: read from the mean of their profiles, then on each
/// side near there. Returns each side's features and a confidence per side: 1 when every
/// feature was found and both sides agree, less the more they differ (limbs have equal
/// lengths) or when one is missing.
fn paired(
    limbs: &[Limb; 2],
    step: Real,
    h: Real,
    features: impl Fn(&Profile, Option<&[Real]>) -> Vec<Option<Real>>,
) -> ([Vec<Option<Real>>; 2], [Vec<Real>; 2]) {
    let sides = [Profile::of(&limbs[0]), Profile::of(&limbs[1])];
    let mean = Profile::mean(&sides[0], &sides[1], step);
    let common = features(&mean, None);
    let near: Option<Vec<Real>> = common.iter().copied().collect();
    let found = [0, 1].map(|i| {
        let own = features(&sides[i], near.as_deref());
        // Where the sides' common feature cannot be matched, the side's own one stands.
        let free = features(&sides[i], None);
        own.iter()
            .zip(&free)
            .map(|(a, b)| a.or(*b))
            .collect::<Vec<_>>()
    });
    let n = common.len();
    let mut quality = [vec![1.0; n], vec![1.0; n]];
    for k in 0..n {
        match (found[0][k], found[1][k]) {
            (Some(a), Some(b)) => {
                let r = (a - b) / (SIDE_AGREEMENT * h);
                let q = (-0.5 * r * r).exp().max(0.05);
                quality[0][k] = q;
                quality[1][k] = q;
            }
            (a, b) => {
                if a.is_none() {
                    quality[0][k] = 0.3;
                }
                if b.is_none() {
                    quality[1][k] = 0.3;
                }
            }
        }
    }
    (found, quality)
}

/// How much (fraction of height) a feature may differ between the left and right limb before
/// the confidence of both sides falls to 0.6.
const SIDE_AGREEMENT: Real = 0.02;

/// Section spacing as a fraction of the body's height.
pub const STEP: Real = 0.01;

/// Most sections, levels or axis points any of the detector's loops makes along one part:
/// far above what [`STEP`] gives (100 per height), so a step that went wrong ends the loop
/// instead of running on.
pub const MAX_STEPS: usize = 10_000;

impl Body {
    /// Analyzes `mesh` (+Y up, any turn about +Y, any scale).
    ///
    /// # Errors
    /// [`crate::Error::Invalid`] when the mesh is not a humanoid in an A- or T-pose the
    /// detector can follow (the message says which part failed).
    pub fn analyze(mesh: &Mesh) -> Result<Body> {
        let s = Surface::new(mesh)?;
        let mut ex = extremities::find(&s)?;
        let s = s.turned(&ex.front)?;
        let h = s.height();
        let step = STEP * h;
        let seed = ex.seed.source;
        let arms = [
            limbs::trace(&s, &ex.hands[0], seed, step),
            limbs::trace(&s, &ex.hands[1], seed, step),
        ];
        let mut legs = [
            limbs::trace(&s, &ex.feet[0], seed, step),
            limbs::trace(&s, &ex.feet[1], seed, step),
        ];
        // The toe tips label the legs; feet crossed (legs closed) are told by the thighs.
        if limbs::crossed(&legs, s.y_range[0] + limbs::THIGH_HEIGHT * h) {
            legs.swap(0, 1);
            ex.feet.swap(0, 1);
        }
        let torso = torso::analyze(&s, [&legs[0], &legs[1]], 0.5 * step)?;
        let (arm_f, arm_q) = paired(&arms, step, h, |p, n| {
            profile::arm_features(p, h, n.map(|n| [n[0], n[1]])).to_vec()
        });
        let (leg_f, leg_q) = paired(&legs, step, h, |p, n| {
            profile::leg_features(p, h, n.map(|n| [n[0], n[1], n[2]])).to_vec()
        });
        // Features not found fall back to typical proportions (and low confidence).
        let arm_axes = [0, 1].map(|i| {
            let w = arm_f[i][0].unwrap_or(0.1 * h);
            let sh = arm_f[i][1].unwrap_or(w + 0.3 * h);
            limbs::arm_axis(&arms[i], &torso.axillae[i], w, sh)
        });
        let leg_axes = [0, 1].map(|i| {
            let a = leg_f[i][0].unwrap_or(0.14 * h);
            let c = leg_f[i][1].unwrap_or(a + 0.15 * h);
            let k = leg_f[i][2].unwrap_or(c + 0.07 * h);
            limbs::leg_axis(&legs[i], torso.crotch.y, h, [a, c, k])
        });
        let [la, ra] = arm_axes;
        let [ll, rl] = leg_axes;
        let axes = [torso::axis(&torso), la, ra, ll, rl];
        let quality = [
            torso.crotch_confidence,
            torso.axilla_confidence[0],
            torso.axilla_confidence[1],
            torso.crotch_confidence,
            torso.crotch_confidence,
        ];
        let arm_feature = |i: usize| {
            vec![
                (Feature::Wrist, arm_q[i][0]),
                (Feature::Shoulder, arm_q[i][1]),
            ]
        };
        let leg_feature = |i: usize| {
            vec![
                (Feature::Ankle, leg_q[i][0]),
                (Feature::Calf, leg_q[i][1]),
                (Feature::Knee, leg_q[i][2]),
            ]
        };
        let feature_quality = [
            Vec::new(),
            arm_feature(0),
            arm_feature(1),
            leg_feature(0),
            leg_feature(1),
        ];
        let slicer = Slicer::new(&s, Vec3::y(), step, None);
        Ok(Body {
            surface: s,
            extremities: ex,
            arms,
            legs,
            torso,
            axes,
            quality,
            feature_quality,
            slicer,
        })
    }

    /// The axis of `part`.
    pub fn axis(&self, part: Part) -> &Axis {
        &self.axes[part as usize]
    }

    /// How well `part` was found, in [0, 1].
    pub fn part_confidence(&self, part: Part) -> Real {
        self.quality[part as usize]
    }

    /// How well `part` and its feature `f` were found, in [0, 1].
    pub fn feature_confidence(&self, part: Part, f: Feature) -> Real {
        let q = self.feature_quality[part as usize]
            .iter()
            .find(|x| x.0 == f)
            .map_or(1.0, |x| x.1);
        q * self.part_confidence(part)
    }

    /// The frame of `part` at `offset` (fraction of height) past `anchor`, or at the anchor
    /// nearest to it when the part lacks that feature.
    pub fn frame(&self, part: Part, anchor: Feature, offset: Real) -> Frame {
        let a = self.axis(part);
        let h = self.surface.height();
        let s0 = a.feature(anchor).unwrap_or(a.s[0]);
        a.frame_at_s(s0 + offset * h, 0.05 * h)
    }
}

#[cfg(test)]
mod tests;
