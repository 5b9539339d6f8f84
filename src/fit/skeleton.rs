//! Skeleton fitting (thesis 3.2.1): bone by bone, top-down from the root, Powell's method over
//! the bone's rotation and stretch (and the root's translation and overall scale), minimizing
//! the landmark error E_b (eq. 3.9) with the mesh following by skinning.
//!
//! "The landmarks influenced by a bone" are taken as every marker whose vertices are skinned to
//! the bone or to one of its descendants: exactly the markers the bone's rotation moves. A bone
//! with no markers of its own is therefore fitted to its descendants' (as the thesis asks), and
//! bones with no markers below them (fingers, the jaw) keep their rest pose. A small penalty on
//! rotation angle and log-stretch settles the directions the markers leave free (the twist of a
//! limb about its own axis), so every bone problem has a unique minimum.

use super::markers::Marker;
use super::powell::{self, PowellConfig};
use crate::error::Result;
use crate::geom::{Mat4, Quat, Real, Vec3, euler_xyz};
use crate::job::Job;
use crate::rig::{Pose, PosedSkeleton, Rig};
use nalgebra as na;

/// Settings of the skeleton fit.
#[derive(Debug, Clone, Copy)]
pub struct SkeletonFitConfig {
    /// Most top-down sweeps over the skeleton.
    pub sweeps: usize,
    /// Stop when the mean marker error (m) is below this.
    pub tolerance: Real,
    /// Stop when a sweep improves the mean error by less than this fraction.
    pub min_improvement: Real,
    /// Penalty per squared radian of a bone's rotation away from its starting pose.
    pub rotation_penalty: Real,
    /// Extra penalty per squared radian of a bone's twist about its own axis (not the root's).
    /// Markers on a limb's axis (contour centroids, the head top) leave the twist free, and
    /// a bare rotation penalty is too weak to stop Powell's line searches wandering along
    /// that flat valley (a neck turned by 145 degrees was seen); example bodies are posed by
    /// swinging and bending their limbs, rarely by twisting them.
    pub twist_penalty: Real,
    /// Penalty per squared log-stretch.
    pub stretch_penalty: Real,
    /// Largest stretch factor (and smallest, as its inverse) a bone may take.
    pub max_stretch: Real,
    /// Fit each bone's stretch (thesis eqs. 3.15-3.16). Off, the bones keep the stretch they
    /// start with and only turn (the root also moves and scales).
    pub fit_stretch: bool,
    /// Weight, in a bone's error, of markers that only its descendants' vertices carry (its
    /// own markers weigh 1): descendants still steer a bone, but cannot drag its pivot away.
    pub descendant_weight: Real,
    /// Weight of non-core markers in the root's error: the root (the only bone that
    /// translates) is placed by the torso, not by a raised arm.
    pub root_other_weight: Real,
    /// Line search and sweep settings of Powell's method.
    pub powell: PowellConfig,
}

impl Default for SkeletonFitConfig {
    fn default() -> Self {
        SkeletonFitConfig {
            sweeps: 6,
            tolerance: 1e-4,
            min_improvement: 0.01,
            rotation_penalty: 2e-3,
            twist_penalty: 2e-2,
            stretch_penalty: 2e-3,
            max_stretch: 1.6,
            fit_stretch: true,
            descendant_weight: 0.3,
            root_other_weight: 0.1,
            powell: PowellConfig {
                max_iterations: 12,
                ftol: 1e-5,
                fabs: 1e-9,
                line_tol: 1e-3,
            },
        }
    }
}

/// Result of the skeleton fit.
#[derive(Debug, Clone)]
pub struct SkeletonFit {
    /// The fitted pose.
    pub pose: Pose,
    /// Mean marker error (m) before the first sweep and after each sweep.
    pub errors: Vec<Real>,
    /// Error evaluations spent.
    pub evaluations: usize,
}

struct Fitter<'a> {
    rig: &'a Rig,
    rest: &'a [Vec3],
    markers: &'a [Marker],
    /// For each bone, the markers it moves and their weight in its error.
    moved_by: Vec<Vec<(usize, Real)>>,
    cfg: SkeletonFitConfig,
}

