//! The blend regions of an unposed body (armpits, groin, elbows, knees, the spine's joints)
//! re-shaped after the reference's own rest shape there.
//!
//! Inverse skinning ([`super::unpose`]) is exact only where one bone carries a vertex: there the
//! vertex moved rigidly with its bone and moves back the same way. Where bones blend, linear
//! blend skinning had bunched or stretched the mesh when the example was posed, and undoing the
//! blend does not restore the rest shape: on the MakeHuman bodies an armpit edge came back at
//! 8 mm against 15 mm in the truth, and the reference's walk then crushed it 4x harder than on
//! the reference. So the single-bone vertices keep their unposed positions, and the blended
//! ones are solved as-similar-as-possible to the reference's rest mesh (each vertex ring
//! rotated and uniformly scaled), with only a weak pull to where inverse skinning put them.

use super::relax::{Graph, Solver, local_rotations};
use crate::geom::{Mat3, Real, Vec3};
use crate::rig::Rig;
use rayon::prelude::*;

/// Settings of [`relax`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BlendConfig {
    /// Off: the unposed body is kept as inverse skinning gives it.
    pub enabled: bool,
    /// A vertex whose largest skin weight is at least this is carried by one bone and kept.
    pub single_bone_weight: Real,
    /// Pull of a blended vertex to its unposed position, relative to the shape term's 1.
    pub pull: Real,
    /// Alternations of the local step (ring similarities) and the global solve.
    pub iterations: usize,
}

impl Default for BlendConfig {
    fn default() -> Self {
        // Measured on the 24 MakeHuman bodies (BENCHMARKS.md, `## Normalizer`): 0.95 / 0.03 keeps
        // the rest shape (surface distance to the truth 12.2 mm against 11.9 unrelaxed) and
        // brings the walk's worst edge over 64 random bodies from 2.3x to 1.22x the reference's.
        BlendConfig {
            enabled: true,
            single_bone_weight: 0.95,
            pull: 0.03,
            iterations: 8,
        }
    }
}

/// Weight with which a kept (single-bone) vertex holds its position: large against the shape
/// term, so it acts as a boundary condition while the system stays well conditioned.
const KEPT: Real = 1e3;

/// Re-shapes the blended vertices of `rest` (an unposed body in the reference's topology)
/// after `reference_rest` (the reference's mesh in its rest pose), in place.
pub fn relax(
    rig: &Rig,
    reference_rest: &[Vec3],
    edges: &[(u32, u32)],
    rest: &mut [Vec3],
    cfg: &BlendConfig,
) {
    let n = rest.len();
    if !cfg.enabled || n == 0 || reference_rest.len() != n {
        return;
    }
    let g = Graph::new(n, edges);
    let pull: Vec<Real> = (0..n)
        .map(|v| {
            let (_, ws) = rig.skin.influences(v);
            let most = ws.iter().copied().fold(0.0, Real::max);
            if most >= cfg.single_bone_weight {
                KEPT
            } else {
                cfg.pull
            }
        })
        .collect();
    if pull.iter().all(|&w| w == KEPT) {
        return;
    }
    let unposed = rest.to_vec();
    let stiff = vec![1.0; n];
    let mut solver = Solver::new();
    for _ in 0..cfg.iterations {
        let sims = similarities(&g, reference_rest, rest);
        if !solver.solve(
            &g,
            reference_rest,
            &sims,
            1.0,
            &stiff,
            &pull,
            &unposed,
            rest,
        ) {
            // A failed factorization leaves `rest` as it was: the unposed body, or the last
            // solved state, both valid bodies.
            return;
        }
    }
}

/// Per vertex, the rotation times uniform scale that best maps its reference ring onto its
/// current ring (the rotation from the ARAP local step, then the least-squares scale).
fn similarities(g: &Graph, reference: &[Vec3], cur: &[Vec3]) -> Vec<Mat3> {
    let rots = local_rotations(g, reference, cur);
    (0..g.len())
        .into_par_iter()
        .map(|i| {
            let (mut num, mut den) = (0.0, 0.0);
            for &j in g.of(i) {
                let j = j as usize;
                let e = rots[i] * (reference[i] - reference[j]);
                num += e.dot(&(cur[i] - cur[j]));
                den += e.norm_squared();
            }
            let s = if den > 0.0 && num > 0.0 {
                num / den
            } else {
                1.0
            };
            rots[i] * s
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::Mat4;
    use crate::rig::{Bone, Skeleton, SkinWeights, Transform};

    /// A strip of 11 x 3 vertices along x, triangulated; two bones, vertices below x = 0.35
    /// on the first, above 0.65 on the second, blended between.
    fn strip() -> (Rig, Vec<Vec3>, Vec<(u32, u32)>) {
        let bone = |n: &str, p: Option<usize>, x: f64| Bone {
            name: n.into(),
            parent: p,
            rest: Transform::from_translation(Vec3::new(x, 0.0, 0.0)),
        };
        let sk = Skeleton::new(
            vec![bone("a", None, 0.0), bone("b", Some(0), 0.5)],
            Mat4::identity(),
            None,
        )
        .unwrap();
        let mut pos = Vec::new();
        let mut rows = Vec::new();
        for j in 0..3 {
            for i in 0..11 {
                let x = i as f64 * 0.1;
                pos.push(Vec3::new(x, j as f64 * 0.1, 0.02 * (x * 7.0).sin()));
                let t = ((x - 0.35) / 0.3).clamp(0.0, 1.0);
                rows.push(vec![(0u16, 1.0 - t), (1u16, t)]);
            }
        }
        let mut edges = Vec::new();
        for j in 0..3u32 {
            for i in 0..11u32 {
                let v = j * 11 + i;
                if i < 10 {
                    edges.push((v, v + 1));
                }
                if j < 2 {
                    edges.push((v, v + 11));
                    if i < 10 {
                        edges.push((v, v + 12));
                    }
                }
            }
        }
        let (skin, _) = SkinWeights::from_influences(rows);
        (Rig::new(sk, skin).unwrap(), pos, edges)
    }

    #[test]
    fn blended_vertices_take_the_reference_shape_and_single_bone_ones_stay() {
        let (rig, reference, edges) = strip();
        // The body: the reference 1.2x larger, its blend region bunched towards x = 0.6 (as
        // inverse skinning leaves an armpit).
        let body: Vec<Vec3> = reference.iter().map(|p| p * 1.2).collect();
        let mut bunched = body.clone();
        for p in &mut bunched {
            if p.x > 0.35 * 1.2 + 1e-9 && p.x < 0.65 * 1.2 - 1e-9 {
                p.x += (0.6 - p.x) * 0.6;
            }
        }
        let err = |x: &[Vec3]| {
            x.iter()
                .zip(&body)
                .map(|(a, b)| (a - b).norm())
                .fold(0.0, f64::max)
        };
        let before = err(&bunched);
        let mut out = bunched.clone();
        relax(&rig, &reference, &edges, &mut out, &BlendConfig::default());
        let after = err(&out);
        assert!(before > 0.05, "{before}");
        assert!(after < 0.05 * before, "{before} -> {after}");
        for (v, (a, b)) in out.iter().zip(&bunched).enumerate() {
            let x = reference[v].x;
            if !(0.35..=0.65).contains(&x) {
                assert!((a - b).norm() < 1e-3, "vertex {v} moved {}", (a - b).norm());
            }
        }
        // Off: nothing moves.
        let mut off = bunched.clone();
        let cfg = BlendConfig {
            enabled: false,
            ..Default::default()
        };
        relax(&rig, &reference, &edges, &mut off, &cfg);
        assert_eq!(off, bunched);
    }
}
