//! The pose of every bone at once, by damped Gauss-Newton (Levenberg-Marquardt), for the pose
//! refinement ([`super::refine`]).
//!
//! The skeleton fit ([`super::skeleton`]) fits one bone at a time with Powell's method, top
//! down, as the thesis does: right for a first pose from a few landmarks, but a coordinate
//! descent over 53 coupled bones. Against the whole fitted surface it had not settled after its
//! 8 sweeps: with the exact correspondence (the pose series in the reference's own topology),
//! one body's six poses came back 2.62 mm apart on average, and 1.77 mm once Powell was given
//! 30 sweeps (1.3 s a body). Solving all bones together reaches that minimum in a few
//! iterations, because the Jacobian of linear blend skinning is known in closed form: a small
//! rotation `d` of bone `b` about its head `p_b` moves a vertex's part carried by `b`'s subtree,
//! `y`, by `d x (y - p_b)`.
//!
//! The objective is the skeleton fit's own (each marker's smoothed distance, eq. 3.9, times its
//! weight), minimized by reweighted least squares; bones keep their stretch unless
//! [`SolveConfig::stretch_legs`] fits the legs' (a log-stretch of bone `b`, axis `a`, moves
//! its own part by `a (a . (y - p_b))` and its descendants' by the same at its child's head);
//! the roots also move and scale. Like Powell's per-step penalties, the damping only limits each step. A
//! prior holds the midline bones near the starting (landmark) pose
//! ([`SolveConfig::prior_axial`] says why).

mod priors;

pub use priors::bone_priors;

use super::markers::Marker;
use crate::geom::{Mat3, Quat, Real, Vec3, transform_point};
use crate::rig::{Pose, Rig};
use nalgebra as na;
use rayon::prelude::*;

/// Settings of [`solve`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolveConfig {
    /// Most Gauss-Newton iterations.
    pub iterations: usize,
    /// Stop once an iteration lowers the objective by less than this fraction.
    pub min_improvement: Real,
    /// Weight of each limb bone's turn away from the starting pose (objective units per
    /// squared radian): 0 lets the surface alone decide.
    pub prior: Real,
    /// The same for the bones on the body's midline (pelvis, spine, neck, head). The best rigid
    /// fit of the reference's head or chest onto another body's depends on that body's shape
    /// (a longer chin, a deeper chest tilt it), so a surface-only refit leaves each body's
    /// trunk in its own posture: on MakeHuman, 18.3 mm from the bodies' own rest against 15.2
    /// for the landmarks' pose (head 17.6 against 10.4). Held near the landmarks' pose, the
    /// trunk keeps 15.3 while the limbs still settle (pose series spread 1.28 mm against 1.32
    /// free); 10, 30 and 100 give the same within 0.2 mm.
    pub prior_axial: Real,
    /// The same for the knees ([`solve`]'s `knees`), off by default. On a body whose legs are
    /// short for its size the reference's leg, kept its length, meets them only by bending,
    /// more as the knee bends (1.6 times the true bend on the wide set's child), and the
    /// unposed leg's length then follows the pose. Held near the landmarks' bend (30) the wide
    /// made series gains (3.44 -> 2.64 mm), but where the knee landmarks follow another
    /// topology's convention the full reference onto low examples loses (BENCHMARKS.md,
    /// `PRIOR_KNEE`).
    pub prior_knee: Real,
    /// Fit the legs' stretch too (the knees' bones of [`solve`] and their parents, thighs and
    /// calves; [`solve`] says why): one factor a leg by default (`populace normalize --legs
    /// stretch`), thigh and calf each (`stretch-each`), or kept as the skeleton fit made them
    /// (`kept`). On the wide made series with landmarks of one convention one a leg takes the
    /// spread 2.99 -> 2.32 mm (low reference onto full) and 3.42 -> 2.48 (full onto low), and
    /// bodies come closer to their own rest (15.3 -> 13.8 mm); where the knee landmarks follow
    /// another topology's convention the fitted leg follows them (3.20 -> 3.43). Only the joint
    /// refit ([`super::refine::RefineConfig`]'s `joint`) reads it: Powell's keeps the legs.
    pub stretch_legs: LegStretch,
}

