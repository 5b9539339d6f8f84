//! Merging the cuts of one contour learned on several bodies: the mean cut, placed along the
//! axis and oriented the way that predicts the bodies' own cuts best.
//!
//! Where the annotators put a contour moves along the limb from body to body with the limb's
//! proportions, and the axis turns along the limb (at the ankle, into the foot). So the
//! merge tries each way of placing the cut (the offset past its anchor, or a fraction of the
//! way between two features) and each frame to give its normal in (at the cut, or at one of
//! the part's features), and predicts each body's cut from the others' (leave-one-out). It
//! keeps the frame with the smallest error and the mean of the two best placements. With enough bodies it also tries a line of the
//! normal against each of the body's proportions (where a feature lies, as a fraction of the
//! height): on the MakeHuman set the thigh, knee and upper-arm contours lean further the
//! longer the legs are, and the mean leaves the shortest and the tallest bodies 15-21° off.

use super::super::super::body::Feature;
use super::super::{Along, Between, Convention, Cut, Facing, Measure, Proportion, Trend};
use super::{majority, mean, mean_dir, mean3};
use crate::geom::{Real, Vec3};

/// Fewest bodies whose leave-one-out errors decide how a cut is placed and oriented: with
/// fewer, one body's quirk would decide (K = 3 on the MakeHuman set fell from 92.4 to 91.3%).
pub(super) const VOTERS: usize = 5;

/// Fewest bodies a normal's line against a proportion is fitted to: with 5 or 8 it predicted
/// the MakeHuman bodies' contours worse than the mean did (leave-one-out, 95.1 against 96.8%
/// and 97.7 against 98.1% of the full-topology planes within the bar), with 12 better.
pub(super) const TREND_VOTERS: usize = 12;

/// How many placements along the axis a merged cut averages.
const PLACEMENTS: usize = 2;

/// Features closer than this (fraction of height) on some body do not span a cut.
const MIN_SPAN: Real = 0.02;

/// One body's cut of a contour, with the body's proportions.
pub(super) struct Voter<'a> {
    /// The cut.
    pub cut: &'a Cut,
    /// The proportions of the body it was learned on.
    pub build: &'a [Proportion],
}

/// The value of measurement `m` in `build`.
fn value(build: &[Proportion], m: &Measure) -> Option<Real> {
    build.iter().find(|p| p.of == *m).map(|p| p.value)
}

/// The mean proportions of the conventions, for those every one of them has.
pub(super) fn mean_build(conventions: &[Convention]) -> Vec<Proportion> {
    let Some(first) = conventions.first() else {
        return vec![];
    };
    first
        .build
        .iter()
        .filter_map(|p| {
            let all: Option<Vec<Real>> =
                conventions.iter().map(|c| value(&c.build, &p.of)).collect();
            Some(Proportion {
                of: p.of,
                value: mean(all?.into_iter()),
            })
        })
        .collect()
}

/// A learned per-feature value of a cut.
fn at<T: Copy>(list: &[(Feature, T)], f: Feature) -> Option<T> {
    list.iter().find(|x| x.0 == f).map(|x| x.1)
}

/// The per-feature values of `list` of every cut, for the features all of them have.
fn per_feature<T: Copy>(
    kept: &[&Cut],
    list: impl Fn(&Cut) -> &[(Feature, T)],
) -> Vec<(Feature, Vec<T>)> {
    list(kept[0])
        .iter()
        .filter_map(|&(f, _)| {
            let all: Option<Vec<T>> = kept.iter().map(|c| at(list(c), f)).collect();
            Some((f, all?))
        })
        .collect()
}

/// The root mean square, over the bodies, of `err(i, m)`: body `i`'s error when its value is
/// predicted from `m`, the mean of the others' `value`s.
pub(super) fn loo_rms(
    n: usize,
    value: impl Fn(usize) -> Real,
    err: impl Fn(usize, Real) -> Real,
) -> Real {
    let total: Real = (0..n).map(&value).sum();
    let sq: Real = (0..n)
        .map(|i| err(i, (total - value(i)) / (n - 1) as Real).powi(2))
        .sum();
    (sq / n as Real).sqrt()
}

