//! Merging a chest's height above its fold: the mean, or from [`TREND_VOTERS`] bodies up a
//! line against the fold's sharpness when that predicts each body's height from the others'
//! better (leave-one-out), as [`super::cuts`] does for a normal against the body's build.

use super::super::{Cut, FoldTrend};
use super::cuts::{TREND_VOTERS, line, loo_rms, range};
use super::mean;
use crate::geom::Real;

/// The root mean square error of predicting each `y` from the line through the others
/// (its `x` brought into their range, as placing does).
fn loo_line_rms(x: &[Real], y: &[Real]) -> Real {
    let n = x.len();
    let sq: Real = (0..n)
        .map(|i| {
            let xs: Vec<Real> = (0..n).filter(|&j| j != i).map(|j| x[j]).collect();
            let ys: Vec<Real> = (0..n).filter(|&j| j != i).map(|j| y[j]).collect();
            let (my, slope, mx) = line(&xs, &ys);
            let [lo, hi] = range(&xs);
            (y[i] - (my + slope * (x[i].max(lo).min(hi) - mx))).powi(2)
        })
        .sum();
    (sq / n as Real).sqrt()
}

/// The merged `fold` and `fold_trend` of a chest's cuts: `None` unless most bodies had the
/// fold (where few did, the rest were placed by proportions); the mean height above it with
/// the mean sharpness, or the line when it predicts better.
pub(super) fn merge_fold(kept: &[&Cut]) -> (Option<Real>, Option<FoldTrend>) {
    let with: Vec<(Real, Option<Real>)> = kept
        .iter()
        .filter_map(|c| Some((c.fold?, c.fold_trend.map(|t| t.sharpness))))
        .collect();
    if 2 * with.len() <= kept.len() {
        return (None, None);
    }
    let past: Vec<Real> = with.iter().map(|w| w.0).collect();
    let fold = mean(past.iter().copied());
    let Some(sharp) = with.iter().map(|w| w.1).collect::<Option<Vec<Real>>>() else {
        return (Some(fold), None);
    };
    let n = past.len();
    let flat = FoldTrend {
        sharpness: mean(sharp.iter().copied()),
        slope: 0.0,
        range: range(&sharp),
    };
    if n < TREND_VOTERS
        || loo_line_rms(&sharp, &past) >= loo_rms(n, |i| past[i], |i, m| past[i] - m)
    {
        return (Some(fold), Some(flat));
    }
    let (my, slope, mx) = line(&sharp, &past);
    (
        Some(my),
        Some(FoldTrend {
            sharpness: mx,
            slope,
            ..flat
        }),
    )
}

#[cfg(test)]
mod tests {
    use super::super::super::super::body::{Feature, Part};
    use super::super::tests::cut;
    use super::*;

    /// A chest cut `past` above a fold of `sharpness`.
    fn chest(past: Real, sharpness: Real) -> Cut {
        Cut {
            part: Part::Torso,
            fold: Some(past),
            fold_trend: Some(FoldTrend {
                sharpness,
                slope: 0.0,
                range: [sharpness; 2],
            }),
            ..cut(0.3, [0.0, 1.0, 0.0], Feature::Crotch)
        }
    }

    #[test]
    fn a_height_that_follows_the_sharpness_is_merged_as_a_line() {
        // -0.012 under soft folds, rising 0.004 per unit of sharpness, with a little noise.
        let cuts: Vec<Cut> = (0..16)
            .map(|i| {
                let s = 0.2 + 0.3 * i as Real;
                let noise = if i % 2 == 0 { 0.0005 } else { -0.0005 };
                chest(-0.012 + 0.004 * s + noise, s)
            })
            .collect();
        let kept: Vec<&Cut> = cuts.iter().collect();
        let (fold, t) = merge_fold(&kept);
        let t = t.unwrap();
        assert!((t.slope - 0.004).abs() < 5e-4, "{t:?}");
        assert_eq!(t.range, [0.2, 0.2 + 0.3 * 15.0]);
        let fold = fold.unwrap();
        // At a sharpness of 4, and past the range (brought into it).
        assert!((t.past(fold, 4.0) - 0.004).abs() < 1e-3);
        assert_eq!(t.past(fold, 99.0), t.past(fold, t.range[1]));
    }

    #[test]
    fn a_height_that_does_not_follow_it_stays_the_mean() {
        let cuts: Vec<Cut> = (0..16)
            .map(|i| {
                chest(
                    if i % 2 == 0 { -0.01 } else { -0.012 },
                    0.2 + 0.3 * i as Real,
                )
            })
            .collect();
        let kept: Vec<&Cut> = cuts.iter().collect();
        let (fold, t) = merge_fold(&kept);
        assert!((fold.unwrap() + 0.011).abs() < 1e-12);
        assert_eq!(t.unwrap().slope, 0.0);
    }

    #[test]
    fn few_bodies_give_the_mean_and_a_minority_with_the_fold_gives_none() {
        let cuts: Vec<Cut> = (0..6)
            .map(|i| chest(-0.012 + 0.004 * i as Real, i as Real))
            .collect();
        let kept: Vec<&Cut> = cuts.iter().collect();
        assert_eq!(merge_fold(&kept).1.unwrap().slope, 0.0);
        let mut none: Vec<Cut> = (0..4)
            .map(|_| cut(0.3, [0.0, 1.0, 0.0], Feature::Crotch))
            .collect();
        none.push(chest(0.0, 1.0));
        let kept: Vec<&Cut> = none.iter().collect();
        assert_eq!(merge_fold(&kept), (None, None));
    }
}
