//! Pose leaking into shape: a component whose coordinates follow how far a bone of the
//! examples was posed, rather than anything about their bodies (the thesis's open problem
//! 4.9.4). If normalization removed every pose, no component would correlate with the fitted
//! pose angles beyond chance.

use super::PcaModel;
use crate::geom::Real;
use std::collections::BTreeMap;

/// Smallest |Pearson r| ever reported: a component that follows a bone this closely carries
/// at least a third of its variance from the pose.
pub const LEAK_R: Real = 0.6;

/// Chance of any warning at all when no component follows any bone (family-wise).
pub const FAMILY_ALPHA: Real = 0.05;

/// The |r| that `tests` correlations over `n` examples reach by chance with probability at
/// most [`FAMILY_ALPHA`] together (Bonferroni over the tests, Fisher's z for each: `atanh r *
/// sqrt(n - 3)` is about standard normal when there is no relation), and at least [`LEAK_R`].
/// Every component is tried against every bone, hundreds of pairs, so a per-pair threshold
/// warns on noise: on 12 examples |r| = 0.6 is passed by chance one time in 27, about 14 of
/// the 371 pairs of the wide set's database (7 components, 53 bones), which warned of 42.
pub fn leak_threshold(n: usize, tests: usize) -> Real {
    if n < 4 || tests == 0 {
        return 1.0;
    }
    let q = (FAMILY_ALPHA / (2.0 * tests as Real)).min(0.49);
    let z = crate::stats::upper_quantile(q);
    (z / ((n - 3) as Real).sqrt()).tanh().max(LEAK_R)
}

/// Fewest examples with known pose angles for the check to say anything.
pub const MIN_EXAMPLES: usize = 8;

/// One component that follows a bone's pose.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PoseLeak {
    /// Component (0-based).
    pub component: usize,
    /// The bone.
    pub bone: String,
    /// Pearson correlation across the examples of the component's coordinate and the bone's
    /// fitted rotation angle.
    pub r: Real,
}

fn pearson(a: &[Real], b: &[Real]) -> Option<Real> {
    let n = a.len() as Real;
    let (ma, mb) = (a.iter().sum::<Real>() / n, b.iter().sum::<Real>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma).powi(2);
        sbb += (y - mb).powi(2);
    }
    (saa > 1e-18 && sbb > 1e-18).then(|| sab / (saa * sbb).sqrt())
}

