//! The fold under the chest: where the torso's level girth, rising from the waist, turns
//! sharply steeper as the sections reach the bust or the pectorals.
//!
//! The MakeHuman chest ring runs along that fold: on the 72 bodies of `makehuman` and
//! `makehuman-wide` (both topologies) its front lies a median 0.8 cm below it, on 62 of them
//! between 1.5 cm below and 1 cm above. The girth there changes by 3-5 cm for each centimetre
//! upwards on bodies with a bust, while a chest placed by proportions alone (its height above
//! the crotch varies by 1-1.8 cm of standard deviation across builds) was measured 2-8 cm
//! off. Found on the body, the fold puts the tape where the convention's own body has it.

use super::body::{Body, Feature, Part};
use super::section::around;
use crate::geom::{Real, Vec3};
use crate::landmarks::Plane;

/// How far (fraction of the height) either side of a cut's placement the fold is looked
/// for: 2.5 cm on an adult, past the spread of chest heights among builds (1-1.8 cm of
/// standard deviation) and the placement's own error.
pub const FOLD_REACH: Real = 0.015;

/// The spacing (fraction of the height) of the girth's second difference: 1 cm on an adult,
/// the height of a bust's underside; a finer one follows the mesh's rows of vertices.
pub const FOLD_SPAN: Real = 0.006;

/// Spacing of the level sections the girth profile is read from (fraction of the height):
/// 3 mm on an adult, a third of [`FOLD_SPAN`].
const FOLD_STEP: Real = 0.002;

/// How far (fraction of the height) below the armpits the search stops: the sections there
/// start to take the arms' roots in, and the girth jumps.
const BELOW_ARMPIT: Real = 0.02;

/// A fold under the chest.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fold {
    /// Its height.
    pub height: Real,
    /// How much steeper the level girth rises above it than below it (girth per height,
    /// over [`FOLD_SPAN`] either side): about 3 under a bust, under 1 under pectorals.
    pub sharpness: Real,
}

/// The fold in `profile` (heights and girths, increasing heights, evenly spaced by `step`):
/// the height where the girth's second difference over `span` is largest, among heights in
/// `[lo, hi]`; `None` when no height there has neighbours `span` away on both sides.
pub fn fold_of(
    profile: &[(Real, Real)],
    span: Real,
    step: Real,
    lo: Real,
    hi: Real,
) -> Option<Fold> {
    let k = (span / step).round().max(1.0) as usize;
    let n = profile.len();
    (k..n.saturating_sub(k))
        .filter(|&i| profile[i].0 >= lo && profile[i].0 <= hi)
        .map(|i| {
            let c = profile[i + k].1 - 2.0 * profile[i].1 + profile[i - k].1;
            (profile[i].0, c)
        })
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(height, c)| Fold {
            height,
            sharpness: c / (k as Real * step),
        })
}

