//! A limb's girth profile (girth against distance from the extremity) and the joints read
//! from it: wrist and shoulder on an arm, ankle, calf and knee on a leg.
//!
//! A body's limbs have the same lengths on both sides even when they are posed differently,
//! so features are first read from the mean of the left and right profiles and then looked
//! for on each side near there: one side's stray bump cannot move its knee by a hand's width.

use super::limbs::Limb;
use crate::geom::Real;

/// Girth against distance along a limb's axis.
#[derive(Debug, Clone, Default)]
pub struct Profile {
    /// Distances, increasing.
    pub s: Vec<Real>,
    /// Girths.
    pub g: Vec<Real>,
}

/// How far (fraction of height) a side's feature may lie from the two sides' common one.
pub const SIDE_WINDOW: Real = 0.03;

// Where each joint is looked for, in fractions of the body's height from the extremity or the
// joint before it. The windows are wide around the segment lengths of an adult (hand 0.108 of
// the stature, forearm 0.146, foot 0.152, shank 0.246: Drillis and Contini's proportions), so
// children's and long-limbed builds fall inside them too.

/// The palm (the hand's widest section, thumb and fingers joined) from the hand tip: beyond
/// the fingers, within the hand.
const PALM: [Real; 2] = [0.02, 0.09];
/// The wrist within this of the palm: more than the rest of a hand's length.
const WRIST_REACH: Real = 0.08;
/// The forearm's widest section (its muscles below the elbow) past the wrist.
const FOREARM: [Real; 2] = [0.1, 0.2];
/// Where the shoulder's growth is looked for past the wrist: beyond the forearm's muscles, up
/// to the armpit on a long arm.
const SHOULDER: [Real; 2] = [0.15, 0.5];
/// The shoulder starts where the girth first reaches this times the forearm's widest: the
/// deltoid and the armpit's fold join the arm there.
const SHOULDER_GROWTH: Real = 1.4;
/// The heel (the foot's widest section, heel to instep) from the toe tip: past the toes,
/// within the foot.
const HEEL: [Real; 2] = [0.03, 0.16];
/// The ankle within this of the heel.
const ANKLE_REACH: Real = 0.1;
/// The calf past the ankle: beyond the Achilles tendon, below the knee.
const CALF: [Real; 2] = [0.05, 0.3];
/// The calf is a bulge no section within this either side exceeds (a muscle's length, not a
/// mesh's ripple).
const CALF_RADIUS: Real = 0.03;
/// Without a bulge (a thin or straight shank), the widest section this far past the ankle.
const CALF_FALLBACK: Real = 0.22;
/// The knee within this of the calf: the upper half of the shank.
const KNEE_REACH: Real = 0.12;

impl Profile {
    /// The profile of a traced limb.
    pub fn of(limb: &Limb) -> Profile {
        Profile {
            s: limb.cuts.iter().map(|c| c.s).collect(),
            g: limb.cuts.iter().map(|c| c.girth).collect(),
        }
    }

    /// The mean of two profiles sampled at the same spacing (where both have a section).
    pub fn mean(a: &Profile, b: &Profile, step: Real) -> Profile {
        let mut out = Profile::default();
        let mut j = 0;
        for (i, &s) in a.s.iter().enumerate() {
            while j < b.s.len() && b.s[j] < s - 0.5 * step {
                j += 1;
            }
            if j < b.s.len() && (b.s[j] - s).abs() <= 0.5 * step {
                out.s.push(s);
                out.g.push(0.5 * (a.g[i] + b.g[j]));
            }
        }
        out
    }

