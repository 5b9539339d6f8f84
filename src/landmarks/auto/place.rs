//! Applying a convention to an analyzed body: probes to surface points, cuts to contour rings,
//! each with a confidence in [0, 1].

use super::body::{Body, Feature, Frame, Part};
use super::convention::{Along, Cut, Probe};
use super::section::around;
use crate::geom::{Real, Vec3};
use crate::landmarks::Plane;

/// How far (log ratio) a ray's hit distance may differ from the learned one before the
/// confidence halves: bodies differ in girth by up to about 1.6x.
const RADIUS_TOLERANCE: Real = 0.45;

/// How far (fraction of the height) the crotch landmark may lie above or below the torso's
/// crotch: the crotch's saddle rises about 2% of the height from its lowest point to the
/// buttocks' crease; a hit farther off is some other surface (the chin above a ray that
/// missed the crotch).
const CROTCH_REACH: Real = 0.04;

/// Rays tried either side of the landmark's depth after the first, nearest first...
const CROTCH_STEPS: u8 = 4;

/// ... this far apart (fraction of the height): 1.5 cm on an adult, so the farthest, 6 cm
/// off, still lies within the crotch's saddle from front to back.
const CROTCH_STEP: Real = 0.01;

impl Body {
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

    /// The frame contours of `part` are learned and cut in at distance `s` along its axis: the
    /// axis's own for a limb; for the torso, at the axis point but along the trunk's straight
    /// axis from the crotch to the neck's base. Torso contours are level across the trunk
    /// (a tape measure's chest and waist), while the centres of horizontal sections wander
    /// near the armpits, the bust and the belly: on the MakeHuman reference the axis at the
    /// chest leans 24 degrees from the trunk, and a plane fixed in that frame leaned on bodies
    /// whose centres wander otherwise.
    pub fn cut_frame(&self, part: Part, s: Real) -> Frame {
        let h = self.surface.height();
        let f = self.axis(part).frame_at_s(s, 0.05 * h);
        if part != Part::Torso {
            return f;
        }
        Frame::along(f.origin, self.trunk_axis())
    }

    /// The frame a ray probe of `part` placed from `anchor` is cast in, given the axis frame
    /// `f` at its origin: `f` itself, but for the shoulder's rays the trunk's orientation
    /// ([`Body::trunk_axis`] and the front) at `f`'s origin. The top of the shoulder belongs
    /// to the trunk's shoulder girdle, not to the arm: an arm lowered or raised by 30-40
    /// degrees turns its own frame with it, and a ray fixed there met the side of the
    /// deltoid or the base of the neck (30-40 mm off).
    pub fn ray_frame(&self, part: Part, anchor: Feature, f: Frame) -> Frame {
        match (part, anchor) {
            (Part::LeftArm | Part::RightArm, Feature::Shoulder) => {
                Frame::along(f.origin, self.trunk_axis())
            }
            _ => f,
        }
    }

    /// The axis frame a ray's origin is at: `offset` past `anchor`, or the mean of that and
    /// the placements `also` (each past its feature) that the part has.
    pub fn ray_origin(
        &self,
        part: Part,
        anchor: Feature,
        offset: Real,
        also: &[(Feature, Real)],
    ) -> Frame {
        let a = self.axis(part);
        let h = self.surface.height();
        let mut at = vec![a.feature(anchor).unwrap_or(a.s[0]) + offset * h];
        at.extend(
            also.iter()
                .filter_map(|&(g, o)| Some(a.feature(g)? + o * h)),
        );
        a.frame_at_s(at.iter().sum::<Real>() / at.len() as Real, 0.05 * h)
    }

    /// [`Body::cut_frame`] at `part`'s feature `at` (its first axis point when it lacks it).
    pub fn cut_frame_at(&self, part: Part, at: Feature) -> Frame {
        let a = self.axis(part);
        self.cut_frame(part, a.feature(at).unwrap_or(a.s[0]))
    }

