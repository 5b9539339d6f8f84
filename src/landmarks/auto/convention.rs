//! Landmark conventions: where on a body each named landmark and contour goes, relative to the
//! detected parts, learned from any body whose landmarks are known (a reference model) and
//! applied to any other.
//!
//! A landmark is a *probe*: a ray from a part's axis at parameter `u` in a direction fixed in
//! the axis's frame (shoulders, elbows, knees, nape, ...), the surface point farthest in a
//! direction among the vertices near a part's extremity (head top, hand tips, toes, heels), or
//! the detected crotch. A contour is a plane through a point of a part's frame with a normal
//! fixed in that frame; its points are the section ring around the axis.

use super::body::{Body, Feature, Frame, Part};
use crate::geom::{Real, Vec3};
use crate::landmarks::{Landmarks, Plane};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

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
    /// Plane normal in the axis frame.
    pub normal: [Real; 3],
    /// Offset of the plane's point from the axis, in the frame, fraction of height.
    pub shift: [Real; 3],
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

/// Landmarks that are extreme points of the surface in some direction: the ends of the body
/// (on the MakeHuman set the bony points along the limbs are found better by rays).
pub fn is_extreme(name: &str) -> bool {
    name == "head_top"
        || name.ends_with("hand_tip")
        || name.ends_with("_toe")
        || name.ends_with("_heel")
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

/// Parts in [`Part`] order.
pub const PARTS: [Part; 5] = [
    Part::Torso,
    Part::LeftArm,
    Part::RightArm,
    Part::LeftLeg,
    Part::RightLeg,
];

/// Half the width of an extreme probe's window of surface distance (fraction of height).
const EXTREME_WINDOW: Real = 0.06;

/// Two unit vectors completing `n` to an orthonormal frame.
fn orthonormal(n: &Vec3) -> (Vec3, Vec3) {
    let helper = if n.x.abs() < 0.9 {
        Vec3::x()
    } else {
        Vec3::y()
    };
    let a = n.cross(&helper).normalize();
    (a, n.cross(&a))
}

impl Body {
    /// The distances worth searching on `part`: its axis and features, a little past the ends.
    fn search_range(&self, part: Part) -> (Real, Real) {
        let (lo, hi) = self.axis(part).span();
        let h = self.surface.height();
        (lo - 0.05 * h, hi + 0.15 * h)
    }

    /// The distance along `part`'s axis whose frame origin is nearest to `p`, and that frame.
    pub fn nearest_on(&self, part: Part, p: &Vec3) -> (Real, Frame) {
        let axis = self.axis(part);
        let h = self.surface.height();
        let (lo, hi) = self.search_range(part);
        let tail = 0.05 * h;
        let mut best = (Real::INFINITY, lo);
        let n = ((hi - lo) / (0.002 * h)).ceil() as usize;
        for k in 0..=n {
            let s = lo + (hi - lo) * k as Real / n.max(1) as Real;
            let d = (axis.frame_at_s(s, tail).origin - p).norm_squared();
            if d < best.0 {
                best = (d, s);
            }
        }
        (best.1, axis.frame_at_s(best.1, tail))
    }

    /// The anchor for landmark or contour `name` at distance `s` along `part` and the offset
    /// from it (fraction of height): the name's standard anchor when the part has it, else
    /// the nearest feature.
    pub fn anchor_for(&self, part: Part, name: &str, s: Real) -> (Feature, Real) {
        let axis = self.axis(part);
        let h = self.surface.height();
        let standard = anchor_of(name).and_then(|f| axis.feature(f).map(|x| (f, x)));
        let (f, at) = standard.unwrap_or_else(|| axis.nearest_feature(s));
        (f, (s - at) / h)
    }

    /// The part whose axis passes nearest to `p`.
    pub fn nearest_part(&self, p: &Vec3) -> Part {
        PARTS
            .iter()
            .copied()
            .min_by(|&a, &b| {
                let da = (self.nearest_on(a, p).1.origin - p).norm();
                let db = (self.nearest_on(b, p).1.origin - p).norm();
                da.total_cmp(&db)
            })
            .unwrap_or(Part::Torso)
    }

    /// The frame an extremity probe of `part` uses, at the extremity: for a leg the foot's
    /// heading (from the toe tip towards the ankle, horizontal), up, and across; for an arm
    /// the hand's direction (from the tip towards the wrist) and the body's front across it;
    /// for the head its direction (from the neck towards the centre of the head).
    pub fn probe_frame(&self, part: Part) -> Frame {
        let s = &self.surface;
        let tip = s.positions[self.extremity(part).source as usize];
        let along = |a: Feature| self.frame(part, a, 0.0).origin;
        match part {
            Part::LeftLeg | Part::RightLeg => {
                let d = along(Feature::Ankle) - tip;
                let t = Vec3::new(d.x, 0.0, d.z)
                    .try_normalize(1e-9)
                    .unwrap_or(-Vec3::z());
                let v = Vec3::y();
                Frame {
                    origin: tip,
                    t,
                    v,
                    w: t.cross(&v),
                }
            }
            Part::LeftArm | Part::RightArm => Frame::along(tip, along(Feature::Wrist) - tip),
            Part::Torso => {
                let neck = along(Feature::Neck);
                Frame::along(tip, self.torso.head_center - neck)
            }
        }
    }

    /// The field of the extremity that ends `part`.
    pub fn extremity(&self, part: Part) -> &super::geodesic::Field {
        let e = &self.extremities;
        match part {
            Part::Torso => &e.head,
            Part::LeftArm => &e.hands[0],
            Part::RightArm => &e.hands[1],
            Part::LeftLeg => &e.feet[0],
            Part::RightLeg => &e.feet[1],
        }
    }

    /// The feature at `part`'s extremity end.
    pub fn extremity_anchor(&self, part: Part) -> Feature {
        match part {
            Part::Torso => Feature::Top,
            _ => Feature::Tip,
        }
    }

    /// Vertices whose surface distance from `part`'s extremity lies in `window` (fractions of
    /// height).
    pub fn window(&self, part: Part, window: [Real; 2]) -> Vec<usize> {
        let h = self.surface.height();
        let f = self.extremity(part);
        (0..self.surface.positions.len())
            .filter(|&v| f.dist[v] >= window[0] * h && f.dist[v] <= window[1] * h)
            .collect()
    }

    /// An extreme-point probe for the landmark at `p` on `part`: among directions near its
    /// surface normal, the one in which `p` stands out most from the rest of its window.
    /// `None` when `p` is the farthest point in no direction (a hollow, like an armpit).
    pub fn learn_extreme(&self, part: Part, p: &Vec3) -> Option<Probe> {
        let s = &self.surface;
        let h = s.height();
        let f = self.probe_frame(part);
        let v = s.nearest_vertex(p) as usize;
        let d0 = self.extremity(part).dist[v] / h;
        // Near the extremity the window covers the whole hand, foot or head: another finger
        // or toe may stand out farther on another body.
        let window = if d0 < EXTREME_WINDOW {
            [0.0, 2.0 * EXTREME_WINDOW]
        } else {
            [d0 - EXTREME_WINDOW, d0 + EXTREME_WINDOW]
        };
        let region = self.window(part, window);
        let n = self.normal_near(p, 0.01 * h);
        let (a, b) = orthonormal(&n);
        let mut best: Option<(Real, Vec3)> = None;
        for i in 0..=10 {
            let tilt = (i as Real * 5.0).to_radians();
            let turns = if i == 0 { 1 } else { 24 };
            for k in 0..turns {
                let az = k as Real / turns as Real * std::f64::consts::TAU;
                let d = n * tilt.cos() + (a * az.cos() + b * az.sin()) * tilt.sin();
                let mine = p.dot(&d);
                let mut top = Real::NEG_INFINITY;
                let mut other = Real::NEG_INFINITY;
                for &w in &region {
                    let q = &s.positions[w];
                    let x = q.dot(&d);
                    top = top.max(x);
                    if (q - p).norm() > 0.03 * h {
                        other = other.max(x);
                    }
                }
                if mine >= top - 0.002 * h && best.is_none_or(|(m, _)| mine - other > m) {
                    best = Some((mine - other, d));
                }
            }
        }
        let (_, d) = best?;
        Some(Probe::Extreme {
            part,
            dir: f.local(&d),
            window,
        })
    }

    /// Area-weighted mean normal of the triangles within `radius` of `p`.
    pub fn normal_near(&self, p: &Vec3, radius: Real) -> Vec3 {
        let s = &self.surface;
        let mut n = Vec3::zeros();
        for t in &s.triangles {
            let [a, b, c] = t.map(|i| s.positions[i as usize]);
            if ((a + b + c) / 3.0 - p).norm() <= radius {
                n += (b - a).cross(&(c - a));
            }
        }
        n.try_normalize(1e-18).unwrap_or(Vec3::y())
    }
}

impl Convention {
    /// Learns the convention of `landmarks` on the analyzed `body` (the model the landmarks
    /// belong to; vertex anchors index `positions`, the model's own vertices).
    pub fn learn(body: &Body, landmarks: &Landmarks, positions: &[Vec3], source: &str) -> Self {
        Self::learn_with(body, landmarks, positions, source, &is_extreme)
    }

    /// [`Convention::learn`] with the choice of which landmarks are extreme points.
    pub fn learn_with(
        body: &Body,
        landmarks: &Landmarks,
        positions: &[Vec3],
        source: &str,
        extreme: &dyn Fn(&str) -> bool,
    ) -> Self {
        let s = &body.surface;
        let h = s.height();
        let to_body = s.rotation.transpose();
        let mut probes = BTreeMap::new();
        for (name, a) in &landmarks.landmarks {
            let Some(pw) = a.point(positions) else {
                continue;
            };
            let p = to_body * pw;
            let probe = if name == "crotch" {
                let axis_z = body.torso.crotch_depth;
                Probe::Crotch {
                    front: (p.z - axis_z) / h,
                }
            } else {
                let part = part_of(name).unwrap_or_else(|| body.nearest_part(&p));
                let extreme = if extreme(name) {
                    body.learn_extreme(part, &p)
                } else {
                    None
                };
                extreme.unwrap_or_else(|| {
                    let (sv, f) = body.nearest_on(part, &p);
                    let (anchor, offset) = body.anchor_for(part, name, sv);
                    let d = p - f.origin;
                    let dir = f.local(&d.try_normalize(1e-12).unwrap_or(f.v));
                    Probe::Ray {
                        part,
                        anchor,
                        offset,
                        dir,
                        radius: d.norm() / h,
                    }
                })
            };
            probes.insert(name.clone(), probe);
        }
        let mut cuts = BTreeMap::new();
        for (name, c) in &landmarks.contours {
            let pts: Vec<Vec3> = c.points(positions).iter().map(|p| to_body * p).collect();
            let Some(plane) = Plane::fit(&pts) else {
                continue;
            };
            let part = part_of(name).unwrap_or_else(|| body.nearest_part(&plane.point));
            let (sv, f) = body.nearest_on(part, &plane.point);
            let mut n = f.local(&plane.normal);
            if n[0] < 0.0 {
                n = n.map(|x| -x);
            }
            let shift = f.local(&(plane.point - f.origin)).map(|x| x / h);
            let (anchor, offset) = body.anchor_for(part, name, sv);
            cuts.insert(
                name.clone(),
                Cut {
                    part,
                    anchor,
                    offset,
                    normal: n,
                    shift,
                },
            );
        }
        Convention {
            source: source.to_string(),
            landmarks: probes,
            contours: cuts,
        }
    }
}