/// The placements whose distances along the axis are averaged: the best [`PLACEMENTS`] of
/// the offset past the anchor and the fractions of the way between two features, by how
/// well each predicts the bodies' cuts from the others' (leave-one-out, in fractions of
/// height). Their mean misses by less than the best one alone: on the MakeHuman bodies
/// (leave-one-out from 23) the tallest body's calves were 28 mm off with the best one, and
/// the contour planes within the bar rose from 99.2 to 99.8% (full topology; 98.9% low
/// either way). Three or four placements did no better.
fn choose_along(kept: &[&Cut]) -> Vec<Along> {
    let n = kept.len();
    let offset = |i: usize| kept[i].offset;
    let mut ranked = vec![(loo_rms(n, offset, |i, m| offset(i) - m), Along::Offset)];
    let spans = per_feature(kept, |c| &c.spans);
    for (k, (from, a)) in spans.iter().enumerate() {
        for (to, b) in &spans[k + 1..] {
            if a.iter().zip(b).any(|(a, b)| (a - b).abs() < MIN_SPAN) {
                continue;
            }
            // The cut lies `a` past `from` and `b` past `to`: a / (a - b) of the way.
            let frac = |i: usize| a[i] / (a[i] - b[i]);
            let rms = loo_rms(n, frac, |i, m| a[i] - m * (a[i] - b[i]));
            let at = mean((0..n).map(frac));
            let (from, to) = (*from, *to);
            ranked.push((rms, Along::Between(Between { from, to, at })));
        }
    }
    ranked.sort_by(|x, y| x.0.total_cmp(&y.0));
    ranked.into_iter().take(PLACEMENTS).map(|x| x.1).collect()
}

/// The mean angle (radians) between each signless unit normal and the mean of the others.
fn loo_angle(dirs: &[[Real; 3]]) -> Real {
    let n = dirs.len();
    mean((0..n).map(|i| {
        let others: Vec<[Real; 3]> = (0..n).filter(|&j| j != i).map(|j| dirs[j]).collect();
        let m = Vec3::from(mean_dir(&others, true));
        Vec3::from(dirs[i]).dot(&m).abs().min(1.0).acos()
    }))
}

/// The feature in whose frame the bodies' normals predict each other best (leave-one-out),
/// with their mean there, when it beats the frame at the cut.
fn choose_facing(kept: &[&Cut]) -> Option<Facing> {
    let at_cut: Vec<[Real; 3]> = kept.iter().map(|c| c.normal).collect();
    let mut best = (loo_angle(&at_cut), None);
    for (f, dirs) in per_feature(kept, |c| &c.normals) {
        let a = loo_angle(&dirs);
        if a < best.0 {
            let normal = mean_dir(&dirs, true);
            best = (a, Some(Facing { at: f, normal }));
        }
    }
    best.1
}

/// The least-squares line through `(x, y)` points (`y` a number or a vector): the mean of
/// `y`, the slope, the mean of `x`.
pub(super) fn line<Y>(x: &[Real], y: &[Y]) -> (Y, Y, Real)
where
    Y: Copy
        + std::iter::Sum<Y>
        + std::ops::Sub<Output = Y>
        + std::ops::Mul<Real, Output = Y>
        + std::ops::Div<Real, Output = Y>,
{
    let n = x.len() as Real;
    let mx = x.iter().sum::<Real>() / n;
    let my = y.iter().copied().sum::<Y>() / n;
    let sxx: Real = x.iter().map(|v| (v - mx).powi(2)).sum();
    let sxy: Y = x.iter().zip(y).map(|(v, &w)| (w - my) * (v - mx)).sum();
    (my, sxy / sxx.max(1e-18), mx)
}

/// The least and greatest of `x`.
pub(super) fn range(x: &[Real]) -> [Real; 2] {
    x.iter()
        .fold([Real::INFINITY, Real::NEG_INFINITY], |[lo, hi], &v| {
            [lo.min(v), hi.max(v)]
        })
}

/// The mean angle (radians) between each body's normal and the one the line through the
/// others' normals against proportion `x` predicts for it.
fn loo_trend_angle(x: &[Real], dirs: &[Vec3]) -> Real {
    let n = x.len();
    mean((0..n).map(|i| {
        let xs: Vec<Real> = (0..n).filter(|&j| j != i).map(|j| x[j]).collect();
        let ys: Vec<Vec3> = (0..n).filter(|&j| j != i).map(|j| dirs[j]).collect();
        let (my, slope, mx) = line(&xs, &ys);
        let [lo, hi] = range(&xs);
        let p = (my + slope * (x[i].max(lo).min(hi) - mx))
            .try_normalize(1e-12)
            .unwrap_or(my);
        dirs[i].dot(&p).abs().min(1.0).acos()
    }))
}

