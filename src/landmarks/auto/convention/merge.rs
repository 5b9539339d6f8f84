//! Merging conventions learned on several bodies into one: the mean probe and the mean cut
//! per name.
//!
//! One body's convention carries that body's quirks. On the MakeHuman low-poly reference the
//! calf contour is an arc of 5 points on the back of the leg whose fitted plane leans 16.5°
//! from the shin, where the 24 example bodies' same 5 points lean 38.7° ± 5.8°: a convention
//! learned on several annotated bodies follows the set, not the one.

use super::{Convention, Probe};
use crate::geom::{Real, Vec3};
use crate::landmarks::auto::body::Feature;
use std::collections::BTreeMap;

mod cuts;
mod fold;
use cuts::{Voter, mean_build, merge_cuts};

/// The mean of unit vectors, each turned to agree with the first (a contour's normal has no
/// sign), made unit again.
pub(super) fn mean_dir(dirs: &[[Real; 3]], signless: bool) -> [Real; 3] {
    let first = Vec3::from(dirs[0]);
    let sum: Vec3 = dirs
        .iter()
        .map(|d| {
            let d = Vec3::from(*d);
            if signless && d.dot(&first) < 0.0 {
                -d
            } else {
                d
            }
        })
        .sum();
    let m = sum.try_normalize(1e-12).unwrap_or(first);
    [m.x, m.y, m.z]
}

pub(super) fn mean(x: impl Iterator<Item = Real>) -> Real {
    let (s, n) = x.fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    s / n.max(1) as Real
}

pub(super) fn mean3(x: &[[Real; 3]]) -> [Real; 3] {
    std::array::from_fn(|k| mean(x.iter().map(|v| v[k])))
}

/// The items of the most common kind (ties: the kind met first), by a key naming the kind.
pub(super) fn majority<'a, T, K: PartialEq>(items: &[&'a T], key: impl Fn(&T) -> K) -> Vec<&'a T> {
    let mut best: Vec<&T> = Vec::new();
    for it in items {
        let k = key(it);
        let same: Vec<&T> = items.iter().copied().filter(|o| key(o) == k).collect();
        if same.len() > best.len() {
            best = same;
        }
    }
    best
}

/// Which kind of probe, on which part, from which anchor: probes are averaged only within
/// one such kind.
fn probe_kind(p: &Probe) -> String {
    match p {
        Probe::Ray { part, anchor, .. } => format!("ray {part:?} {anchor:?}"),
        Probe::Extreme { part, .. } => format!("extreme {part:?}"),
        Probe::Head { .. } => "head".into(),
        Probe::Crotch { .. } => "crotch".into(),
    }
}

fn merge_probes(probes: &[&Probe]) -> Probe {
    let kept = majority(probes, probe_kind);
    match kept[0] {
        Probe::Ray { part, anchor, .. } => {
            let (mut offs, mut dirs, mut radii) = (vec![], vec![], vec![]);
            let mut also: BTreeMap<Feature, Vec<Real>> = BTreeMap::new();
            for p in &kept {
                if let Probe::Ray {
                    offset,
                    dir,
                    radius,
                    also: more,
                    ..
                } = p
                {
                    offs.push(*offset);
                    dirs.push(*dir);
                    radii.push(*radius);
                    for (g, o) in more {
                        also.entry(*g).or_default().push(*o);
                    }
                }
            }
            Probe::Ray {
                part: *part,
                anchor: *anchor,
                offset: mean(offs.into_iter()),
                dir: mean_dir(&dirs, false),
                radius: mean(radii.into_iter()),
                // A feature only some bodies had is not a placement the others agreed on.
                also: also
                    .into_iter()
                    .filter(|(_, o)| o.len() == kept.len())
                    .map(|(g, o)| (g, mean(o.into_iter())))
                    .collect(),
            }
        }
        // Which finger, toe or bump stands out on a body varies, and with it the window each
        // body learned (from the extremity, or around the landmark's own distance): the union
        // of the windows holds the landmark on every one of them.
        Probe::Extreme { part, .. } => {
            let (mut dirs, mut lo, mut hi) = (vec![], Real::INFINITY, Real::NEG_INFINITY);
            for p in &kept {
                if let Probe::Extreme { dir, window, .. } = p {
                    dirs.push(*dir);
                    lo = lo.min(window[0]);
                    hi = hi.max(window[1]);
                }
            }
            Probe::Extreme {
                part: *part,
                dir: mean_dir(&dirs, false),
                window: [lo, hi],
            }
        }
        Probe::Head { .. } => {
            let (mut dirs, mut radii) = (vec![], vec![]);
            for p in &kept {
                if let Probe::Head { dir, radius } = p {
                    dirs.push(*dir);
                    radii.push(*radius);
                }
            }
            Probe::Head {
                dir: mean_dir(&dirs, false),
                radius: mean(radii.into_iter()),
            }
        }
        Probe::Crotch { .. } => Probe::Crotch {
            front: mean(kept.iter().map(|p| match p {
                Probe::Crotch { front } => *front,
                _ => 0.0,
            })),
        },
    }
}

