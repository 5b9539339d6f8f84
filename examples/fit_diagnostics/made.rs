//! `made-series`: a pose series made by posing each truth body with the reference's own rig,
//! for a data set that has none (`makehuman-wide`: arms from nearly at the hips to nearly
//! level, children to old age).

use super::{load, stats};
use anyhow::{Context, Result};
use populace::fit;
use populace::geom::{Quat, Real, Vec3};
use populace::job::Job;
use populace::rig::{Pose, Rig};
use rayon::prelude::*;
use std::path::Path;

/// Posed copies per body besides the unposed p0.
const POSES: usize = 5;

/// A small deterministic generator (the same series on every run).
fn uniform(state: &mut u64) -> Real {
    *state = state
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (*state >> 11) as Real / (1u64 << 53) as Real
}

/// Pose `k` of body `body`, in the ranges of the wide set's README (degrees): upper arms
/// lowered or raised up to 40 in the frontal plane, elbows bent up to 40, legs spread or closed
/// up to 13 and raised up to 15, knees up to 20, the torso bent up to 10, turned up to 20.
/// `MADE_ONLY=i,j,...` keeps only those angles (the others 0): which joint costs the spread.
fn angles(body: usize, k: usize) -> [Real; 8] {
    let mut s = (body as u64 + 1) * 7919 + k as u64 * 104_729;
    let mut u = |lo: Real, hi: Real| lo + (hi - lo) * uniform(&mut s);
    let mut a = [
        u(-40.0, 40.0),
        u(0.0, 40.0),
        u(-13.0, 13.0),
        u(-15.0, 15.0),
        u(0.0, 20.0),
        u(-10.0, 10.0),
        u(-20.0, 20.0),
        u(-40.0, 40.0),
    ];
    if let Ok(only) = std::env::var("MADE_ONLY") {
        let keep: Vec<usize> = only.split(',').filter_map(|x| x.parse().ok()).collect();
        for (i, x) in a.iter_mut().enumerate() {
            if !keep.contains(&i) {
                *x = 0.0;
            }
        }
    }
    a
}

/// Turns bone `name` (if the rig has it) by `deg` about the world axis `axis`, at rest.
fn turn(rig: &Rig, pose: &mut Pose, name: &str, axis: Vec3, deg: Real) {
    let sk = &rig.skeleton;
    let Some(b) = sk.bones().iter().position(|x| x.name == name) else {
        return;
    };
    let parent = match sk.bones()[b].parent {
        Some(p) => sk.rest_world()[p],
        None => *sk.frame(),
    };
    let r: nalgebra::Matrix3<Real> = parent.fixed_view::<3, 3>(0, 0).into_owned();
    let r = nalgebra::Rotation3::from_matrix(&r);
    let world = Quat::from_axis_angle(&nalgebra::Unit::new_normalize(axis), deg.to_radians());
    let local = Quat::from_rotation_matrix(&r).inverse() * world * Quat::from_rotation_matrix(&r);
    pose.rotate(b, &local);
}

/// The body posed by `a` ([`angles`]): left and right mirrored, the knees bending backwards.
fn posed(rig: &Rig, a: &[Real; 8]) -> Pose {
    let (x, y, z) = (Vec3::x(), Vec3::y(), Vec3::z());
    let mut p = Pose::rest(&rig.skeleton);
    for (side, s) in [("l", 1.0), ("r", -1.0)] {
        turn(rig, &mut p, &format!("upperarm_{side}"), z, s * a[0]);
        turn(rig, &mut p, &format!("lowerarm_{side}"), x, -a[1]);
        turn(rig, &mut p, &format!("thigh_{side}"), z, s * a[2]);
        turn(
            rig,
            &mut p,
            &format!("thigh_{side}"),
            x,
            if s > 0.0 { a[3] } else { a[7] * 0.375 },
        );
        turn(rig, &mut p, &format!("calf_{side}"), x, a[4]);
    }
    turn(rig, &mut p, "spine_02", x, a[5]);
    turn(rig, &mut p, "pelvis", y, a[6]);
    p
}

/// `l`'s landmarks and contours as free points on a mesh with vertex `positions`.
fn as_points(
    l: &populace::landmarks::Landmarks,
    positions: &[Vec3],
) -> populace::landmarks::Landmarks {
    use populace::landmarks::{Anchor, Contour};
    let mut out = l.clone();
    for a in out.landmarks.values_mut() {
        if let Some(p) = a.point(positions) {
            *a = Anchor::Point(p);
        }
    }
    for c in out.contours.values_mut() {
        *c = Contour::Points(c.points(positions));
    }
    out
}