    /// The trunk's direction: from the torso axis at the crotch to it at the neck's base.
    pub fn trunk_axis(&self) -> Vec3 {
        let a = self.axis(Part::Torso);
        let h = self.surface.height();
        let at = |f: Feature| {
            a.frame_at_s(a.feature(f).unwrap_or(a.s[0]), 0.05 * h)
                .origin
        };
        at(Feature::NeckBase) - at(Feature::Crotch)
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

    /// The surface point of `probe` (detector frame) and its confidence.
    pub fn place(&self, probe: &Probe) -> (Vec3, Real) {
        let s = &self.surface;
        let h = s.height();
        match *probe {
            Probe::Crotch { front } => self.place_crotch(self.torso.crotch_depth + front * h),
            Probe::Extreme { part, dir, window } => {
                let f = self.probe_frame(part);
                let d = f.world(&dir);
                let field = self.extremity(part);
                let region = self.window(part, window);
                let best = region
                    .iter()
                    .copied()
                    .max_by(|&a, &b| s.positions[a].dot(&d).total_cmp(&s.positions[b].dot(&d)));
                match best {
                    // At the edge of the window the true extreme may lie beyond it.
                    Some(v) => {
                        let x = field.dist[v] / h;
                        let inner = if window[0] > 0.0 { x - window[0] } else { 1.0 };
                        let margin = (window[1] - x).min(inner) / 0.02;
                        (
                            s.positions[v],
                            margin.clamp(0.3, 1.0) * self.part_confidence(part),
                        )
                    }
                    None => (s.positions[field.source as usize], 0.1),
                }
            }
            Probe::Head { dir, radius } => {
                let f = self.probe_frame(Part::Torso);
                let o = self.torso.head_center;
                let d = f.world(&dir).try_normalize(1e-12).unwrap_or(f.t);
                let expect = (radius * h).max(1e-3 * h);
                match s.bvh.ray_within(&o, &d, 4.0 * expect) {
                    Some(hit) => (
                        o + d * hit.t,
                        hit_confidence(hit.t, expect) * self.part_confidence(Part::Torso),
                    ),
                    None => (s.bvh.closest(&(o + d * expect)).point, 0.2),
                }
            }
            Probe::Ray {
                part,
                anchor,
                offset,
                dir,
                radius,
                ref also,
            } => {
                let f = self.ray_frame(part, anchor, self.ray_origin(part, anchor, offset, also));
                let d = f.world(&dir).try_normalize(1e-12).unwrap_or(f.v);
                let expect = (radius * h).max(1e-3 * h);
                match s.bvh.ray_within(&f.origin, &d, 4.0 * expect) {
                    Some(hit) => (
                        f.origin + d * hit.t,
                        hit_confidence(hit.t, expect) * self.part_confidence(part),
                    ),
                    None => {
                        let hit = s.bvh.closest(&(f.origin + d * expect));
                        (hit.point, 0.2 * self.feature_confidence(part, anchor))
                    }
                }
            }
        }
    }

    /// The crotch landmark at depth `z` and its confidence: the first downward-facing surface
    /// above the gap between the legs there, when it lies near the torso's crotch height. A
    /// ray that slips through the crease between touching thighs would go on up to the chin:
    /// rays at the nearest depths either side are tried then, and the torso's crotch last.
    pub fn place_crotch(&self, z: Real) -> (Vec3, Real) {
        let h = self.surface.height();
        let t = &self.torso;
        let near = |p: &Vec3| (p.y - t.crotch.y).abs() <= CROTCH_REACH * h;
        for k in 0..=2 * CROTCH_STEPS {
            let side = if k % 2 == 0 { 1.0 } else { -1.0 };
            let dz = side * Real::from(k.div_ceil(2)) * CROTCH_STEP * h;
            let Some((p, skipped)) = self.crotch_at(z + dz) else {
                continue;
            };
            if !near(&p) {
                continue;
            }
            // Passing other surfaces first means the thighs touch below the crotch; a ray
            // moved off the asked depth is less sure of it.
            let c = if skipped == 0 && k == 0 { 1.0 } else { 0.45 };
            return (p, c * t.crotch_confidence);
        }
        (t.crotch, 0.3 * t.crotch_confidence)
    }

    /// The first downward-facing surface above the gap between the legs at depth `z`, and
    /// how many other surfaces the ray passed first.
    pub fn crotch_at(&self, z: Real) -> Option<(Vec3, usize)> {
        let g = self.torso.gap;
        super::torso::first_down_facing(
            &self.surface,
            Vec3::new(g.x, g.y, z),
            Vec3::y(),
            self.surface.height(),
        )
    }

    /// The distance along its part's axis where `cut` goes: the mean of its placements'
    /// (those whose features the part has), or its offset past its anchor.
    pub fn cut_at(&self, cut: &Cut) -> Real {
        let a = self.axis(cut.part);
        let h = self.surface.height();
        let past_anchor = a.feature(cut.anchor).unwrap_or(a.s[0]) + cut.offset * h;
        let at: Vec<Real> = cut
            .along
            .iter()
            .filter_map(|p| match p {
                Along::Offset => Some(past_anchor),
                Along::Between(b) => {
                    let (from, to) = (a.feature(b.from)?, a.feature(b.to)?);
                    Some(from + b.at * (to - from))
                }
            })
            .collect();
        if at.is_empty() {
            past_anchor
        } else {
            at.iter().sum::<Real>() / at.len() as Real
        }
    }

    /// The ring of `cut` resampled to `n` points (detector frame) and its confidence; `None`
    /// when the plane misses the body.
    pub fn cut(&self, cut: &Cut, n: usize) -> Option<(Vec<Vec3>, Real)> {
        let h = self.surface.height();
        let f = self.cut_frame(cut.part, self.cut_at(cut));
        let mut point = f.origin + f.world(&cut.shift) * h;
        // A chest placed from the fold under it moves there along the trunk (its point's
        // height is the tape's: the torso's axis leans, so its distance along the axis is not).
        if let Some(past) = cut.fold
            && cut.part == Part::Torso
            && f.t.y > 0.5
            && let Some(fold) = self.chest_fold(point.y)
        {
            let past = cut
                .fold_trend
                .map_or(past, |t| t.past(past, fold.sharpness));
            point += f.t * ((fold.height + past * h - point.y) / f.t.y);
        }
        let (frame, local) = match cut.facing {
            Some(g) => (self.cut_frame_at(cut.part, g.at), g.normal),
            None => (f, cut.normal),
        };
        let local = match cut.trend {
            Some(t) => match self.measure(&t.by) {
                Some(x) => {
                    // Not `clamp`: a range read from a file must not be able to panic.
                    let x = x.max(t.range[0]).min(t.range[1]);
                    std::array::from_fn(|k| local[k] + t.slope[k] * (x - t.mean))
                }
                None => local,
            },
            None => local,
        };
        let normal = frame.world(&local).try_normalize(1e-12)?;
        let plane = Plane { point, normal };
        let reach = if cut.part == Part::Torso {
            0.3 * h
        } else {
            0.15 * h
        };
        let pieces = self.slicer.pieces(&self.surface, &plane, &point, reach);
        let k = around(&pieces, &plane.project(&f.origin))?;
        let piece = &pieces[k];
        let c = if piece.closed { 1.0 } else { 0.4 };
        Some((
            piece.resample(n),
            c * self.feature_confidence(cut.part, cut.anchor),
        ))
    }
}

/// How sure a ray's hit at distance `t` is when the surface was expected at `expect`: a
/// Gaussian in the log of their ratio, [`RADIUS_TOLERANCE`] wide, capped at 1.
fn hit_confidence(t: Real, expect: Real) -> Real {
    let r = (t / expect).max(1e-6).ln() / RADIUS_TOLERANCE;
    ((-0.5 * r * r).exp() * std::f64::consts::SQRT_2).min(1.0)
}

#[cfg(test)]
mod tests;