    fn range(&self, lo: Real, hi: Real) -> impl Iterator<Item = usize> + '_ {
        (0..self.s.len()).filter(move |&i| self.s[i] >= lo && self.s[i] <= hi)
    }

    /// The distance of the extreme at sample `i`, refined by a parabola through its
    /// neighbours (samples are a step apart; joints are wanted closer than that).
    fn refined(&self, i: usize) -> Real {
        let (s, g) = (&self.s, &self.g);
        if i == 0 || i + 1 >= s.len() {
            return s[i];
        }
        let den = g[i - 1] - 2.0 * g[i] + g[i + 1];
        if den.abs() < 1e-15 {
            return s[i];
        }
        let off = (0.5 * (g[i - 1] - g[i + 1]) / den).clamp(-1.0, 1.0);
        if off >= 0.0 {
            s[i] + off * (s[i + 1] - s[i])
        } else {
            s[i] + off * (s[i] - s[i - 1])
        }
    }

    /// The least (`widest = false`) or greatest girth in `[lo, hi]`, refined.
    pub fn extreme(&self, lo: Real, hi: Real, widest: bool) -> Option<Real> {
        let i = self.range(lo, hi).max_by(|&a, &b| {
            let o = self.g[a].total_cmp(&self.g[b]);
            if widest { o } else { o.reverse() }
        })?;
        Some(self.refined(i))
    }

    /// The first local maximum in `[lo, hi]` that no sample within `radius` either side
    /// exceeds (the calf, before the thigh grows wider still), refined.
    pub fn first_bulge(&self, lo: Real, hi: Real, radius: Real) -> Option<Real> {
        let (s, g) = (&self.s, &self.g);
        let last = *s.last()?;
        self.range(lo, hi)
            .find(|&i| {
                s[i] + radius < last
                    && self
                        .range(s[i] - radius, s[i] + radius)
                        .all(|k| g[k] <= g[i])
            })
            .map(|i| self.refined(i))
    }

    /// The greatest girth in `[lo, hi]` (0 when empty).
    pub fn max_in(&self, lo: Real, hi: Real) -> Real {
        self.range(lo, hi).map(|i| self.g[i]).fold(0.0, Real::max)
    }

    /// Where the girth first reaches `girth` in `[lo, hi]` (interpolated).
    pub fn crossing(&self, girth: Real, lo: Real, hi: Real) -> Option<Real> {
        let (s, g) = (&self.s, &self.g);
        (1..s.len()).find_map(|i| {
            (s[i] >= lo && s[i - 1] <= hi && g[i - 1] < girth && g[i] >= girth)
                .then(|| s[i - 1] + (s[i] - s[i - 1]) * (girth - g[i - 1]) / (g[i] - g[i - 1]))
        })
    }
}

/// A window `[lo, hi]`, narrowed to `SIDE_WINDOW * h` around `near` when given.
fn window(lo: Real, hi: Real, near: Option<Real>, h: Real) -> (Real, Real) {
    match near {
        Some(n) => (lo.max(n - SIDE_WINDOW * h), hi.min(n + SIDE_WINDOW * h)),
        None => (lo, hi),
    }
}

/// An arm's wrist (the narrowest section past the palm) and shoulder (where the girth first
/// reaches 1.4 times the forearm's widest), each near `near` when given. `None` where a
/// feature is not found.
pub fn arm_features(p: &Profile, h: Real, near: Option<[Real; 2]>) -> [Option<Real>; 2] {
    let palm = p.extreme(PALM[0] * h, PALM[1] * h, true);
    let wrist = palm.and_then(|palm| {
        let (lo, hi) = window(palm, palm + WRIST_REACH * h, near.map(|n| n[0]), h);
        p.extreme(lo, hi, false)
    });
    let shoulder = wrist.and_then(|w| {
        let forearm = p.max_in(w + FOREARM[0] * h, w + FOREARM[1] * h);
        let (lo, hi) = window(
            w + SHOULDER[0] * h,
            w + SHOULDER[1] * h,
            near.map(|n| n[1]),
            h,
        );
        p.crossing(SHOULDER_GROWTH * forearm, lo, hi)
    });
    [wrist, shoulder]
}