impl Fitter<'_> {
    fn error_of(&self, which: &[(usize, Real)], skin: &[Mat4]) -> Real {
        which
            .iter()
            .map(|&(i, w)| {
                let m = &self.markers[i];
                charbonnier((m.skinned(self.rig, self.rest, skin) - m.target).norm_squared())
                    * m.weight
                    * w
            })
            .sum()
    }

    fn mean_error(&self, posed: &PosedSkeleton) -> Real {
        let all: Vec<(usize, Real)> = (0..self.markers.len()).map(|i| (i, 1.0)).collect();
        let wsum: Real = self.markers.iter().map(|m| m.weight).sum();
        self.error_of(&all, &posed.skin) / wsum.max(1e-12)
    }

    /// Fits bone `b` in place; returns evaluations used.
    fn fit_bone(&self, b: usize, pose: &mut Pose, posed: &mut PosedSkeleton) -> usize {
        let sk = &self.rig.skeleton;
        let which = &self.moved_by[b];
        let is_root = sk.bones()[b].parent.is_none();
        let base = pose.bones[b];
        let max_ls = self.cfg.max_stretch.ln();
        let mut trial = pose.clone();
        let mut scratch = posed.clone();
        let apply = |p: &[f64], trial: &mut Pose| {
            let (rot, ls, t) = if is_root {
                (&p[3..6], p[6], Some(Vec3::new(p[0], p[1], p[2])))
            } else {
                (&p[0..3], p.get(3).copied().unwrap_or(0.0), None)
            };
            let r = Quat::from_rotation_matrix(&na::Rotation3::from_matrix_unchecked(euler_xyz(
                rot[0], rot[1], rot[2],
            )));
            let bp = &mut trial.bones[b];
            bp.rotation = r * base.rotation;
            if let Some(t) = t {
                bp.translation = base.translation + t;
                bp.scale = base.scale * ls.exp();
            } else {
                bp.stretch = base.stretch * ls.exp();
            }
        };
        // The bone's axis in its parent's frame, where the trial rotation applies.
        let axis = base.rotation * sk.axes()[b];
        let n = match (is_root, self.cfg.fit_stretch) {
            (true, _) => 7,
            (false, true) => 4,
            (false, false) => 3,
        };
        let mut f = |p: &[f64]| {
            apply(p, &mut trial);
            sk.repose(&trial, b, &mut scratch);
            let (rot, ls) = if is_root {
                (&p[3..6], p[6])
            } else {
                (&p[0..3], p.get(3).copied().unwrap_or(0.0))
            };
            let r2 = rot.iter().map(|x| x * x).sum::<f64>();
            let twist = if is_root {
                0.0
            } else {
                let q = Quat::from_rotation_matrix(&na::Rotation3::from_matrix_unchecked(
                    euler_xyz(rot[0], rot[1], rot[2]),
                ));
                2.0 * q.imag().dot(&axis).atan2(q.w)
            };
            let over = (ls.abs() - max_ls).max(0.0);
            self.error_of(which, &scratch.skin)
                + self.cfg.rotation_penalty * r2
                + self.cfg.twist_penalty * twist * twist
                + self.cfg.stretch_penalty * ls * ls
                + 1e3 * over * over
        };
        let mut steps: Vec<f64> = if is_root {
            vec![0.05, 0.05, 0.05, 0.2, 0.2, 0.2, 0.05]
        } else {
            vec![0.2, 0.2, 0.2, 0.05]
        };
        steps.truncate(n);
        let m = powell::minimize(&mut f, &vec![0.0; n], &steps, &self.cfg.powell);
        apply(&m.x, pose);
        sk.repose(pose, b, posed);
        m.evaluations
    }
}

/// Fits `rig` (bind-space vertex positions `rest`) to the markers' targets, starting at `init`.
///
/// # Errors
/// [`crate::Error::Cancelled`] when the job is cancelled between bones.
///
/// # Performance
/// Each error evaluation re-poses only the subtree being fitted and skins only its markers'
/// vertices: about 10-30 µs; a whole fit of the 53-bone MakeHuman rig takes a few tenths of a
/// second on one core.
pub fn fit(
    rig: &Rig,
    rest: &[Vec3],
    markers: &[Marker],
    init: &Pose,
    cfg: &SkeletonFitConfig,
    job: &Job,
) -> Result<SkeletonFit> {
    let sk = &rig.skeleton;
    let nb = sk.bone_count();
    // Bones that move each marker: the skinning bones of its vertices (its own bones) and all
    // their ancestors.
    let any_core = markers.iter().any(|m| m.core);
    let mut moved_by = vec![Vec::new(); nb];
    for (mi, m) in markers.iter().enumerate() {
        let mut own = vec![false; nb];
        let mut moved = vec![false; nb];
        for &(v, _) in &m.verts {
            for &j in rig.skin.influences(v as usize).0 {
                own[j as usize] = true;
                let mut k = Some(j as usize);
                while let Some(b) = k {
                    if moved[b] {
                        break;
                    }
                    moved[b] = true;
                    k = sk.bones()[b].parent;
                }
            }
        }
        for b in 0..nb {
            if !moved[b] {
                continue;
            }
            let w = if sk.bones()[b].parent.is_none() && any_core {
                if m.core { 1.0 } else { cfg.root_other_weight }
            } else if own[b] {
                1.0
            } else {
                cfg.descendant_weight
            };
            moved_by[b].push((mi, w));
        }
    }
    let fitter = Fitter {
        rig,
        rest,
        markers,
        moved_by,
        cfg: *cfg,
    };
    let mut pose = init.clone();
    let mut posed = sk.posed(&pose);
    let mut errors = vec![fitter.mean_error(&posed)];
    let mut evaluations = 0;
    for _ in 0..cfg.sweeps {
        for &b in sk.order() {
            if fitter.moved_by[b].is_empty() {
                continue;
            }
            job.check()?;
            evaluations += fitter.fit_bone(b, &mut pose, &mut posed);
        }
        let e = fitter.mean_error(&posed);
        let prev = *errors.last().unwrap_or(&e);
        errors.push(e);
        if e < cfg.tolerance || prev - e < cfg.min_improvement * prev {
            break;
        }
    }
    Ok(SkeletonFit {
        pose,
        errors,
        evaluations,
    })
}

