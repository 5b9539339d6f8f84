//! The five extremities (head top, hand tips, toe tips) by farthest-point picks on the surface
//! distance, their labels, and the body's front.

use super::geodesic::{Field, farthest_points};
use super::surface::Surface;
use crate::error::{Error, Result};
use crate::geom::{Real, Vec3};

/// How far (fraction of the height, along the surface) from a foot's pick its foot and ankle
/// are looked for: past the ankle, short of the other foot.
const FOOT_REACH: Real = 0.3;

/// The ankle: vertices between these heights (fractions of the body's) above the foot's
/// lowest; the foot is what lies below.
const ANKLE_BAND: [Real; 2] = [0.05, 0.08];

/// The labelled extremities.
#[derive(Debug, Clone)]
pub struct Extremities {
    /// The vertex the picks started from (nearest the surface centroid).
    pub seed: Field,
    /// Head top pick.
    pub head: Field,
    /// Hand tip picks, left then right.
    pub hands: [Field; 2],
    /// Toe tip picks, left then right.
    pub feet: [Field; 2],
    /// The smallest surface distance between a pick and the others (as a fraction of the
    /// body's height): small means some limb was not found as a separate branch.
    pub separation: Real,
    /// The body's front (horizontal unit vector, mesh frame).
    pub front: Vec3,
}