/// The components of `pca` whose example coordinates correlate with a bone's fitted pose
/// angle beyond chance ([`leak_threshold`] over every component and bone tried):
/// `angles[j]` holds example `j`'s angles (degrees) by bone, `None` when unknown; only
/// examples with angles count, and at least [`MIN_EXAMPLES`] must have them. Strongest first.
pub fn pose_leaks(pca: &PcaModel, angles: &[Option<BTreeMap<String, Real>>]) -> Vec<PoseLeak> {
    let known: Vec<usize> = (0..pca.example_count().min(angles.len()))
        .filter(|&j| angles[j].is_some())
        .collect();
    if known.len() < MIN_EXAMPLES {
        return Vec::new();
    }
    let Some(first) = angles[known[0]].as_ref() else {
        return Vec::new();
    };
    let series: Vec<(&String, Vec<Real>)> = first
        .keys()
        .filter_map(|bone| {
            let a: Option<Vec<Real>> = known
                .iter()
                .map(|&j| angles[j].as_ref().and_then(|m| m.get(bone)).copied())
                .collect();
            Some((bone, a?))
        })
        .collect();
    let threshold = leak_threshold(known.len(), series.len() * pca.kept());
    let mut out = Vec::new();
    for c in 0..pca.kept() {
        let y: Vec<Real> = known.iter().map(|&j| pca.example_coords(j)[c]).collect();
        for (bone, a) in &series {
            if let Some(r) = pearson(&y, a).filter(|r| r.abs() >= threshold) {
                out.push(PoseLeak {
                    component: c,
                    bone: (*bone).clone(),
                    r,
                });
            }
        }
    }
    out.sort_by(|a, b| b.r.abs().total_cmp(&a.r.abs()));
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::Vec3;
    use crate::job::Job;
    use crate::pca::{Pca, PcaConfig, Rule};

    #[test]
    fn a_component_that_follows_a_pose_is_named_and_shape_is_not() {
        // Ten bodies of 4 vertices: the first vertex moves with the "arm" angle, the second
        // with a size uncorrelated with it (symmetric about the middle example, so its
        // covariance with the linear angle is exactly 0 and the components do not mix).
        let angles: Vec<Real> = (0..10).map(|j| j as Real * 3.0).collect();
        let size: Vec<Real> = [8.0, 2.0, 6.0, 0.0, 4.0, 4.0, 0.0, 6.0, 2.0, 8.0].to_vec();
        let bodies: Vec<Vec<Vec3>> = (0..10)
            .map(|j| {
                vec![
                    Vec3::new(angles[j] * 0.01, 0.0, 0.0),
                    Vec3::new(0.0, 1.0 + size[j] * 0.1, 0.0),
                    Vec3::new(0.0, 0.0, 1.0),
                    Vec3::new(1.0, 1.0, 1.0),
                ]
            })
            .collect();
        let refs: Vec<&[Vec3]> = bodies.iter().map(|b| b.as_slice()).collect();
        let cfg = PcaConfig {
            rule: Rule::Count { count: 2 },
            ..Default::default()
        };
        let pca = Pca::fit(&refs, &cfg, &Job::silent()).unwrap();
        let per: Vec<Option<BTreeMap<String, Real>>> = angles
            .iter()
            .map(|a| Some(BTreeMap::from([("upperarm_l".to_string(), *a)])))
            .collect();
        let leaks = pose_leaks(&pca, &per);
        assert_eq!(leaks.len(), 1, "{leaks:?}");
        assert_eq!(leaks[0].bone, "upperarm_l");
        assert!(leaks[0].r.abs() > 0.99);
        // Too few examples with angles: nothing is said.
        let few: Vec<_> = per
            .iter()
            .enumerate()
            .map(|(j, a)| a.clone().filter(|_| j < 5))
            .collect();
        assert!(pose_leaks(&pca, &few).is_empty());
    }

    #[test]
    fn noise_over_many_bones_raises_no_warning_and_the_bar_falls_with_more_examples() {
        // 12 bodies, 3 components, 60 bones of angles with no relation to anything: by the old
        // per-pair bar of 0.6 some of the 180 pairs pass by chance.
        let mut state = 7u64;
        let mut noise = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as Real / (1u64 << 53) as Real - 0.5
        };
        let bodies: Vec<Vec<Vec3>> = (0..12)
            .map(|_| {
                (0..6)
                    .map(|_| Vec3::new(noise(), noise(), noise()))
                    .collect()
            })
            .collect();
        let refs: Vec<&[Vec3]> = bodies.iter().map(|b| b.as_slice()).collect();
        let cfg = PcaConfig {
            rule: Rule::Count { count: 3 },
            ..Default::default()
        };
        let pca = Pca::fit(&refs, &cfg, &Job::silent()).unwrap();
        let per: Vec<Option<BTreeMap<String, Real>>> = (0..12)
            .map(|_| {
                Some(
                    (0..60)
                        .map(|b| (format!("bone_{b:02}"), noise() * 40.0))
                        .collect(),
                )
            })
            .collect();
        let strongest = (0..3)
            .flat_map(|c| {
                let y: Vec<Real> = (0..12).map(|j| pca.example_coords(j)[c]).collect();
                let per = &per;
                (0..60).filter_map(move |b| {
                    let a: Vec<Real> = (0..12)
                        .map(|j| per[j].as_ref().unwrap()[&format!("bone_{b:02}")])
                        .collect();
                    pearson(&y, &a)
                })
            })
            .map(Real::abs)
            .fold(0.0, Real::max);
        assert!(
            strongest >= LEAK_R,
            "the noise should pass the per-pair bar: {strongest}"
        );
        assert!(
            pose_leaks(&pca, &per).is_empty(),
            "{:?}",
            pose_leaks(&pca, &per)
        );
        // The bar: 0.86 for 12 examples and 180 pairs, lower with more examples, never under
        // LEAK_R.
        let t12 = leak_threshold(12, 180);
        assert!((0.8..0.9).contains(&t12), "{t12}");
        assert!(leak_threshold(24, 180) < t12);
        assert_eq!(leak_threshold(10_000, 180), LEAK_R);
    }
}