/// Smoothing length of the marker distance (m): `sqrt(d^2 + eps^2) - eps` is the thesis's
/// distance (eq. 3.9) beyond a millimetre and smooth at zero, where a bare distance has a kink
/// that stalls Powell's line searches once a marker is matched.
const SMOOTHING: Real = 1e-3;

fn charbonnier(d2: Real) -> Real {
    (d2 + SMOOTHING * SMOOTHING).sqrt() - SMOOTHING
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rig::{Bone, Skeleton, SkinWeights, Transform};

    /// A two-bone arm with vertices along it, each fully weighted to its nearest bone.
    fn arm() -> (Rig, Vec<Vec3>) {
        let bone = |n: &str, p: Option<usize>, x: f64| Bone {
            name: n.into(),
            parent: p,
            rest: Transform::from_translation(Vec3::new(x, 0.0, 0.0)),
        };
        let sk = Skeleton::new(
            vec![
                bone("root", None, 0.0),
                bone("upper", Some(0), 0.0),
                bone("lower", Some(1), 1.0),
            ],
            Mat4::identity(),
            None,
        )
        .unwrap();
        let mut rest: Vec<Vec3> = (0..=20)
            .map(|i| Vec3::new(i as f64 * 0.1, 0.05, 0.0))
            .collect();
        // A "torso": root vertices off the arm's axis, so the root's markers span 3D.
        rest.push(Vec3::new(0.1, -0.15, 0.1));
        rest.push(Vec3::new(0.05, 0.2, -0.1));
        let bone_of = |i: usize, p: &Vec3| {
            if i > 20 || p.x < 0.25 {
                0
            } else if p.x < 1.0 {
                1
            } else {
                2
            }
        };
        let rows: Vec<Vec<(u16, f64)>> = rest
            .iter()
            .enumerate()
            .map(|(i, p)| vec![(bone_of(i, p), 1.0)])
            .collect();
        let (skin, _) = SkinWeights::from_influences(rows);
        (Rig::new(sk, skin).unwrap(), rest)
    }

    #[test]
    fn recovers_a_bent_and_stretched_arm() {
        let (rig, rest) = arm();
        let mut truth = Pose::rest(&rig.skeleton);
        truth.rotate(1, &Quat::from_axis_angle(&Vec3::z_axis(), 0.4));
        truth.rotate(2, &Quat::from_axis_angle(&Vec3::z_axis(), 0.6));
        truth.stretch(1, 1.2);
        truth.translate(0, &Vec3::new(0.1, -0.2, 0.05));
        truth.rotate(0, &Quat::from_axis_angle(&Vec3::y_axis(), 0.1));
        let posed = rig.deform(&rest, &truth);
        let markers: Vec<Marker> = [0usize, 2, 21, 22, 5, 10, 15, 20]
            .iter()
            .map(|&v| Marker {
                name: format!("v{v}"),
                verts: vec![(v as u32, 1.0)],
                target: posed[v],
                weight: 1.0,
                core: !(3..=20).contains(&v),
            })
            .collect();
        for (dw, sweeps) in [(0.0, 8), (0.3, 20)] {
            let cfg = SkeletonFitConfig {
                descendant_weight: dw,
                sweeps,
                min_improvement: 1e-3,
                ..Default::default()
            };
            let fit = fit(
                &rig,
                &rest,
                &markers,
                &Pose::rest(&rig.skeleton),
                &cfg,
                &Job::silent(),
            )
            .unwrap();
            let got = rig.deform(&rest, &fit.pose);
            let worst = got
                .iter()
                .zip(&posed)
                .map(|(a, b)| (a - b).norm())
                .fold(0.0, f64::max);
            eprintln!("descendant weight {dw}: errors {:?}", fit.errors);
            assert!(
                worst < 1e-2 && fit.errors.last().unwrap() < &3e-3,
                "descendant weight {dw}: worst vertex error {worst} m, errors {:?}",
                fit.errors
            );
        }
    }
}