/// Finds and labels the extremities of the body on `s` (mesh frame, +Y up).
///
/// # Errors
/// [`Error::Invalid`] when five well-separated extremities are not found (not a humanoid in
/// an A- or T-pose).
pub fn find(s: &Surface) -> Result<Extremities> {
    let h = s.height();
    let seed_v = s.nearest_vertex(&s.centroid());
    let seed = Field::from(s, seed_v);
    let picks = farthest_points(s, &seed, 5);
    let separation = picks.iter().map(|p| p.1).fold(Real::INFINITY, Real::min) / h;
    if separation < 0.15 {
        return Err(Error::invalid(
            "automatic landmarks",
            format!(
                "found only {} well-separated extremities (head, hands, feet); the fifth is {:.0}% of the height from the others",
                picks.iter().filter(|p| p.1 / h >= 0.15).count(),
                separation * 100.0
            ),
            "the detector needs a humanoid standing in an A- or T-pose with arms away from the body; place the landmarks by hand or give --reference",
        ));
    }
    let mut fields: Vec<Field> = picks.into_iter().map(|p| p.0).collect();
    let y = |f: &Field| s.positions[f.source as usize].y;
    fields.sort_by(|a, b| y(a).total_cmp(&y(b)));
    let pick = fields.pop().expect("five picks");
    // The farthest point of the head may be the chin or the back of the skull; the head's
    // extremity is its top.
    let top = (0..s.positions.len())
        .filter(|&v| pick.dist[v] <= 0.15 * h)
        .max_by(|&a, &b| s.positions[a].y.total_cmp(&s.positions[b].y))
        .unwrap_or(pick.source as usize);
    let head = Field::from(s, top as u32);
    let mut it = fields.into_iter();
    let (f0, f1, h0, h1) = (
        it.next().expect("five"),
        it.next().expect("five"),
        it.next().expect("five"),
        it.next().expect("five"),
    );
    let p = |f: &Field| s.positions[f.source as usize];
    let flat = |v: Vec3| Vec3::new(v.x, 0.0, v.z);
    // Lateral axis: the hands and the feet lie on either side.
    let ah = flat(p(&h0) - p(&h1));
    let mut af = flat(p(&f0) - p(&f1));
    if af.dot(&ah) < 0.0 {
        af = -af;
    }
    let lateral = (ah + af).try_normalize(1e-9).unwrap_or(Vec3::x());
    let mut front = lateral.cross(&Vec3::y());
    // The foot reaches farther ahead of the ankle than behind it: the centre of the foot below
    // the ankle is ahead of the ankle's. Heights are the foot's own, from its lowest point, and
    // the whole foot counts, not the part on the floor: a foot lifted by a leg swung forward
    // touches down with the heel alone (the wide made series' wide_000, turned 150 degrees).
    let mut ahead = 0.0;
    for f in [&f0, &f1] {
        let near = |v: usize| f.dist[v] < FOOT_REACH * h;
        let Some(low) = (0..s.positions.len())
            .filter(|&v| near(v))
            .map(|v| s.positions[v].y)
            .min_by(Real::total_cmp)
        else {
            continue;
        };
        let centre = |lo: Real, hi: Real| {
            let (lo, hi) = (low + lo * h, low + hi * h);
            let mut c = Vec3::zeros();
            let mut w = 0.0;
            for (v, q) in s.positions.iter().enumerate() {
                if q.y >= lo && q.y <= hi && near(v) {
                    c += q * s.areas[v];
                    w += s.areas[v];
                }
            }
            (w > 0.0).then(|| c / w)
        };
        if let (Some(foot), Some(ankle)) = (
            centre(0.0, ANKLE_BAND[0]),
            centre(ANKLE_BAND[0], ANKLE_BAND[1]),
        ) {
            ahead += flat(foot - ankle).dot(&front);
        }
    }
    if ahead < 0.0 {
        front = -front;
    }
    let left = Vec3::y().cross(&front);
    let (hl, hr) = if p(&h0).dot(&left) >= p(&h1).dot(&left) {
        (h0, h1)
    } else {
        (h1, h0)
    };
    let (fl, fr) = if p(&f0).dot(&left) >= p(&f1).dot(&left) {
        (f0, f1)
    } else {
        (f1, f0)
    };
    Ok(Extremities {
        seed,
        head,
        hands: [hl, hr],
        feet: [fl, fr],
        separation,
        front,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::job::Job;
    use crate::samples::{self, SampleOptions};

    /// The built-in samples' reference body (facing +Z, left at +X) turned by `yaw` about +Y.
    fn sample(yaw: Real) -> (Surface, Vec3) {
        let set = samples::generate(&SampleOptions { count: 1, seed: 1 }, &Job::silent()).unwrap();
        let mut mesh = set.reference.model.mesh.clone();
        let r = crate::geom::Mat3::new(
            yaw.cos(),
            0.0,
            yaw.sin(),
            0.0,
            1.0,
            0.0,
            -yaw.sin(),
            0.0,
            yaw.cos(),
        );
        for p in &mut mesh.positions {
            *p = r * *p;
        }
        (Surface::new(&mesh).unwrap(), r * Vec3::z())
    }

    #[test]
    fn the_five_ends_are_labelled_and_the_front_found_at_any_turn() {
        for yaw in [0.0, 1.2, -2.5] {
            let (s, front) = sample(yaw);
            let e = find(&s).unwrap();
            let at = |f: &Field| s.positions[f.source as usize];
            let h = s.height();
            // The head's pick is the top, the feet the bottom, the hands between.
            assert!(at(&e.head).y > s.y_range[1] - 0.02 * h, "{yaw}");
            for f in &e.feet {
                assert!(at(f).y < s.y_range[0] + 0.05 * h, "{yaw}");
            }
            // Left is the body's own left: +X before the turn, so front x left = +Y.
            let left = Vec3::y().cross(&front);
            assert!(
                at(&e.hands[0]).dot(&left) > at(&e.hands[1]).dot(&left),
                "{yaw}"
            );
            assert!(
                at(&e.feet[0]).dot(&left) > at(&e.feet[1]).dot(&left),
                "{yaw}"
            );
            assert!(
                e.front.dot(&front) > 0.97,
                "{yaw}: {:?} vs {front:?}",
                e.front
            );
            assert!(e.separation > 0.15);
        }
    }

    /// One leg swung forward (its foot lifted, down on the heel alone), at several turns: the
    /// front still comes from the feet (at 0.3 rad the floor-contact vote had turned it round).
    #[test]
    fn the_front_is_found_in_a_stride_with_a_lifted_foot() {
        let set = samples::generate(&SampleOptions { count: 1, seed: 1 }, &Job::silent()).unwrap();
        let model = &set.reference.model;
        let rig = model.rig.as_ref().unwrap();
        let mut pose = crate::rig::Pose::rest(&rig.skeleton);
        let x = nalgebra::Unit::new_normalize(Vec3::x());
        let find_bone = |n: &str| rig.skeleton.find(n).unwrap();
        for (bone, angle) in [("thigh_l", -0.3), ("thigh_r", 0.0)] {
            pose.rotate(
                find_bone(bone),
                &crate::geom::Quat::from_axis_angle(&x, angle),
            );
        }
        let posed = rig.deform(&model.mesh.positions, &pose);
        for yaw in [0.0, 1.2, -2.5] {
            let r = nalgebra::Rotation3::from_axis_angle(&nalgebra::Vector3::y_axis(), yaw);
            let mut mesh = model.mesh.clone();
            mesh.positions = posed.iter().map(|p| r * p).collect();
            let s = Surface::new(&mesh).unwrap();
            let e = find(&s).unwrap();
            let front = r * Vec3::z();
            assert!(
                e.front.dot(&front) > 0.95,
                "{yaw}: {:?} vs {front:?}",
                e.front
            );
        }
    }
}