/// The proportion against which the bodies' normals (in the frame `facing` chose) follow a
/// line that predicts each body's from the others' best, when it beats their mean.
fn choose_trend(kept: &[&Voter], facing: &Option<Facing>) -> Option<Trend> {
    let in_frame = |c: &Cut| match facing {
        Some(f) => at(&c.normals, f.at),
        None => Some(c.normal),
    };
    let first = Vec3::from(in_frame(kept[0].cut)?);
    // One sign for all, so that a line through them means something.
    let dirs: Vec<Vec3> = kept
        .iter()
        .map(|v| {
            let d = Vec3::from(in_frame(v.cut)?);
            Some(if d.dot(&first) < 0.0 { -d } else { d })
        })
        .collect::<Option<_>>()?;
    let raw: Vec<[Real; 3]> = dirs.iter().map(|d| [d.x, d.y, d.z]).collect();
    let mut best = (loo_angle(&raw), None);
    for p in kept[0].build {
        let Some(x): Option<Vec<Real>> = kept.iter().map(|v| value(v.build, &p.of)).collect()
        else {
            continue;
        };
        let a = loo_trend_angle(&x, &dirs);
        if a < best.0 {
            // The cut's normal is the unit mean, so the slope is scaled with it: the same
            // direction comes out once made unit.
            let (my, slope, mx) = line(&x, &dirs);
            let slope = slope / my.norm().max(1e-12);
            let trend = Trend {
                by: p.of,
                mean: mx,
                range: range(&x),
                slope: [slope.x, slope.y, slope.z],
            };
            best = (a, Some(trend));
        }
    }
    best.1
}

/// The mean cut among those on the most common part and feature (normals signless); from
/// [`VOTERS`] bodies up, placed and oriented the way that predicts them best, and from
/// [`TREND_VOTERS`] up turning with a proportion when that predicts them better still.
pub(super) fn merge_cuts(voters: &[Voter]) -> Cut {
    let all: Vec<&Voter> = voters.iter().collect();
    let chosen = majority(&all, |v| (v.cut.part, v.cut.anchor));
    let kept: Vec<&Cut> = chosen.iter().map(|v| v.cut).collect();
    let normals: Vec<[Real; 3]> = kept.iter().map(|c| c.normal).collect();
    let shifts: Vec<[Real; 3]> = kept.iter().map(|c| c.shift).collect();
    let decides = kept.len() >= VOTERS
        && kept
            .iter()
            .all(|c| !c.spans.is_empty() && !c.normals.is_empty());
    let facing = if decides { choose_facing(&kept) } else { None };
    let trend = if decides && kept.len() >= TREND_VOTERS {
        choose_trend(&chosen, &facing)
    } else {
        None
    };
    let (fold, fold_trend) = super::fold::merge_fold(&kept);
    Cut {
        part: kept[0].part,
        anchor: kept[0].anchor,
        offset: mean(kept.iter().map(|c| c.offset)),
        normal: mean_dir(&normals, true),
        shift: mean3(&shifts),
        spans: per_feature(&kept, |c| &c.spans)
            .into_iter()
            .map(|(f, v)| (f, mean(v.into_iter())))
            .collect(),
        normals: per_feature(&kept, |c| &c.normals)
            .into_iter()
            .map(|(f, v)| (f, mean_dir(&v, true)))
            .collect(),
        along: if decides { choose_along(&kept) } else { vec![] },
        facing,
        trend,
        fold,
        fold_trend,
    }
}

#[cfg(test)]
mod tests {
    use super::super::super::super::body::Part;
    use super::super::super::Convention;
    use super::super::tests::{conv, cut};
    use super::*;

    /// Where the legs end: what the bodies' normals lean with.
    fn legs() -> Measure {
        Measure::Place {
            part: Part::LeftLeg,
            feature: Feature::CrotchLevel,
        }
    }

    /// `k` bodies whose ankle-to-knee length varies, each cut 0.4 of the way up, with normals
    /// spread over 0.4 rad in the frame at the cut and over 0.04 rad in the knee's.
    fn bodies(k: usize) -> Vec<Convention> {
        let tilt = |a: Real| [a.cos(), a.sin(), 0.0];
        (0..k)
            .map(|i| {
                let x = i as Real / (k - 1).max(1) as Real - 0.5;
                let length = 0.15 + 0.1 * x;
                let mut c = cut(0.4 * length, tilt(0.4 * x), Feature::Ankle);
                c.spans = vec![
                    (Feature::Ankle, 0.4 * length),
                    (Feature::Knee, -0.6 * length),
                ];
                c.normals = vec![
                    (Feature::Ankle, tilt(0.9 * x)),
                    (Feature::Knee, tilt(0.3 + 0.04 * x)),
                ];
                let mut b = conv(vec![("calf", c)], vec![]);
                b.build = vec![
                    // Unrelated to the normals.
                    Proportion {
                        of: Measure::TorsoDepth { tenth: 3 },
                        value: 0.1 + 0.01 * ((i * 7) % 5) as Real,
                    },
                    // What they lean with.
                    Proportion {
                        of: legs(),
                        value: 0.45 + 0.1 * x,
                    },
                ];
                b
            })
            .collect()
    }