/// Per bone: the angle (degrees) by which each posed result's part (the vertices `dom`inated
/// by the bone) is turned from p0's, added to `acc`: a perfect normalizer turns none.
fn part_turns(rests: &[Vec<Vec3>], dom: &[Option<u16>], acc: &mut [(Real, usize)]) {
    for (b, a) in acc.iter_mut().enumerate() {
        let vs: Vec<usize> = (0..dom.len())
            .filter(|&v| dom[v] == Some(b as u16))
            .collect();
        if vs.len() < 8 {
            continue;
        }
        let p0: Vec<Vec3> = vs.iter().map(|&v| rests[0][v]).collect();
        for r in &rests[1..] {
            let pk: Vec<Vec3> = vs.iter().map(|&v| r[v]).collect();
            if let Some(s) = fit::similarity::fit(&pk, &p0, &[]) {
                let c = ((s.rotation.trace() - 1.0) / 2.0).clamp(-1.0, 1.0);
                a.0 += c.acos().to_degrees();
                a.1 += 1;
            }
        }
    }
}

/// `made-series POSER.glb TRUTH_DIR SUFFIX MANIFEST REF.glb`: each body of `MANIFEST`,
/// `TRUTH_DIR/NAME{SUFFIX}.obj` (in `POSER`'s vertex order), bound to `POSER`'s skin on its
/// own MakeHuman joints, posed [`POSES`] ways with `POSER`'s landmarks and contours carried
/// along, and every copy normalized with `REF`: the spread of each body's results around
/// their mean and each posed one against the unposed one's. `DUMP=DIR` writes the posed
/// copies there as OBJ with their landmarks, to look at.
pub fn made_series(a: &[String]) -> Result<()> {
    let poser = load(Path::new(&a[0]))?;
    let (truth, suffix) = (Path::new(&a[1]), &a[2]);
    let text = std::fs::read_to_string(&a[3]).with_context(|| a[3].clone())?;
    let m: serde_json::Value = serde_json::from_str(&text).with_context(|| a[3].clone())?;
    let reference = load(Path::new(&a[4]))?;
    let oracle = a.get(5).is_some_and(|s| s == "oracle");
    if oracle && reference.mesh.vertex_count() != poser.mesh.vertex_count() {
        anyhow::bail!("oracle needs POSER and REF of one topology");
    }
    let rig = poser.require_rig()?;
    let cfg = super::config();
    let bodies = m["bodies"]
        .as_array()
        .context("no bodies in the manifest")?;
    let ref_rig = reference.require_rig()?;
    let dom = ref_rig.skin.dominant();
    // `CONVENTION=detect`: the detector's landmarks in REF's convention, as a user without
    // sidecars (or with sidecars of another convention) would normalize; learned once.
    let auto = match std::env::var("CONVENTION").as_deref() {
        Ok("detect") => Some(populace::landmarks::auto::AutoConfig::from_reference(
            &reference,
        )?),
        _ => None,
    };
    let mut per_bone = vec![(0.0, 0usize); ref_rig.skeleton.bone_count()];
    let mut turned = per_bone.clone();
    let (mut spread, mut vs0) = (Vec::new(), Vec::new());
    for (i, b) in bodies.iter().enumerate() {
        let name = b["name"].as_str().context("a body without a name")?;
        let own = super::own_rig(rig, b, name)?;
        let rest = load(&truth.join(format!("{name}{suffix}.obj")))?
            .mesh
            .positions;
        // `CHEAT=joints`: the reference's skeleton on the body's own joints; `CHEAT=both`: and
        // the body's own rest as its shape (diagnostics of what the pivots alone cost).
        let mut reference = reference.clone();
        if let Ok(c) = std::env::var("CHEAT") {
            let r = super::own_rig(ref_rig, b, name)?;
            reference.rig = Some(r);
            if c == "both" {
                reference.mesh.positions = rest.clone();
            }
        }
        let reference = &reference;
        // `CONVENTION=SUFFIX`: the copies carry REF's landmarks and contours instead of the
        // poser's, as points: REF's topology of the same truth body (`NAME{SUFFIX}.obj`) bound to
        // REF's skin on the same joints and posed alike (the well-posed measure: each topology's
        // sidecars mark their own vertices, 42 mm apart at the knees).
        let convention = match std::env::var("CONVENTION") {
            Ok(s) if s != "detect" => Some((
                super::own_rig(ref_rig, b, name)?,
                load(&truth.join(format!("{name}{s}.obj")))?.mesh.positions,
            )),
            _ => None,
        };
        let edges = reference.mesh.edges();
        let rests: Vec<Vec<Vec3>> = (0..=POSES)
            .into_par_iter()
            .map(|k| {
                let pose = if k == 0 {
                    Pose::rest(&own.skeleton)
                } else {
                    posed(&own, &angles(i, k))
                };
                let mut ex = poser.clone();
                ex.name = format!("{name}.p{k}");
                ex.rig = None;
                ex.clips.clear();
                ex.morphs.clear();
                ex.mesh.positions = own.deform(&rest, &pose);
                if let Some(auto) = &auto {
                    ex.landmarks =
                        Some(populace::landmarks::auto::detect(&ex.mesh, auto)?.landmarks);
                }
                if let Some((r, rrest)) = &convention {
                    let p = if k == 0 {
                        Pose::rest(&r.skeleton)
                    } else {
                        posed(r, &angles(i, k))
                    };
                    ex.landmarks = reference
                        .landmarks
                        .as_ref()
                        .map(|l| as_points(l, &r.deform(rrest, &p)));
                }
                if let Ok(dir) = std::env::var("DUMP") {
                    populace::io::save(&ex, Path::new(&dir).join(format!("{}.obj", ex.name)))?;
                }
                if !oracle {
                    return Ok(fit::normalize(reference, &ex, &cfg, &Job::silent())?.rest);
                }
                super::oracle_rest(reference, &ex, &edges, &cfg)
            })
            .collect::<Result<_>>()?;
        if std::env::var("HEIGHTS").is_ok() {
            let prest = rig.deform(&poser.mesh.positions, &Pose::rest(&rig.skeleton));
            let geo = populace::rig::JointRegressor::learn(rig, &prest).apply(&rest);
            let heads = own.skeleton.rest_heads();
            let off: Vec<String> = ["thigh_l", "calf_l", "foot_l"]
                .iter()
                .filter_map(|n| rig.skeleton.find(n))
                .map(|j| {
                    let d = (heads[j] - geo[j]) * 1e3;
                    format!("{:+.0},{:+.0},{:+.0}", d.x, d.y, d.z)
                })
                .collect();
            println!(
                "    own joints - regressed (mm, hip knee ankle): {}",
                off.join(" ")
            );
            let knees: Vec<Real> = (0..=POSES)
                .map(|k| if k == 0 { 0.0 } else { angles(i, k)[4] })
                .collect();
            heights(reference, &rests, &knees);
        }
        let (sp, v0) = super::spread_of(&rests, &dom, &mut per_bone);
        part_turns(&rests, &dom, &mut turned);
        let ((ms, ps), (m0, p0)) = (stats(sp.clone()), stats(v0.clone()));
        println!("{name}: spread {ms:.2} (p95 {ps:.1}) mm, posed vs p0 {m0:.2} (p95 {p0:.1}) mm");
        spread.extend(sp);
        vs0.extend(v0);
    }
    let mut order = super::print_spread_by_bone(ref_rig, &per_bone, spread.iter().sum(), 8);
    let mean_turn = |b: usize| turned[b].0 / turned[b].1.max(1) as Real;
    order.sort_by(|&x, &y| mean_turn(y).total_cmp(&mean_turn(x)));
    let top: Vec<String> = order
        .iter()
        .take(12)
        .map(|&b| format!("{} {:.2}", ref_rig.skeleton.bones()[b].name, mean_turn(b)))
        .collect();
    println!("  parts turned from p0's (deg): {}", top.join(", "));
    let ((ms, ps), (m0, p0)) = (stats(spread), stats(vs0));
    println!("all: spread {ms:.2} (p95 {ps:.1}) mm, posed vs p0 {m0:.2} (p95 {p0:.1}) mm");
    Ok(())
}

