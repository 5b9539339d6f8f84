//! Unit tests of learning cuts: the plane a contour's points fix.

use super::*;
use crate::job::Job;
use crate::landmarks::Contour;
use crate::samples::{self, SampleOptions};

/// The MakeHuman low reference's chest (m, about their mean): five vertices in a shallow V
/// across the front, the middle three lower and further forward by millimetres.
const LOW_CHEST: [[Real; 3]; 5] = [
    [-0.0829, 0.0091, -0.0042],
    [0.0001, -0.0009, 0.0014],
    [-0.0321, -0.0086, 0.0035],
    [0.0829, 0.0091, -0.0042],
    [0.0321, -0.0086, 0.0035],
];

fn low_chest_at(c: Vec3) -> Vec<Vec3> {
    LOW_CHEST.iter().map(|p| c + Vec3::from(*p)).collect()
}

#[test]
fn points_along_a_line_take_the_plane_through_it_across_the_axis() {
    let pts = low_chest_at(Vec3::new(0.0, 1.3, 0.12));
    // Their own least-squares plane stands far from level: millimetres decide it.
    let fit = Plane::fit(&pts).unwrap();
    assert!(fit.normal.angle(&Vec3::y()).to_degrees() > 45.0, "{fit:?}");
    let plane = contour_plane(&pts, &Vec3::y(), None).unwrap();
    assert!(
        plane.normal.angle(&Vec3::y()).to_degrees() < 10.0,
        "{plane:?}"
    );
    assert_eq!(plane.point, fit.point);
    // The plane holds the points' line: every point is on it to a centimetre.
    let d: Vec<Real> = pts.iter().map(|p| plane.distance(p)).collect();
    assert!(d.iter().all(|x| x.abs() < 0.01), "{d:?}");
    // A torso's goes through the front half of the points (the middle three, 6 mm lower),
    // where a tape's height is read.
    let front = contour_plane(&pts, &Vec3::y(), Some(&Vec3::z())).unwrap();
    assert_eq!(front.normal, plane.normal);
    let middle = (pts[1] + pts[2] + pts[4]) / 3.0;
    assert!((front.point - middle).norm() < 1e-12, "{front:?}");
    assert!(front.point.y < fit.point.y - 0.005);
    // Tilted with the axis, the plane follows the axis.
    let axis = Vec3::new(0.0, 1.0, 0.2).normalize();
    let tilted = contour_plane(&pts, &axis, None).unwrap();
    assert!(tilted.normal.angle(&axis).to_degrees() < 10.0, "{tilted:?}");
}

#[test]
fn a_ring_keeps_its_own_plane() {
    let ring: Vec<Vec3> = (0..8)
        .map(|i| {
            let a = i as Real / 8.0 * std::f64::consts::TAU;
            Vec3::new(0.1 * a.cos(), 0.03 * a.cos(), 0.08 * a.sin())
        })
        .collect();
    let fit = Plane::fit(&ring).unwrap();
    assert_eq!(
        contour_plane(&ring, &Vec3::y(), Some(&Vec3::z())),
        Some(fit)
    );
    // Half a ring on one side of a limb, as a coarse mesh's: its own plane too.
    let arc: Vec<Vec3> = ring[..5].to_vec();
    assert_eq!(
        contour_plane(&arc, &Vec3::y(), Some(&Vec3::z())),
        Plane::fit(&arc)
    );
}

/// Learned from a reference whose chest is five points in a shallow V across the front, the
/// chest is cut across the trunk, not in the V's own plane (which stood 68 degrees from level
/// on the MakeHuman low reference, and crossed the shoulders and arms on every body).
#[test]
fn a_chest_of_a_few_points_across_the_front_is_learned_level() {
    let set = samples::generate(&SampleOptions { count: 1, seed: 1 }, &Job::silent()).unwrap();
    let model = &set.reference.model;
    let body = Body::analyze(&model.mesh).unwrap();
    let mut lm = model.landmarks.clone().unwrap();
    let ring = lm.contour_points("chest", &model.mesh.positions).unwrap();
    let c = ring.iter().sum::<Vec3>() / ring.len() as Real;
    let front = ring.iter().map(|p| p.z).fold(Real::NEG_INFINITY, Real::max);
    let v = low_chest_at(Vec3::new(c.x, c.y, front - 0.01));
    lm.contours.insert("chest".into(), Contour::Points(v));
    let conv = Convention::learn(&body, &lm, &model.mesh.positions, "test");
    let n = conv.contours["chest"].normal;
    let off = n[0].clamp(-1.0, 1.0).acos().to_degrees();
    assert!(
        off < 10.0,
        "the chest leans {off} degrees from the trunk: {n:?}"
    );
    // The other contours are learned as before: a ring's own plane.
    let to_body = body.surface.rotation.transpose();
    let waist: Vec<Vec3> = lm
        .contour_points("waist", &model.mesh.positions)
        .unwrap()
        .iter()
        .map(|p| to_body * p)
        .collect();
    let own = Plane::fit(&waist).unwrap();
    let f = body.cut_frame(Part::Torso, body.nearest_on(Part::Torso, &own.point).0);
    let learned = Vec3::from(conv.contours["waist"].normal);
    let fitted = Vec3::from(f.local(&own.normal));
    assert!(learned.angle(&fitted).min(learned.angle(&-fitted)) < 1e-6);
}