/// Which stretches of the legs [`solve`] fits ([`SolveConfig::stretch_legs`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LegStretch {
    /// None: every stretch is kept as the starting pose has it.
    Kept,
    /// The thigh's and the calf's each.
    EachBone,
    /// One per leg, thigh and calf together.
    WholeLeg,
}

impl LegStretch {
    /// Every setting with its name on the command line and in scripts.
    pub const NAMES: [(&'static str, LegStretch); 3] = [
        ("kept", LegStretch::Kept),
        ("stretch", LegStretch::WholeLeg),
        ("stretch-each", LegStretch::EachBone),
    ];

    /// The setting named `name` ([`Self::NAMES`]).
    pub fn from_name(name: &str) -> Option<LegStretch> {
        Self::NAMES
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, l)| *l)
    }

    /// Its name ([`Self::NAMES`]).
    pub fn name(self) -> &'static str {
        Self::NAMES
            .iter()
            .find(|(_, l)| *l == self)
            .map_or("kept", |(n, _)| n)
    }
}

impl Default for SolveConfig {
    fn default() -> Self {
        SolveConfig {
            iterations: 30,
            min_improvement: 1e-5,
            prior: 0.0,
            prior_axial: 30.0,
            prior_knee: 0.0,
            stretch_legs: LegStretch::WholeLeg,
        }
    }
}

/// Markers per parallel piece of the normal equations.
const CHUNK: usize = 128;

/// Smoothing length of the marker distance (m), as in the skeleton fit.
const SMOOTHING: Real = 1e-3;

/// Each bone and its ancestors, the bone first.
fn chains(rig: &Rig) -> Vec<Vec<usize>> {
    let bones = rig.skeleton.bones();
    (0..bones.len())
        .map(|b| {
            let mut c = vec![b];
            while let Some(p) = bones[*c.last().unwrap_or(&b)].parent {
                c.push(p);
            }
            c
        })
        .collect()
}

fn rotation_of(m: &na::Matrix4<Real>) -> Mat3 {
    let mut r: Mat3 = m.fixed_view::<3, 3>(0, 0).into_owned();
    for mut c in r.column_iter_mut() {
        let n = c.norm();
        if n > 0.0 {
            c /= n;
        }
    }
    r
}

fn skew(u: &Vec3) -> Mat3 {
    Mat3::new(0.0, -u.z, u.y, u.z, 0.0, -u.x, -u.y, u.x, 0.0)
}

/// The objective: every marker's smoothed distance times its weight, and the prior on each
/// bone's turn from `anchor`.
fn evaluate(
    rig: &Rig,
    rest: &[Vec3],
    markers: &[Marker],
    pose: &Pose,
    anchor: &Pose,
    prior: &[Real],
) -> Real {
    let posed = rig.skeleton.posed(pose);
    // Summed in marker order, so that a normalization is the same on any number of threads.
    let terms: Vec<Real> = markers
        .par_iter()
        .map(|m| {
            let x = m.skinned(rig, rest, &posed.skin);
            let d2 = (x - m.target).norm_squared();
            m.weight * ((d2 + SMOOTHING * SMOOTHING).sqrt() - SMOOTHING)
        })
        .collect();
    terms.iter().sum::<Real>() + priors::energy(anchor, pose, prior)
}