impl Body {
    /// The fold under the chest nearest the torso height `s` (within [`FOLD_REACH`], below
    /// the armpits): see the module's documentation. `None` when the torso has no sections
    /// there.
    pub fn chest_fold(&self, s: Real) -> Option<Fold> {
        let h = self.surface.height();
        let axis = self.axis(Part::Torso);
        let top = axis
            .feature(Feature::Armpit)
            .map_or(Real::INFINITY, |a| a - BELOW_ARMPIT * h);
        let (lo, hi) = (s - FOLD_REACH * h, (s + FOLD_REACH * h).min(top));
        if hi <= lo {
            return None;
        }
        let step = FOLD_STEP * h;
        let from = lo - FOLD_SPAN * h;
        let count = ((hi + FOLD_SPAN * h - from) / step).ceil() as usize + 1;
        let profile: Vec<(Real, Real)> = (0..count)
            .filter_map(|i| {
                let y = from + i as Real * step;
                let o = axis.frame_at_s(y, 0.05 * h).origin;
                let plane = Plane {
                    point: Vec3::new(o.x, y, o.z),
                    normal: Vec3::y(),
                };
                let pieces = self
                    .slicer
                    .pieces(&self.surface, &plane, &plane.point, 0.3 * h);
                let k = around(&pieces, &plane.point)?;
                Some((y, pieces[k].girth))
            })
            .collect();
        // A missing section would put unequal spacing under the second difference.
        if profile.len() != count {
            return None;
        }
        fold_of(&profile, FOLD_SPAN * h, step, lo, hi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A girth profile that rises 1 cm per cm up to 1.20 m, then 4 cm per cm.
    fn bust(y: Real) -> Real {
        if y < 1.2 {
            0.8 + (y - 1.2)
        } else {
            0.8 + 4.0 * (y - 1.2)
        }
    }

    fn profile(f: impl Fn(Real) -> Real) -> Vec<(Real, Real)> {
        (0..=100)
            .map(|i| 1.1 + 0.002 * i as Real)
            .map(|y| (y, f(y)))
            .collect()
    }

    #[test]
    fn the_fold_is_where_the_girth_turns_steeper() {
        let f = fold_of(&profile(bust), 0.01, 0.002, 1.12, 1.28).unwrap();
        assert!((f.height - 1.2).abs() < 0.0021, "{f:?}");
        // 1 cm per cm below, 4 above.
        assert!((f.sharpness - 3.0).abs() < 0.01, "{f:?}");
    }

    #[test]
    fn the_fold_is_looked_for_only_within_the_window() {
        let y = fold_of(&profile(bust), 0.01, 0.002, 1.22, 1.28)
            .unwrap()
            .height;
        assert!((1.22..=1.28).contains(&y), "{y}");
    }

    #[test]
    fn a_profile_too_short_for_the_span_has_no_fold() {
        let p = profile(bust);
        assert_eq!(fold_of(&p[..5], 0.01, 0.002, 1.1, 1.3), None);
    }

    /// On the built-in samples' reference: the fold is found within its window, below the
    /// armpits, and a cut placed from it has its ring that far above it, level.
    #[test]
    fn a_chest_cut_from_the_fold_lies_that_far_above_it() {
        use crate::job::Job;
        use crate::landmarks::auto::convention::Convention;
        use crate::samples::{self, SampleOptions};
        let set = samples::generate(&SampleOptions { count: 1, seed: 1 }, &Job::silent()).unwrap();
        let b = Body::analyze(&set.reference.model.mesh).unwrap();
        let h = b.surface.height();
        let mut cut = Convention::makehuman().contours["chest"].clone();
        let s = b.cut_at(&cut);
        let fold = b.chest_fold(s).unwrap().height;
        let armpit = b.axis(Part::Torso).feature(Feature::Armpit).unwrap();
        assert!((fold - s).abs() <= FOLD_REACH * h + 1e-9, "{fold} {s}");
        assert!(fold <= armpit - BELOW_ARMPIT * h + 1e-9, "{fold} {armpit}");
        let mut fronts = Vec::new();
        for past in [-0.01, 0.0, 0.008] {
            cut.fold = Some(past);
            let (ring, _) = b.cut(&cut, 24).unwrap();
            let (lo, hi) = ring
                .iter()
                .fold((Real::INFINITY, Real::NEG_INFINITY), |(a, c), p| {
                    (a.min(p.y), c.max(p.y))
                });
            // Level within the trunk's lean and the learned plane's.
            assert!(hi - lo < 0.02 * h, "{lo} {hi}");
            let front: Vec<Real> = ring.iter().filter(|p| p.z > 0.0).map(|p| p.y).collect();
            fronts.push(front.iter().sum::<Real>() / front.len() as Real);
        }
        // The fold is the same for each (searched from the placement), so the rings lie as
        // far apart as their distances from it.
        assert!(
            (fronts[1] - fronts[0] - 0.01 * h).abs() < 0.002 * h,
            "{fronts:?}"
        );
        assert!(
            (fronts[2] - fronts[1] - 0.008 * h).abs() < 0.002 * h,
            "{fronts:?}"
        );
    }
}
