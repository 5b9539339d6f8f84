//! Unit tests of the tape's plane on synthetic limbs (leaning cylinders, a joined section).

use super::*;
use std::f64::consts::TAU;

/// Sections of a leaning cylinder of radius `r` along `axis` through the origin.
fn cylinder(axis: Vec3, r: Real) -> impl Fn(&Plane) -> Vec<Vec<Vec3>> {
    move |p: &Plane| {
        // Where the axis crosses the plane, and the ellipse of the section around it.
        let t = p.point.dot(&p.normal) / axis.dot(&p.normal);
        let o = axis * t;
        let (u, v) = plane_axes(p);
        let ring: Vec<Vec3> = (0..256)
            .map(|i| {
                let a = i as Real / 256.0 * TAU;
                let d = u * a.cos() + v * a.sin();
                // Scale the direction so its distance from the axis is `r`.
                let off = d - axis * d.dot(&axis);
                o + d * (r / off.norm())
            })
            .collect();
        vec![ring]
    }
}

#[test]
fn the_limb_axis_is_found_from_a_leaning_start_and_gives_the_round_girth() {
    let axis = Vec3::new(0.3, -1.0, 0.1).normalize();
    let pieces = cylinder(axis, 0.05);
    // Six points on one side of the limb, as a coarse mesh's ring, and a start 25 degrees off.
    let pts: Vec<Vec3> = (0..6)
        .map(|i| {
            let a = i as Real * 0.4;
            let (u, v) = plane_axes(&Plane {
                point: Vec3::zeros(),
                normal: axis,
            });
            (u * a.cos() + v * a.sin()) * 0.05 + axis * (0.004 * i as Real)
        })
        .collect();
    let start = (axis + Vec3::new(0.45, 0.0, 0.0)).normalize();
    assert!(start.angle(&axis).to_degrees() > 20.0);
    let n = limb_axis(&pts, start, AXIS_REACH_RANGE.1, &pieces);
    assert!(
        n.angle(&axis).to_degrees() < 0.5,
        "{}",
        n.angle(&axis).to_degrees()
    );
    let plane = Plane {
        point: centroid(&pts),
        normal: n,
    };
    let (_, g) = piece_centre(&pts, &plane, &pieces).unwrap();
    assert!((g / (TAU * 0.05) - 1.0).abs() < 1e-3, "{g}");
}

/// Sections of a limb of radius 0.05 along `axis` whose sections at distances along it below
/// `joined` go around another part too: one piece of radius `radius` centred `inward`
/// towards -X (the other leg beside a thigh).
fn joined_below(
    axis: Vec3,
    joined: Real,
    inward: Real,
    radius: Real,
) -> impl Fn(&Plane) -> Vec<Vec<Vec3>> {
    let limb = cylinder(axis, 0.05);
    move |p: &Plane| {
        if p.point.dot(&axis) >= joined {
            return limb(p);
        }
        let (u, v) = plane_axes(p);
        let c = p.point - Vec3::x() * inward;
        vec![
            (0..64)
                .map(|i| {
                    let a = i as Real / 64.0 * TAU;
                    c + (u * a.cos() + v * a.sin()) * radius
                })
                .collect(),
        ]
    }
}

/// Twelve points around `axis` at radius 0.05 through the origin: a dense ring.
fn ring_around(axis: Vec3) -> Vec<Vec3> {
    let (u, v) = plane_axes(&Plane {
        point: Vec3::zeros(),
        normal: axis,
    });
    (0..12)
        .map(|i| {
            let a = i as Real / 12.0 * TAU;
            (u * a.cos() + v * a.sin()) * 0.05
        })
        .collect()
}

#[test]
fn a_section_run_into_another_part_does_not_turn_the_limb_axis() {
    let axis = Vec3::new(0.1, -1.0, 0.0).normalize();
    // 1.5 cm behind the ring (towards the hip) the section takes in the other leg too: one
    // wide piece whose centre lies 2 cm inwards.
    let pieces = joined_below(axis, -0.015, 0.02, 0.16);
    let n = limb_axis(&ring_around(axis), axis, AXIS_REACH_RANGE.1, &pieces);
    let off = n.angle(&axis).to_degrees();
    assert!(
        off < 0.5,
        "the axis turned {off} degrees towards the other part"
    );
}

#[test]
fn a_contour_whose_own_section_takes_in_the_other_leg_finds_the_axis_beyond_it() {
    let axis = Vec3::new(0.15, -1.0, 0.0).normalize();
    // Heavy thighs touching: the sections at the ring and above it go around both legs (one
    // wide piece centred 6 cm inwards); from 1 cm below the ring the leg is apart.
    let pieces = joined_below(axis, 0.01, 0.06, 0.14);
    // The landmarks' line leans 12 degrees more than the thigh.
    let start = (axis - Vec3::x() * 0.21).normalize();
    assert!(start.angle(&axis).to_degrees() > 10.0);
    let n = limb_axis(&ring_around(axis), start, AXIS_REACH_RANGE.1, &pieces);
    let off = n.angle(&axis).to_degrees();
    assert!(off < 0.5, "the axis is {off} degrees off the thigh's");
}

#[test]
fn torso_and_neck_take_the_body_axis_and_unknown_contours_their_own_plane() {
    let lm = |n: &str| match n {
        "crotch" => Some(Vec3::new(0.0, 0.9, 0.0)),
        "nape" => Some(Vec3::new(0.0, 1.5, -0.05)),
        "throat" => Some(Vec3::new(0.0, 1.5, 0.05)),
        _ => None,
    };
    let none = |_: &Plane| Vec::new();
    let ring: Vec<Vec3> = (0..8)
        .map(|i| {
            let a = i as Real / 8.0 * TAU;
            Vec3::new(0.1 * a.cos(), 1.1 + 0.02 * a.cos(), 0.1 * a.sin())
        })
        .collect();
    let waist = girth_plane("waist", &ring, &lm, &none).unwrap();
    assert!((waist.normal - Vec3::y()).norm() < 1e-9);
    let own = girth_plane("belt", &ring, &lm, &none).unwrap();
    assert!(own.normal.angle(&Vec3::y()).to_degrees() > 5.0);
    // A limb whose landmarks are missing keeps its own plane.
    let arm = girth_plane("l_upper_arm", &ring, &lm, &none).unwrap();
    assert_eq!(arm.normal, own.normal);
}