/// `start` refined so that `rig` (bind-space `rest`) best meets `markers`, every bone turning
/// together, stretches kept; `knees` are the bones [`SolveConfig::prior_knee`] holds.
///
/// With [`SolveConfig::stretch_legs`] the thighs' and calves' stretches are fitted too. The
/// reference's leg, scaled with the body, is longer than a short-legged body's; kept its
/// length, it meets the fitted surface only by bending the knee (on the wide set's child 13.5
/// degrees at rest, 43 at a true 19), and since unposing straightens what was bent, the
/// unposed leg's length follows the pose. Stretched, the leg takes the surface's length at
/// any bend and unposing still turns each part back rigidly, about joints that are where the
/// body's are.
pub fn solve(
    rig: &Rig,
    rest: &[Vec3],
    markers: &[Marker],
    start: &Pose,
    knees: &[usize],
    cfg: &SolveConfig,
) -> Pose {
    let prior = bone_priors(rig, cfg, knees);
    let sk = &rig.skeleton;
    let nb = sk.bone_count();
    let roots: Vec<usize> = (0..nb)
        .filter(|&b| sk.bones()[b].parent.is_none())
        .collect();
    // Unknowns: a world rotation per bone, then per root a translation and a log-scale, then
    // a log-stretch per stretched bone.
    let stretched = legs(rig, knees, cfg.stretch_legs);
    let first_stretch = 3 * nb + 4 * roots.len();
    let n = first_stretch + stretched.iter().map(|s| s.1 + 1).max().unwrap_or(0);
    let mut stretch_slot = vec![None; nb];
    for &(b, i) in &stretched {
        stretch_slot[b] = Some(first_stretch + i);
    }
    let root_slot = |r: usize| 3 * nb + 4 * roots.iter().position(|&x| x == r).unwrap_or(0);
    let chain = chains(rig);
    let mut pose = start.clone();
    let mut energy = evaluate(rig, rest, markers, &pose, start, &prior);
    let mut mu = 1e-3;
    for _ in 0..cfg.iterations {
        let posed = sk.posed(&pose);
        let heads = posed.heads();
        // Each bone's axis in the world, along which its stretch moves its part and children.
        let axis: Vec<Vec3> = (0..nb)
            .map(|b| (rotation_of(&posed.world[b]) * sk.axes()[b]).normalize())
            .collect();
        // Normal equations, accumulated marker by marker in fixed chunks summed in order (the
        // same result on any number of threads).
        let parts: Vec<(na::DMatrix<Real>, na::DVector<Real>)> = markers
            .par_chunks(CHUNK)
            .map(|chunk| {
                chunk.iter().fold(
                    (
                        na::DMatrix::<Real>::zeros(n, n),
                        na::DVector::<Real>::zeros(n),
                    ),
                    |(mut h, mut g), m| {
                        // u[b]: the marker's part carried by b's subtree, about b's head.
                        let mut u: Vec<(usize, Vec3)> = Vec::new();
                        // e[s]: the marker's motion per unit log-stretch of slot s's bone.
                        let mut e: Vec<(usize, Vec3)> = Vec::new();
                        let mut x = Vec3::zeros();
                        for &(v, w) in &m.verts {
                            let (js, ws) = rig.skin.influences(v as usize);
                            for (&j, &wj) in js.iter().zip(ws) {
                                let y = transform_point(&posed.skin[j as usize], &rest[v as usize]);
                                let k = wj * w;
                                x += y * k;
                                let cj = &chain[j as usize];
                                for (i, &b) in cj.iter().enumerate() {
                                    let d = (y - heads[b]) * k;
                                    match u.iter_mut().find(|e| e.0 == b) {
                                        Some(e) => e.1 += d,
                                        None => u.push((b, d)),
                                    }
                                    let Some(s) = stretch_slot[b] else {
                                        continue;
                                    };
                                    // Its own part scales along the axis about the head; a
                                    // descendant's moves with the head of b's child.
                                    let lever = if i == 0 { y } else { heads[cj[i - 1]] };
                                    let a = axis[b];
                                    let d = a * (a.dot(&(lever - heads[b])) * k);
                                    match e.iter_mut().find(|q| q.0 == s) {
                                        Some(q) => q.1 += d,
                                        None => e.push((s, d)),
                                    }
                                }
                            }
                        }
                        let r = x - m.target;
                        let c =
                            m.weight / (2.0 * (r.norm_squared() + SMOOTHING * SMOOTHING).sqrt());
                        // Jacobian blocks (3 x k): rotations -skew(u), root translation I,
                        // root log-scale (x - p_root) restricted to the root's subtree (= u_root).
                        let mut blocks: Vec<(usize, na::Matrix3xX<Real>)> = Vec::new();
                        for (b, ub) in &u {
                            blocks.push((
                                3 * b,
                                na::Matrix3xX::from_column_slice((-skew(ub)).as_slice()),
                            ));
                            if sk.bones()[*b].parent.is_none() {
                                let s = root_slot(*b);
                                let mut t = na::Matrix3xX::<Real>::zeros(4);
                                t.fixed_view_mut::<3, 3>(0, 0).copy_from(&Mat3::identity());
                                t.set_column(3, ub);
                                blocks.push((s, t));
                            }
                        }
                        for (s, d) in &e {
                            blocks.push((*s, na::Matrix3xX::from_column_slice(d.as_slice())));
                        }
                        for (i, (oi, ji)) in blocks.iter().enumerate() {
                            let jtr = ji.transpose() * r * c;
                            for (k, v) in jtr.iter().enumerate() {
                                g[oi + k] += v;
                            }
                            for (k, (oj, jj)) in blocks.iter().enumerate().skip(i) {
                                let blk = ji.transpose() * jj * c;
                                for a in 0..blk.nrows() {
                                    for b in 0..blk.ncols() {
                                        h[(oi + a, oj + b)] += blk[(a, b)];
                                        if k != i {
                                            h[(oj + b, oi + a)] += blk[(a, b)];
                                        }
                                    }
                                }
                            }
                        }
                        (h, g)
                    },
                )
            })
            .collect();
        let (mut h, mut g) = (
            na::DMatrix::<Real>::zeros(n, n),
            na::DVector::<Real>::zeros(n),
        );
        for (ph, pg) in parts {
            h += ph;
            g += pg;
        }
        priors::add_to_normal_equations(rig, &posed, start, &pose, &prior, &mut h, &mut g);
        let mut accepted = false;
        for _ in 0..8 {
            let mut a = h.clone();
            for i in 0..n {
                a[(i, i)] += mu * (h[(i, i)] + 1e-9);
            }
            let Some(ch) = a.cholesky() else {
                mu *= 10.0;
                continue;
            };
            let step = ch.solve(&(-&g));
            let mut trial = apply(rig, &posed, &pose, &step, &roots, root_slot);
            for &(b, i) in &stretched {
                trial.bones[b].stretch *= step[first_stretch + i].exp();
            }
            let e = evaluate(rig, rest, markers, &trial, start, &prior);
            if e < energy {
                let gain = (energy - e) / energy.max(1e-300);
                pose = trial;
                energy = e;
                mu = (mu / 3.0).max(1e-9);
                accepted = gain >= cfg.min_improvement;
                break;
            }
            mu *= 4.0;
        }
        if !accepted {
            break;
        }
    }
    pose
}

