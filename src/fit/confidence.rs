//! How sure a normalization is of the pose: per bone, how far the reference posed by the final
//! pose lies from the fitted surface, how far its landmarks lie from the example's, and how
//! far the bone turned.

use super::markers::Marker;
use super::report::BoneConfidence;
use crate::geom::{Real, Vec3};
use crate::rig::{Pose, Rig};

/// Per-bone confidence of `pose` (the reference `rig` with bind-space `rest`) against the
/// fitted surface `fitted` and the single-vertex `markers`, least sure first, and the RMS
/// surface distance (mm) over every vertex. Bones that carry no vertex most are left out.
pub fn pose_confidence(
    rig: &Rig,
    rest: &[Vec3],
    fitted: &[Vec3],
    pose: &Pose,
    markers: &[Marker],
) -> (Vec<BoneConfidence>, Real) {
    let posed = rig.deform(rest, pose);
    let nb = rig.skeleton.bone_count();
    let dominant = |v: usize| {
        let (js, ws) = rig.skin.influences(v);
        js.iter()
            .zip(ws)
            .max_by(|a, b| a.1.total_cmp(b.1))
            .map_or(0, |(j, _)| *j as usize)
    };
    let mut surf = vec![(0.0, 0usize); nb];
    let mut total = 0.0;
    for (v, (p, q)) in posed.iter().zip(fitted).enumerate() {
        let d2 = (p - q).norm_squared();
        let b = dominant(v);
        surf[b].0 += d2;
        surf[b].1 += 1;
        total += d2;
    }
    let mut lm = vec![(0.0, 0usize); nb];
    for m in markers.iter().filter(|m| m.verts.len() == 1) {
        let v = m.verts[0].0 as usize;
        if let Some(p) = posed.get(v) {
            let b = dominant(v);
            lm[b].0 += (p - m.target).norm_squared();
            lm[b].1 += 1;
        }
    }
    let rest_pose = Pose::rest(&rig.skeleton);
    let mut out: Vec<BoneConfidence> = (0..nb)
        .filter(|&b| surf[b].1 > 0)
        .map(|b| {
            let turn = rest_pose.bones[b].rotation.inverse() * pose.bones[b].rotation;
            BoneConfidence {
                bone: rig.skeleton.bones()[b].name.clone(),
                angle_deg: turn.angle().to_degrees(),
                surface_mm: (surf[b].0 / surf[b].1 as Real).sqrt() * 1e3,
                landmark_mm: (lm[b].1 > 0).then(|| (lm[b].0 / lm[b].1 as Real).sqrt() * 1e3),
            }
        })
        .collect();
    out.sort_by(|a, b| b.surface_mm.total_cmp(&a.surface_mm));
    let rms = (total / posed.len().max(1) as Real).sqrt() * 1e3;
    (out, rms)
}
