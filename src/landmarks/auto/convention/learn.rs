//! Learning a convention: each landmark of a model whose landmarks are known becomes a probe
//! placed from the feature nearest to it, each contour a cut.

use super::super::body::{Body, Feature, Frame, Part};
use super::{Convention, Cut, FoldTrend, PARTS, Probe, also_of, anchor_of, is_extreme, part_of};
use crate::geom::{Real, Vec3};
use crate::landmarks::{Landmarks, Plane};
use std::collections::BTreeMap;

/// Half the width of an extreme probe's window of surface distance (fraction of height).
const EXTREME_WINDOW: Real = 0.06;

/// A contour whose points spread across their main direction by less than this fraction of
/// their spread along it lies along a line, and a line fixes no plane: the MakeHuman low
/// topology's chest is five points in a shallow V across the front (0.07-0.23 on its 36
/// bodies, the reference's 0.15), whose least-squares plane is set by millimetres of depth and
/// stood 68 degrees from level on the reference; its hips are two points in front and three
/// behind (0.21-0.28). Every limb ring of either topology spreads 0.34 or more, every dense
/// ring 0.62 or more. (The reason is geometric, the value read off those sidecars.)
const LINE_SPREAD: Real = 0.3;

/// The plane a contour's points fix: their least-squares plane, or for points along a line
/// ([`LINE_SPREAD`]), the plane through that line that is most nearly across `axis` (the
/// part's, which is what a tape goes across). `None` when the points fix neither.
///
/// With `front` (a torso contour's), a plane so turned goes through the centre of the front
/// half of the points instead of their mean: its lean is no longer theirs, and a torso tape's
/// height is read at the front ([`crate::measure::front_half_centre`]). The low MakeHuman
/// chest's middle points, in front, sit at the bottom of its V: its mean is 5 mm above them.
pub(super) fn contour_plane(pts: &[Vec3], axis: &Vec3, front: Option<&Vec3>) -> Option<Plane> {
    let plane = Plane::fit(pts)?;
    let c = plane.point;
    let mut cov = crate::geom::Mat3::zeros();
    for p in pts {
        let d = p - c;
        cov += d * d.transpose();
    }
    let e = cov.symmetric_eigen();
    let mut idx = [0usize, 1, 2];
    idx.sort_by(|&a, &b| e.eigenvalues[b].total_cmp(&e.eigenvalues[a]));
    let spread = |k: usize| e.eigenvalues[idx[k]].max(0.0).sqrt();
    if spread(1) >= LINE_SPREAD * spread(0) {
        return Some(plane);
    }
    let line = e.eigenvectors.column(idx[0]).into_owned();
    // A line along the axis has no plane across it: the fitted one is all there is.
    let Some(normal) = (axis - line * line.dot(axis)).try_normalize(1e-6) else {
        return Some(plane);
    };
    let point = front
        .and_then(|f| crate::measure::front_half_centre(pts, normal, *f))
        .unwrap_or(c);
    Some(Plane { point, normal })
}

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
            } else if name == "head_top" {
                let f = body.probe_frame(Part::Torso);
                let d = p - body.torso.head_center;
                Probe::Head {
                    dir: f.local(&d.try_normalize(1e-12).unwrap_or(f.t)),
                    radius: d.norm() / h,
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
                    let f = body.ray_frame(part, anchor, f);
                    let d = p - f.origin;
                    let dir = f.local(&d.try_normalize(1e-12).unwrap_or(f.v));
                    let axis = body.axis(part);
                    Probe::Ray {
                        part,
                        anchor,
                        offset,
                        dir,
                        radius: d.norm() / h,
                        also: also_of(name)
                            .iter()
                            .filter_map(|&g| Some((g, (sv - axis.feature(g)?) / h)))
                            .collect(),
                    }
                })
            };
            probes.insert(name.clone(), probe);
        }
        let mut cuts = BTreeMap::new();
        for (name, c) in &landmarks.contours {
            let pts: Vec<Vec3> = c.points(positions).iter().map(|p| to_body * p).collect();
            let Some(fit) = Plane::fit(&pts) else {
                continue;
            };
            let part = part_of(name).unwrap_or_else(|| body.nearest_part(&fit.point));
            let (sv, _) = body.nearest_on(part, &fit.point);
            let f = body.cut_frame(part, sv);
            let front = (part == Part::Torso).then_some(&f.v);
            let Some(plane) = contour_plane(&pts, &f.t, front) else {
                continue;
            };
            let (anchor, offset) = body.anchor_for(part, name, sv);
            // Normals have no sign: the one pointing along the axis is kept.
            let along = |n: [Real; 3]| if n[0] < 0.0 { n.map(|x| -x) } else { n };
            let shift = f.local(&(plane.point - f.origin)).map(|x| x / h);
            let features = &body.axis(part).features;
            let fold = (name == "chest" && part == Part::Torso)
                .then(|| body.chest_fold(plane.point.y))
                .flatten();
            cuts.insert(
                name.clone(),
                Cut {
                    part,
                    anchor,
                    offset,
                    normal: along(f.local(&plane.normal)),
                    shift,
                    spans: features.iter().map(|&(g, at)| (g, (sv - at) / h)).collect(),
                    normals: features
                        .iter()
                        .map(|&(g, _)| {
                            let frame = body.cut_frame_at(part, g);
                            (g, along(frame.local(&plane.normal)))
                        })
                        .collect(),
                    along: vec![],
                    facing: None,
                    trend: None,
                    fold: fold.map(|f| (plane.point.y - f.height) / h),
                    fold_trend: fold.map(|f| FoldTrend {
                        sharpness: f.sharpness,
                        slope: 0.0,
                        range: [f.sharpness; 2],
                    }),
                },
            );
        }
        Convention {
            source: source.to_string(),
            landmarks: probes,
            contours: cuts,
            build: body.build(),
        }
    }
}

#[cfg(test)]
mod tests;