/// `HEIGHTS=1`: per pose (its knees' bend beside it), how far (mm) the result's centroid and some of its joints (from the
/// regressor) lie above or below the same body's mean over its poses: which part of the leg
/// chain moves the body vertically.
fn heights(reference: &populace::Model, rests: &[Vec<Vec3>], knees: &[Real]) {
    let Ok(rig) = reference.require_rig() else {
        return;
    };
    let rest_ref = rig.deform(&reference.mesh.positions, &Pose::rest(&rig.skeleton));
    let reg = populace::rig::JointRegressor::learn(rig, &rest_ref);
    let names = [
        "ball_l", "foot_l", "calf_l", "thigh_l", "pelvis", "spine_03", "head",
    ];
    let idx: Vec<usize> = names.iter().filter_map(|n| rig.skeleton.find(n)).collect();
    let rows: Vec<Vec<Real>> = rests
        .iter()
        .map(|r| {
            let j = reg.apply(r);
            let c = r.iter().map(|p| p.y).sum::<Real>() / r.len() as Real;
            std::iter::once(c)
                .chain(idx.iter().map(|&b| j[b].y))
                .collect()
        })
        .collect();
    let n = rows.len() as Real;
    let mean: Vec<Real> = (0..rows[0].len())
        .map(|i| rows.iter().map(|r| r[i]).sum::<Real>() / n)
        .collect();
    for (k, r) in rows.iter().enumerate() {
        let d: Vec<String> = r
            .iter()
            .zip(&mean)
            .map(|(a, m)| format!("{:+.1}", (a - m) * 1e3))
            .collect();
        println!(
            "    p{k} knees {:4.1} deg, dy centroid {} / {}: {}",
            knees.get(k).copied().unwrap_or(0.0),
            d[0],
            names.join(" "),
            d[1..].join(" ")
        );
    }
}