    #[test]
    fn from_enough_bodies_a_normal_turns_with_the_proportion_it_follows() {
        let m = Convention::merge(&bodies(TREND_VOTERS), "twelve").unwrap();
        let k = &m.contours["calf"];
        let t = k.trend.unwrap();
        assert_eq!(t.by, legs());
        assert!((t.mean - 0.45).abs() < 1e-12, "{t:?}");
        assert!((t.range[0] - 0.40).abs() < 1e-12 && (t.range[1] - 0.50).abs() < 1e-12);
        // The normal placed for the longest legs is the last body's, in the knee's frame.
        let f = k.facing.unwrap();
        assert_eq!(f.at, Feature::Knee);
        let n = Vec3::from(f.normal) + Vec3::from(t.slope) * 0.05;
        let want = Vec3::new(0.32f64.cos(), 0.32f64.sin(), 0.0);
        assert!((n.normalize() - want).norm() < 1e-4, "{n:?}");
        // One body fewer: no line.
        let m = Convention::merge(&bodies(TREND_VOTERS - 1), "eleven").unwrap();
        assert!(m.contours["calf"].trend.is_none());
        // The merged convention keeps the mean proportions.
        assert_eq!(m.build.len(), 2);
        assert!((m.build[1].value - 0.45).abs() < 1e-12);
    }

    #[test]
    fn a_cut_is_placed_and_oriented_the_way_that_predicts_the_bodies() {
        let m = Convention::merge(&bodies(VOTERS), "five").unwrap();
        let k = &m.contours["calf"];
        // The fraction of the way predicts every body; the offset comes second.
        let [Along::Between(b), Along::Offset] = k.along[..] else {
            panic!("{:?}", k.along)
        };
        assert_eq!((b.from, b.to), (Feature::Ankle, Feature::Knee));
        assert!((b.at - 0.4).abs() < 1e-12, "{b:?}");
        let f = k.facing.unwrap();
        assert_eq!(f.at, Feature::Knee);
        assert!((Vec3::from(f.normal) - Vec3::new(0.3f64.cos(), 0.3f64.sin(), 0.0)).norm() < 1e-9);
        // The merged cut keeps the bodies' mean spans and normals.
        assert_eq!(k.spans.len(), 2);
        assert!((k.spans[0].1 - 0.4 * 0.15).abs() < 1e-12);
        assert_eq!(k.normals.len(), 2);
    }

    #[test]
    fn too_few_bodies_or_a_better_offset_keep_the_plain_cut() {
        let m = Convention::merge(&bodies(VOTERS - 1), "four").unwrap();
        let k = &m.contours["calf"];
        assert!(k.along.is_empty() && k.facing.is_none());
        // Every body's cut the same distance past the ankle, normals agreeing at the cut.
        let mut same = bodies(VOTERS);
        for c in &mut same {
            let k = c.contours.get_mut("calf").unwrap();
            let length = k.spans[0].1 - k.spans[1].1;
            k.offset = 0.06;
            k.spans = vec![(Feature::Ankle, 0.06), (Feature::Knee, 0.06 - length)];
            k.normal = [1.0, 0.0, 0.0];
        }
        let k = &Convention::merge(&same, "same").unwrap().contours["calf"];
        assert!(matches!(k.along[..], [Along::Offset, _]), "{k:?}");
        assert!(k.facing.is_none(), "{k:?}");
        // Features nearly on top of each other on one body do not span it.
        let mut close = bodies(VOTERS);
        let k = close[0].contours.get_mut("calf").unwrap();
        k.spans[1].1 = k.spans[0].1 - 0.5 * MIN_SPAN;
        let k = &Convention::merge(&close, "close").unwrap().contours["calf"];
        assert_eq!(k.along, [Along::Offset], "{k:?}");
    }

    #[test]
    fn learned_lists_are_met_only_for_features_every_body_has() {
        let mut v = bodies(VOTERS);
        v[2].contours.get_mut("calf").unwrap().spans.truncate(1);
        let k = &Convention::merge(&v, "x").unwrap().contours["calf"];
        assert_eq!(k.spans.len(), 1);
        assert_eq!(k.along, [Along::Offset]);
    }
}
