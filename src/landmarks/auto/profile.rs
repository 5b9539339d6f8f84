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
    let palm = p.extreme(0.02 * h, 0.09 * h, true);
    let wrist = palm.and_then(|palm| {
        let (lo, hi) = window(palm, palm + 0.08 * h, near.map(|n| n[0]), h);
        p.extreme(lo, hi, false)
    });
    let shoulder = wrist.and_then(|w| {
        let forearm = p.max_in(w + 0.1 * h, w + 0.2 * h);
        let (lo, hi) = window(w + 0.15 * h, w + 0.5 * h, near.map(|n| n[1]), h);
        p.crossing(1.4 * forearm, lo, hi)
    });
    [wrist, shoulder]
}

/// A leg's ankle (the narrowest section past the heel), calf (the first bulge above it) and
/// knee (the narrowest section above the calf), each near `near` when given.
pub fn leg_features(p: &Profile, h: Real, near: Option<[Real; 3]>) -> [Option<Real>; 3] {
    let heel = p.extreme(0.03 * h, 0.16 * h, true);
    let ankle = heel.and_then(|heel| {
        let (lo, hi) = window(heel, heel + 0.1 * h, near.map(|n| n[0]), h);
        p.extreme(lo, hi, false)
    });
    let calf = ankle.and_then(|a| {
        let (lo, hi) = window(a + 0.05 * h, a + 0.3 * h, near.map(|n| n[1]), h);
        p.first_bulge(lo, hi, 0.03 * h)
            .or_else(|| p.extreme(lo, hi.min(a + 0.22 * h), true))
    });
    let knee = calf.and_then(|c| {
        let (lo, hi) = window(c, c + 0.12 * h, near.map(|n| n[2]), h);
        p.extreme(lo, hi, false)
    });
    [ankle, calf, knee]
}
