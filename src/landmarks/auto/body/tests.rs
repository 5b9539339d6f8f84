//! Unit tests of the analyzed body: frames and axes on straight lines, and the analysis of
//! the built-in samples' reference body (about 1.2k vertices) turned, scaled and moved.

use super::super::convention::PARTS;
use super::*;
use crate::geom::Mat3;
use crate::job::Job;
use crate::samples::{self, SampleOptions};

/// The built-in samples' reference mesh (faces +Z, left arm on +X).
fn reference() -> Mesh {
    let set = samples::generate(&SampleOptions { count: 1, seed: 1 }, &Job::silent()).unwrap();
    set.reference.model.mesh
}

/// The turn about +Y by `deg` degrees (+Z towards +X).
fn turn(deg: Real) -> Mat3 {
    let (s, c) = deg.to_radians().sin_cos();
    Mat3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}

#[test]
fn a_frame_is_orthonormal_with_v_to_the_front() {
    let f = Frame::along(Vec3::new(1.0, 2.0, 3.0), Vec3::new(0.0, 2.0, 0.0));
    assert_eq!((f.t, f.v, f.w), (Vec3::y(), Vec3::z(), Vec3::x()));
    assert_eq!(f.origin, Vec3::new(1.0, 2.0, 3.0));
    // Along a leaning limb: v is the front made perpendicular to it.
    let f = Frame::along(Vec3::zeros(), Vec3::new(1.0, 1.0, 1.0));
    for (a, b) in [(f.t, f.v), (f.v, f.w), (f.w, f.t)] {
        assert!(a.dot(&b).abs() < 1e-12);
    }
    assert!((f.t.norm() - 1.0).abs() < 1e-12 && (f.v.norm() - 1.0).abs() < 1e-12);
    assert!((f.t.cross(&f.v) - f.w).norm() < 1e-12);
    assert!(f.v.z > 0.8, "{:?}", f.v);
    let d = Vec3::new(0.3, -0.2, 0.7);
    assert!((f.world(&f.local(&d)) - d).norm() < 1e-12);
    // Along the front itself the front cannot be v: it falls back to a sideways one.
    let f = Frame::along(Vec3::zeros(), Vec3::z());
    assert_eq!((f.v, f.w), (Vec3::x(), Vec3::y()));
}

/// A straight axis along (1, 1, 0) with points a unit apart, `s` = 0..=10.
fn straight(features: Vec<(Feature, Real)>) -> Axis {
    let d = Vec3::new(1.0, 1.0, 0.0).normalize();
    Axis {
        points: (0..=10).map(|k| d * k as Real).collect(),
        s: (0..=10).map(|k| k as Real).collect(),
        features,
    }
}

#[test]
fn an_axis_reads_its_features_and_interpolates_and_extrapolates_its_frames() {
    let d = Vec3::new(1.0, 1.0, 0.0).normalize();
    let a = straight(vec![
        (Feature::Tip, 0.0),
        (Feature::Knee, 4.0),
        (Feature::CrotchLevel, 12.0),
    ]);
    assert_eq!(a.feature(Feature::Knee), Some(4.0));
    assert_eq!(a.feature(Feature::Wrist), None);
    assert_eq!(a.nearest_feature(5.5), (Feature::Knee, 4.0));
    assert_eq!(a.nearest_feature(8.5), (Feature::CrotchLevel, 12.0));
    assert_eq!(a.span(), (0.0, 12.0));
    assert_eq!(straight(vec![]).nearest_feature(3.0), (Feature::Tip, 0.0));
    assert_eq!(straight(vec![(Feature::Tip, -2.0)]).span(), (-2.0, 10.0));
    for s in [2.5, 0.0, 7.25, -3.0, 14.0] {
        let f = a.frame_at_s(s, 2.0);
        assert!((f.origin - d * s).norm() < 1e-9, "{s}: {:?}", f.origin);
        assert!((f.t - d).norm() < 1e-9, "{s}: {:?}", f.t);
    }
    // A bent axis: up for 5, then along +X; the direction is the window's around `s`.
    let bent = Axis {
        points: (0..=10)
            .map(|k| match k {
                0..=5 => Vec3::new(0.0, k as Real, 0.0),
                _ => Vec3::new((k - 5) as Real, 5.0, 0.0),
            })
            .collect(),
        s: (0..=10).map(|k| k as Real).collect(),
        features: vec![],
    };
    assert!((bent.frame_at_s(2.0, 1.0).t - Vec3::y()).norm() < 1e-9);
    assert!((bent.frame_at_s(8.0, 1.0).t - Vec3::x()).norm() < 1e-9);
    let past = bent.frame_at_s(12.0, 2.0);
    assert!(
        (past.origin - Vec3::new(7.0, 5.0, 0.0)).norm() < 1e-9,
        "{past:?}"
    );
}