impl Convention {
    /// The convention of several bodies: per landmark, the mean of the probes of its most
    /// common kind (a ray from the same part and feature, an extreme point of the same part,
    /// the crotch); per contour, the mean cut among those on its most common part and feature
    /// (normals are signless), placed along the axis and oriented in whichever way predicts
    /// each body's cut best from the others' (from 5 bodies up; see `merge/cuts.rs`). A name
    /// is kept when at least half the conventions have it.
    /// `None` for an empty list.
    pub fn merge(conventions: &[Convention], source: &str) -> Option<Convention> {
        let half = conventions.len().div_ceil(2).max(1);
        let mut probes: BTreeMap<&str, Vec<&Probe>> = BTreeMap::new();
        let mut cuts: BTreeMap<&str, Vec<Voter>> = BTreeMap::new();
        for c in conventions {
            for (n, p) in &c.landmarks {
                probes.entry(n).or_default().push(p);
            }
            for (n, k) in &c.contours {
                cuts.entry(n).or_default().push(Voter {
                    cut: k,
                    build: &c.build,
                });
            }
        }
        if conventions.is_empty() {
            return None;
        }
        Some(Convention {
            source: source.to_string(),
            landmarks: probes
                .into_iter()
                .filter(|(_, v)| v.len() >= half)
                .map(|(n, v)| (n.to_string(), merge_probes(&v)))
                .collect(),
            contours: cuts
                .into_iter()
                .filter(|(_, v)| v.len() >= half)
                .map(|(n, v)| (n.to_string(), merge_cuts(&v)))
                .collect(),
            build: mean_build(conventions),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::super::super::body::{Feature, Part};
    use super::super::Cut;
    use super::*;

    pub(super) fn cut(offset: Real, normal: [Real; 3], anchor: Feature) -> Cut {
        Cut {
            part: Part::LeftLeg,
            anchor,
            offset,
            normal,
            shift: [offset, 0.0, 0.0],
            spans: vec![],
            normals: vec![],
            along: vec![],
            facing: None,
            trend: None,
            fold: None,
            fold_trend: None,
        }
    }

    pub(super) fn conv(contours: Vec<(&str, Cut)>, landmarks: Vec<(&str, Probe)>) -> Convention {
        Convention {
            source: "test".into(),
            landmarks: landmarks
                .into_iter()
                .map(|(n, p)| (n.to_string(), p))
                .collect(),
            contours: contours
                .into_iter()
                .map(|(n, c)| (n.to_string(), c))
                .collect(),
            build: vec![],
        }
    }

    #[test]
    fn cuts_average_with_signless_normals_over_the_common_anchor() {
        let s = (0.5 as Real).sqrt();
        let a = conv(
            vec![("calf", cut(0.1, [1.0, 0.0, 0.0], Feature::Tip))],
            vec![],
        );
        // The same plane as a normal pointing the other way.
        let b = conv(
            vec![("calf", cut(0.3, [-s, -s, 0.0], Feature::Tip))],
            vec![],
        );
        // Placed from another feature: outvoted, not averaged in.
        let c = conv(
            vec![("calf", cut(9.0, [0.0, 0.0, 1.0], Feature::Knee))],
            vec![],
        );
        let m = Convention::merge(&[a, b, c], "three").unwrap();
        let k = &m.contours["calf"];
        assert_eq!(k.anchor, Feature::Tip);
        assert!((k.offset - 0.2).abs() < 1e-12);
        assert!((k.shift[0] - 0.2).abs() < 1e-12);
        let n = Vec3::from(k.normal);
        let want = Vec3::new(1.0 + s, s, 0.0).normalize();
        assert!((n - want).norm() < 1e-12, "{n:?}");
        assert_eq!(m.source, "three");
    }

    #[test]
    fn extreme_probes_keep_every_window_and_rays_average() {
        let ext = |dir: [Real; 3], window: [Real; 2]| Probe::Extreme {
            part: Part::LeftArm,
            dir,
            window,
        };
        let ray = |offset: Real, radius: Real| Probe::Ray {
            part: Part::LeftArm,
            anchor: Feature::Wrist,
            offset,
            dir: [0.0, 1.0, 0.0],
            radius,
            also: vec![],
        };
        let a = conv(
            vec![],
            vec![
                ("tip", ext([1.0, 0.0, 0.0], [0.0, 0.12])),
                ("wrist", ray(0.0, 0.02)),
            ],
        );
        let b = conv(
            vec![],
            vec![
                ("tip", ext([0.0, 1.0, 0.0], [0.03, 0.15])),
                ("wrist", ray(0.02, 0.04)),
            ],
        );
        let m = Convention::merge(&[a, b], "two").unwrap();
        match &m.landmarks["tip"] {
            Probe::Extreme { window, dir, .. } => {
                assert_eq!(*window, [0.0, 0.15]);
                let h = (0.5 as Real).sqrt();
                assert!((Vec3::from(*dir) - Vec3::new(h, h, 0.0)).norm() < 1e-12);
            }
            p => panic!("{p:?}"),
        }
        match &m.landmarks["wrist"] {
            Probe::Ray { offset, radius, .. } => {
                assert!((offset - 0.01).abs() < 1e-12 && (radius - 0.03).abs() < 1e-12);
            }
            p => panic!("{p:?}"),
        }
    }

    #[test]
    fn more_placements_of_a_ray_average_and_one_only_some_bodies_have_is_dropped() {
        let ray = |also: Vec<(Feature, Real)>| Probe::Ray {
            part: Part::LeftLeg,
            anchor: Feature::Tip,
            offset: 0.09,
            dir: [0.0, 0.0, 1.0],
            radius: 0.02,
            also,
        };
        let both = |a: Vec<(Feature, Real)>, b: Vec<(Feature, Real)>| {
            let m = Convention::merge(
                &[
                    conv(vec![], vec![("ankle", ray(a))]),
                    conv(vec![], vec![("ankle", ray(b))]),
                ],
                "two",
            )
            .unwrap();
            match &m.landmarks["ankle"] {
                Probe::Ray { also, .. } => also.clone(),
                p => panic!("{p:?}"),
            }
        };
        let got = both(vec![(Feature::Ankle, 0.01)], vec![(Feature::Ankle, 0.03)]);
        assert_eq!(got.len(), 1);
        assert_eq!(got[0].0, Feature::Ankle);
        assert!((got[0].1 - 0.02).abs() < 1e-12);
        assert!(both(vec![(Feature::Ankle, 0.01)], vec![]).is_empty());
    }

    #[test]
    fn a_name_most_bodies_lack_is_dropped_and_nothing_merges_to_none() {
        let only = conv(
            vec![("waist", cut(0.1, [1.0, 0.0, 0.0], Feature::Tip))],
            vec![],
        );
        let empty = conv(vec![], vec![]);
        let m = Convention::merge(&[only.clone(), empty.clone(), empty], "x").unwrap();
        assert!(m.contours.is_empty());
        let m = Convention::merge(&[only.clone(), conv(vec![], vec![])], "x").unwrap();
        assert!(m.contours.contains_key("waist"), "half the bodies keep it");
        assert!(Convention::merge(&[], "x").is_none());
        assert_eq!(
            Convention::merge(std::slice::from_ref(&only), "x")
                .unwrap()
                .contours,
            only.contours
        );
    }
}
