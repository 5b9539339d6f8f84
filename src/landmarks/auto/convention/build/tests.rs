//! Unit tests of a body's build measurements on the built-in samples' reference body (about
//! 1.2k vertices): free of scale, turn and position, and following a known stretch.

use super::super::super::body::{Body, Feature, Part};
use super::super::{Measure, PARTS, Proportion};
use crate::geom::{Mat3, Real, Vec3};
use crate::job::Job;
use crate::mesh::Mesh;
use crate::samples::{self, SampleOptions};

fn reference() -> Mesh {
    let set = samples::generate(&SampleOptions { count: 1, seed: 1 }, &Job::silent()).unwrap();
    set.reference.model.mesh
}

/// `mesh` with every position mapped by `f`.
fn mapped(mesh: &Mesh, f: impl Fn(&Vec3) -> Vec3) -> Mesh {
    let mut m = mesh.clone();
    for p in &mut m.positions {
        *p = f(p);
    }
    m
}

/// The value of `of` in `build`.
fn value(build: &[Proportion], of: &Measure) -> Option<Real> {
    build.iter().find(|p| p.of == *of).map(|p| p.value)
}

#[test]
fn the_build_lists_every_feature_place_the_torso_tenths_and_the_stature_once() {
    let b = Body::analyze(&reference()).unwrap();
    let s = &b.surface;
    let h = s.height();
    let build = b.build();
    for (i, p) in build.iter().enumerate() {
        assert!(build[..i].iter().all(|q| q.of != p.of), "twice: {:?}", p.of);
        assert_eq!(b.measure(&p.of), Some(p.value), "{:?}", p.of);
    }
    assert_eq!(value(&build, &Measure::Stature), Some(h));
    for part in PARTS {
        for &(feature, at) in &b.axis(part).features {
            let want = match part {
                Part::Torso => (at - s.y_range[0]) / h,
                _ => at / h,
            };
            let got = value(&build, &Measure::Place { part, feature });
            assert_eq!(got, Some(want), "{part:?} {feature:?}");
        }
    }
    for tenth in 0..10 {
        let depth = value(&build, &Measure::TorsoDepth { tenth }).unwrap();
        let shape = value(&build, &Measure::TorsoShape { tenth }).unwrap();
        // A trunk is some centimetres deep and less deep than wide.
        assert!((0.04..0.2).contains(&depth), "{tenth}: depth {depth}");
        assert!((0.3..1.2).contains(&shape), "{tenth}: shape {shape}");
        let (d, w) = b.torso_extent(tenth).unwrap();
        assert!((d / h - depth).abs() < 1e-12 && (d / w - shape).abs() < 1e-12);
    }
    // What the body lacks is not measured.
    let wrist = Measure::Place {
        part: Part::Torso,
        feature: Feature::Wrist,
    };
    assert_eq!(b.measure(&wrist), None);
    assert_eq!(value(&build, &wrist), None);
}

/// The same body turned 70 degrees about +Y, scaled by 0.6 and moved has the same
/// proportions, to rounding; only the stature scales.
#[test]
fn proportions_do_not_change_with_turn_scale_or_position() {
    let mesh = reference();
    let (s, c) = 70f64.to_radians().sin_cos();
    let r = Mat3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c);
    let moved = mapped(&mesh, |p| r * p * 0.6 + Vec3::new(-1.0, 0.5, 2.0));
    let (b0, b1) = (
        Body::analyze(&mesh).unwrap(),
        Body::analyze(&moved).unwrap(),
    );
    let (p0, p1) = (b0.build(), b1.build());
    assert_eq!(p0.len(), p1.len());
    for p in &p0 {
        let v = value(&p1, &p.of).unwrap_or_else(|| panic!("{:?} lost", p.of));
        match p.of {
            Measure::Stature => assert!((v / p.value - 0.6).abs() < 1e-9, "{v}"),
            _ => assert!((v - p.value).abs() < 1e-6, "{p:?}: {v}"),
        }
    }
}

/// Stretched 1.25 times front to back, the trunk is that much deeper and deeper for its
/// width, while the features stay at their heights (the armpits within 1.5% of the height:
/// 0.8% when written).
#[test]
fn a_body_stretched_front_to_back_is_measured_that_much_deeper() {
    let mesh = reference();
    let deep = mapped(&mesh, |p| Vec3::new(p.x, p.y, 1.25 * p.z));
    let (b0, b1) = (Body::analyze(&mesh).unwrap(), Body::analyze(&deep).unwrap());
    for tenth in 1..9 {
        for of in [Measure::TorsoDepth { tenth }, Measure::TorsoShape { tenth }] {
            let (v0, v1) = (b0.measure(&of).unwrap(), b1.measure(&of).unwrap());
            assert!((v1 / v0 - 1.25).abs() < 0.005, "{of:?}: {v0} -> {v1}");
        }
    }
    for (feature, tol) in [
        (Feature::Crotch, 1e-3),
        (Feature::Armpit, 0.015),
        (Feature::Neck, 1e-3),
    ] {
        let of = Measure::Place {
            part: Part::Torso,
            feature,
        };
        let (v0, v1) = (b0.measure(&of).unwrap(), b1.measure(&of).unwrap());
        assert!((v1 - v0).abs() < tol, "{feature:?}: {v0} -> {v1}");
    }
}