#[test]
fn parts_are_found_on_their_sides_with_their_features_in_order() {
    let b = Body::analyze(&reference()).unwrap();
    let h = b.surface.height();
    // The reference faces +Z already: the detector's frame is the mesh's.
    assert!((b.surface.to_world(&Vec3::z()) - Vec3::z()).norm() < 0.05);
    let x_of = |p: Part| {
        let a = b.axis(p);
        a.points.iter().map(|q| q.x).sum::<Real>() / a.points.len() as Real
    };
    assert!(x_of(Part::LeftArm) > 0.1 * h && x_of(Part::RightArm) < -0.1 * h);
    assert!(x_of(Part::LeftLeg) > 0.02 * h && x_of(Part::RightLeg) < -0.02 * h);
    use Feature as F;
    let order: [(Part, &[Feature]); 5] = [
        (
            Part::Torso,
            &[F::Crotch, F::Armpit, F::NeckBase, F::Neck, F::Jaw, F::Top],
        ),
        (Part::LeftArm, &[F::Tip, F::Wrist, F::Shoulder]),
        (Part::RightArm, &[F::Tip, F::Wrist, F::Shoulder]),
        (
            Part::LeftLeg,
            &[F::Tip, F::Ankle, F::Calf, F::Knee, F::CrotchLevel],
        ),
        (
            Part::RightLeg,
            &[F::Tip, F::Ankle, F::Calf, F::Knee, F::CrotchLevel],
        ),
    ];
    for (part, features) in order {
        let s: Vec<Real> = features
            .iter()
            .map(|&f| {
                b.axis(part)
                    .feature(f)
                    .unwrap_or_else(|| panic!("{part:?} {f:?}"))
            })
            .collect();
        assert!(s.windows(2).all(|w| w[0] < w[1]), "{part:?}: {s:?}");
        for &f in features {
            let c = b.feature_confidence(part, f);
            assert!((0.0..=1.0).contains(&c), "{part:?} {f:?}: {c}");
            assert!(c <= b.part_confidence(part) + 1e-12);
        }
    }
    // The crotch is about half the height up, the head top the highest point.
    let torso = b.axis(Part::Torso);
    let crotch = (torso.feature(F::Crotch).unwrap() - b.surface.y_range[0]) / h;
    assert!((0.4..0.55).contains(&crotch), "{crotch}");
    let top = torso.feature(F::Top).unwrap();
    assert!((top - b.surface.y_range[1]).abs() < 0.02 * h, "{top}");
    // A frame at a feature sits on the axis there.
    let knee = b.axis(Part::LeftLeg).feature(F::Knee).unwrap();
    let f = b.frame(Part::LeftLeg, F::Knee, 0.0);
    assert_eq!(f, b.axis(Part::LeftLeg).frame_at_s(knee, 0.05 * h));
    let g = b.frame(Part::LeftLeg, F::Knee, 0.1);
    assert!(((g.origin - f.origin).norm() - 0.1 * h).abs() < 0.005 * h);
}

/// "+Y up, any turn about +Y, any scale": the same body turned 130 degrees, scaled by 1.7 and
/// moved is found facing where it was turned to, its features in the same proportions, its
/// left arm where the turn took the left arm, exact to rounding (the armpits' height was 0.27%
/// of the height apart at this scale until their window took a slack for rounding).
#[test]
fn a_turned_scaled_moved_body_is_turned_back_and_found_in_proportion() {
    let mesh = reference();
    let (r, k, shift) = (turn(130.0), 1.7, Vec3::new(0.4, -0.2, 3.0));
    let mut moved = mesh.clone();
    for p in &mut moved.positions {
        *p = r * *p * k + shift;
    }
    let (b0, b1) = (
        Body::analyze(&mesh).unwrap(),
        Body::analyze(&moved).unwrap(),
    );
    let (h0, h1) = (b0.surface.height(), b1.surface.height());
    assert!((h1 / h0 - k).abs() < 1e-9, "{h0} {h1}");
    let front = b1.surface.to_world(&Vec3::z());
    let want = r * b0.surface.to_world(&Vec3::z());
    assert!(front.angle(&want).to_degrees() < 0.5, "{front:?} {want:?}");
    for part in PARTS {
        let (a0, a1) = (b0.axis(part), b1.axis(part));
        let base = |b: &Body| match part {
            Part::Torso => b.surface.y_range[0],
            _ => 0.0,
        };
        for &(f, s0) in &a0.features {
            let s1 = a1.feature(f).unwrap_or_else(|| panic!("{part:?} {f:?}"));
            let (u0, u1) = ((s0 - base(&b0)) / h0, (s1 - base(&b1)) / h1);
            assert!((u0 - u1).abs() < 1e-6, "{part:?} {f:?}: {u0} {u1}");
        }
        // The extremity's end of each axis, in the mesh's frame, is where the turn took it.
        let p0 = r * b0.surface.to_world(&a0.points[0]) * k + shift;
        let p1 = b1.surface.to_world(&a1.points[0]);
        assert!((p0 - p1).norm() < 1e-6 * h1, "{part:?}: {p0:?} {p1:?}");
    }
}