/// A leg's ankle (the narrowest section past the heel), calf (the first bulge above it) and
/// knee (the narrowest section above the calf), each near `near` when given.
pub fn leg_features(p: &Profile, h: Real, near: Option<[Real; 3]>) -> [Option<Real>; 3] {
    let heel = p.extreme(HEEL[0] * h, HEEL[1] * h, true);
    let ankle = heel.and_then(|heel| {
        let (lo, hi) = window(heel, heel + ANKLE_REACH * h, near.map(|n| n[0]), h);
        p.extreme(lo, hi, false)
    });
    let calf = ankle.and_then(|a| {
        let (lo, hi) = window(a + CALF[0] * h, a + CALF[1] * h, near.map(|n| n[1]), h);
        p.first_bulge(lo, hi, CALF_RADIUS * h)
            .or_else(|| p.extreme(lo, hi.min(a + CALF_FALLBACK * h), true))
    });
    let knee = calf.and_then(|c| {
        let (lo, hi) = window(c, c + KNEE_REACH * h, near.map(|n| n[2]), h);
        p.extreme(lo, hi, false)
    });
    [ankle, calf, knee]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A profile sampled every `step` from 0 to `len` of girth `g(s)`.
    fn sampled(len: Real, step: Real, g: impl Fn(Real) -> Real) -> Profile {
        let n = (len / step).round() as usize;
        let s: Vec<Real> = (0..=n).map(|i| i as Real * step).collect();
        Profile {
            g: s.iter().map(|&x| g(x)).collect(),
            s,
        }
    }

    /// A bump of height `a` and half-width `w` centred at `c`.
    fn bump(s: Real, c: Real, w: Real, a: Real) -> Real {
        let x = (s - c) / w;
        a * (-x * x).exp()
    }

    #[test]
    fn an_extreme_between_samples_is_refined_by_its_parabola() {
        let p = sampled(1.0, 0.1, |s| (s - 0.43) * (s - 0.43));
        let at = p.extreme(0.0, 1.0, false).unwrap();
        assert!((at - 0.43).abs() < 1e-9, "{at}");
        let widest = sampled(1.0, 0.1, |s| 1.0 - (s - 0.57) * (s - 0.57));
        assert!((widest.extreme(0.0, 1.0, true).unwrap() - 0.57).abs() < 1e-9);
    }

    #[test]
    fn the_first_bulge_is_the_first_that_none_near_exceeds() {
        // A ripple at 0.2 (exceeded within the radius), the calf at 0.4, a wider thigh at 0.8.
        let p = sampled(1.0, 0.01, |s| {
            0.3 + bump(s, 0.2, 0.01, 0.002) + bump(s, 0.4, 0.08, 0.1) + 0.5 * (s - 0.6).max(0.0)
        });
        let at = p.first_bulge(0.1, 0.9, 0.1).unwrap();
        assert!((at - 0.4).abs() < 0.005, "{at}");
    }

    #[test]
    fn a_crossing_is_interpolated_and_looked_for_only_in_its_window() {
        let p = sampled(1.0, 0.1, |s| s);
        assert!((p.crossing(0.35, 0.0, 1.0).unwrap() - 0.35).abs() < 1e-12);
        assert_eq!(p.crossing(0.35, 0.6, 1.0), None);
        assert_eq!(p.crossing(2.0, 0.0, 1.0), None);
    }

    #[test]
    fn the_mean_of_two_sides_keeps_only_the_distances_both_have() {
        let a = sampled(1.0, 0.1, |_| 1.0);
        let mut b = sampled(0.5, 0.1, |_| 3.0);
        for s in &mut b.s {
            *s += 0.02;
        }
        let m = Profile::mean(&a, &b, 0.1);
        assert_eq!(m.s.len(), 6);
        assert!(m.g.iter().all(|&g| (g - 2.0).abs() < 1e-12));
    }

    /// An arm of a body 1.7 m tall, from the hand tip: the palm's bulge at 0.1 m, the wrist
    /// at 0.19, the forearm's muscles at 0.35, the shoulder growing from 0.55.
    fn arm(s: Real) -> Real {
        0.12 + bump(s, 0.1, 0.05, 0.1) + bump(s, 0.35, 0.1, 0.1) + 2.0 * (s - 0.55).max(0.0)
    }

    #[test]
    fn an_arms_wrist_and_shoulder_are_read_from_its_girths() {
        let h = 1.7;
        let p = sampled(0.8, 0.017, arm);
        let [wrist, shoulder] = arm_features(&p, h, None);
        let (wrist, shoulder) = (wrist.unwrap(), shoulder.unwrap());
        // The narrowest past the palm, between the palm's and the forearm's bulges.
        assert!((0.17..0.23).contains(&wrist), "{wrist}");
        let forearm = p.max_in(wrist + FOREARM[0] * h, wrist + FOREARM[1] * h);
        assert!(
            (arm(shoulder) - SHOULDER_GROWTH * forearm).abs() < 0.01,
            "{shoulder}"
        );
        assert!(shoulder > 0.55, "{shoulder}");
        // Near a common feature, a side looks only within the side window of it.
        let [w, _] = arm_features(&p, h, Some([wrist + 0.04, shoulder]));
        assert!((w.unwrap() - wrist).abs() <= 0.04 + 1e-9);
    }

    #[test]
    fn a_legs_ankle_calf_and_knee_are_read_from_its_girths() {
        let h = 1.7;
        // From the toe tip: the heel at 0.15 m, the ankle at 0.26, the calf at 0.45, the knee
        // at 0.62, the thigh widening above it.
        let leg = |s: Real| {
            0.2 + bump(s, 0.13, 0.05, 0.12) + bump(s, 0.45, 0.09, 0.14) + 1.5 * (s - 0.62).max(0.0)
        };
        let p = sampled(1.0, 0.017, leg);
        let [ankle, calf, knee] = leg_features(&p, h, None).map(Option::unwrap);
        assert!((0.22..0.30).contains(&ankle), "{ankle}");
        assert!((calf - 0.45).abs() < 0.02, "{calf}");
        assert!((0.58..0.66).contains(&knee), "{knee}");
        assert!(ankle < calf && calf < knee);
    }

    #[test]
    fn a_limb_without_a_palm_or_heel_has_no_features() {
        let flat = sampled(0.5, 0.017, |_| 0.1);
        // An empty profile has no features; a flat one never grows into a shoulder.
        assert_eq!(arm_features(&Profile::default(), 1.7, None), [None, None]);
        assert_eq!(
            leg_features(&Profile::default(), 1.7, None),
            [None, None, None]
        );
        assert!(arm_features(&flat, 1.7, None)[1].is_none());
    }
}
