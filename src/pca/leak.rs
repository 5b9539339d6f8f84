//! Pose leaking into shape: a component whose coordinates follow how far a bone of the
//! examples was posed, rather than anything about their bodies (the thesis's open problem
//! 4.9.4). If normalization removed every pose, no component would correlate with the fitted
//! pose angles beyond chance.

use super::PcaModel;
use crate::geom::Real;
use std::collections::BTreeMap;

/// Smallest |Pearson r| reported: with 24 examples, |r| >= 0.6 has a two-sided p below 0.002
/// for data with no relation.
pub const LEAK_R: Real = 0.6;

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

/// The components of `pca` whose example coordinates correlate (|r| >= [`LEAK_R`]) with a
/// bone's fitted pose angle: `angles[j]` holds example `j`'s angles (degrees) by bone, `None`
/// when unknown; only examples with angles count, and at least [`MIN_EXAMPLES`] must have them.
/// Strongest first.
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
    let mut out = Vec::new();
    for bone in first.keys() {
        let a: Option<Vec<Real>> = known
            .iter()
            .map(|&j| angles[j].as_ref().and_then(|m| m.get(bone)).copied())
            .collect();
        let Some(a) = a else { continue };
        for c in 0..pca.kept() {
            let y: Vec<Real> = known.iter().map(|&j| pca.example_coords(j)[c]).collect();
            if let Some(r) = pearson(&y, &a).filter(|r| r.abs() >= LEAK_R) {
                out.push(PoseLeak {
                    component: c,
                    bone: bone.clone(),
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
}
