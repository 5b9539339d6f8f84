//! Merging the cuts of one contour learned on several bodies: the mean cut, placed along the
//! axis and oriented the way that predicts the bodies' own cuts best.
//!
//! Where the annotators put a contour moves along the limb from body to body with the limb's
//! proportions, and the axis turns along the limb (at the ankle, into the foot). So the
//! merge tries each way of placing the cut (the offset past its anchor, or a fraction of the
//! way between two features) and each frame to give its normal in (at the cut, or at one of
//! the part's features), predicts each body's cut from the others' (leave-one-out), and
//! keeps the way with the smallest error.

use super::super::super::body::Feature;
use super::super::{Between, Cut, Facing};
use super::{majority, mean, mean_dir, mean3};
use crate::geom::{Real, Vec3};

/// Fewest bodies whose leave-one-out errors decide how a cut is placed and oriented: with
/// fewer, one body's quirk would decide (K = 3 on the MakeHuman set fell from 92.4 to 91.3%).
pub(super) const VOTERS: usize = 5;

/// Features closer than this (fraction of height) on some body do not span a cut.
const MIN_SPAN: Real = 0.02;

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
fn loo_rms(n: usize, value: impl Fn(usize) -> Real, err: impl Fn(usize, Real) -> Real) -> Real {
    let total: Real = (0..n).map(&value).sum();
    let sq: Real = (0..n)
        .map(|i| err(i, (total - value(i)) / (n - 1) as Real).powi(2))
        .sum();
    (sq / n as Real).sqrt()
}

/// The pair of features whose fraction of the way places the bodies' cuts best along the
/// axis (leave-one-out, in fractions of height), when it beats the offset past the anchor.
fn choose_between(kept: &[&Cut]) -> Option<Between> {
    let n = kept.len();
    let offset = |i: usize| kept[i].offset;
    let mut best = (loo_rms(n, offset, |i, m| offset(i) - m), None);
    let spans = per_feature(kept, |c| &c.spans);
    for (k, (from, a)) in spans.iter().enumerate() {
        for (to, b) in &spans[k + 1..] {
            if a.iter().zip(b).any(|(a, b)| (a - b).abs() < MIN_SPAN) {
                continue;
            }
            // The cut lies `a` past `from` and `b` past `to`: a / (a - b) of the way.
            let frac = |i: usize| a[i] / (a[i] - b[i]);
            let rms = loo_rms(n, frac, |i, m| a[i] - m * (a[i] - b[i]));
            if rms < best.0 {
                let at = mean((0..n).map(frac));
                best = (
                    rms,
                    Some(Between {
                        from: *from,
                        to: *to,
                        at,
                    }),
                );
            }
        }
    }
    best.1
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

/// The mean cut among those on the most common part and feature (normals signless); from
/// [`VOTERS`] bodies up, placed and oriented the way that predicts them best.
pub(super) fn merge_cuts(cuts: &[&Cut]) -> Cut {
    let kept = majority(cuts, |c| (c.part, c.anchor));
    let normals: Vec<[Real; 3]> = kept.iter().map(|c| c.normal).collect();
    let shifts: Vec<[Real; 3]> = kept.iter().map(|c| c.shift).collect();
    let decides = kept.len() >= VOTERS
        && kept
            .iter()
            .all(|c| !c.spans.is_empty() && !c.normals.is_empty());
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
        between: if decides { choose_between(&kept) } else { None },
        facing: if decides { choose_facing(&kept) } else { None },
    }
}

#[cfg(test)]
mod tests {
    use super::super::super::Convention;
    use super::super::tests::{conv, cut};
    use super::*;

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
                conv(vec![("calf", c)], vec![])
            })
            .collect()
    }

    #[test]
    fn a_cut_is_placed_and_oriented_the_way_that_predicts_the_bodies() {
        let m = Convention::merge(&bodies(VOTERS), "five").unwrap();
        let k = &m.contours["calf"];
        let b = k.between.unwrap();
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
        assert!(k.between.is_none() && k.facing.is_none());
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
        assert!(k.between.is_none() && k.facing.is_none(), "{k:?}");
        // Features nearly on top of each other on one body do not span it.
        let mut close = bodies(VOTERS);
        let k = close[0].contours.get_mut("calf").unwrap();
        k.spans[1].1 = k.spans[0].1 - 0.5 * MIN_SPAN;
        let k = &Convention::merge(&close, "close").unwrap().contours["calf"];
        assert!(k.between.is_none(), "{k:?}");
    }

    #[test]
    fn learned_lists_are_met_only_for_features_every_body_has() {
        let mut v = bodies(VOTERS);
        v[2].contours.get_mut("calf").unwrap().spans.truncate(1);
        let k = &Convention::merge(&v, "x").unwrap().contours["calf"];
        assert_eq!(k.spans.len(), 1);
        assert!(k.between.is_none());
    }
}