/// The bones `which` stretches, each with the index of its stretch: `knees` (the calves) and
/// their parents (the thighs), roots left out, each once, in order.
fn legs(rig: &Rig, knees: &[usize], which: LegStretch) -> Vec<(usize, usize)> {
    let bones = rig.skeleton.bones();
    let mut out: Vec<(usize, usize)> = Vec::new();
    if which == LegStretch::Kept {
        return out;
    }
    for (leg, &k) in knees.iter().enumerate() {
        for b in [bones[k].parent, Some(k)].into_iter().flatten() {
            if bones[b].parent.is_some() && !out.iter().any(|o| o.0 == b) {
                let i = match which {
                    LegStretch::WholeLeg => leg,
                    _ => out.len(),
                };
                out.push((b, i));
            }
        }
    }
    out
}

/// The rotation of the frame bone `b` hangs from in `posed`: its parent's, or the skeleton's
/// frame for a root (the frame a world step of `b` is turned into its local rotation by).
fn parent_rotation(rig: &Rig, posed: &crate::rig::PosedSkeleton, b: usize) -> Mat3 {
    match rig.skeleton.bones()[b].parent {
        Some(p) => rotation_of(&posed.world[p]),
        None => rotation_of(rig.skeleton.frame()),
    }
}

/// The pose moved by `step` (world rotations per bone, root translation and log-scale).
fn apply(
    rig: &Rig,
    posed: &crate::rig::PosedSkeleton,
    pose: &Pose,
    step: &na::DVector<Real>,
    roots: &[usize],
    root_slot: impl Fn(usize) -> usize,
) -> Pose {
    let sk = &rig.skeleton;
    let frame_lin: Mat3 = sk.frame().fixed_view::<3, 3>(0, 0).into_owned();
    let frame_inv = frame_lin.try_inverse().unwrap_or_else(Mat3::identity);
    let mut out = pose.clone();
    for b in 0..sk.bone_count() {
        let d = Vec3::new(step[3 * b], step[3 * b + 1], step[3 * b + 2]);
        let local = parent_rotation(rig, posed, b).transpose() * d;
        out.rotate(b, &Quat::from_scaled_axis(local));
    }
    for &r in roots {
        let s = root_slot(r);
        let t = Vec3::new(step[s], step[s + 1], step[s + 2]);
        out.bones[r].translation += frame_inv * t;
        out.bones[r].scale *= step[s + 3].exp();
    }
    out
}

#[cfg(test)]
mod tests;
