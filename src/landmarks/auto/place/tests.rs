//! Unit tests of the placement on the built-in samples' reference body.

use super::*;
use crate::job::Job;
use crate::landmarks::auto::convention::Convention;
use crate::samples::{self, SampleOptions};

/// The analyzed reference body of the built-in samples.
fn body() -> Body {
    let set = samples::generate(&SampleOptions { count: 1, seed: 1 }, &Job::silent()).unwrap();
    Body::analyze(&set.reference.model.mesh).unwrap()
}

#[test]
fn torso_contours_are_cut_across_the_trunk_and_limb_contours_across_the_limb() {
    let b = body();
    let h = b.surface.height();
    let trunk = b.trunk_axis().normalize();
    assert!(trunk.y > 0.95, "{trunk:?}");
    let a = b.axis(Part::Torso);
    let (lo, hi) = (a.s[0], a.s[a.s.len() - 1]);
    for k in [0.2, 0.5, 0.8] {
        let s = lo + k * (hi - lo);
        let f = b.cut_frame(Part::Torso, s);
        assert!((f.t - trunk).norm() < 1e-9, "{:?}", f.t);
        assert!((f.origin - a.frame_at_s(s, 0.05 * h).origin).norm() < 1e-12);
        assert!(f.v.dot(&f.t).abs() < 1e-9 && f.v.z > 0.9, "{:?}", f.v);
    }
    let leg = b.axis(Part::LeftLeg);
    let s = leg.s[leg.s.len() / 2];
    assert_eq!(b.cut_frame(Part::LeftLeg, s), leg.frame_at_s(s, 0.05 * h));
    assert_eq!(
        b.cut_frame_at(Part::LeftLeg, Feature::Knee),
        b.frame(Part::LeftLeg, Feature::Knee, 0.0)
    );
}

#[test]
fn shoulder_rays_are_cast_in_the_trunks_orientation_and_other_rays_in_their_axis_frame() {
    let b = body();
    let trunk = b.trunk_axis().normalize();
    for part in [Part::LeftArm, Part::RightArm] {
        let f = b.frame(part, Feature::Shoulder, 0.03);
        let g = b.ray_frame(part, Feature::Shoulder, f);
        assert_eq!(g.origin, f.origin);
        assert!((g.t - trunk).norm() < 1e-9, "{:?}", g.t);
        // The arm's own frame runs along the arm, far from the trunk's up.
        assert!(f.t.dot(&trunk) < 0.9, "{:?}", f.t);
        let w = b.frame(part, Feature::Wrist, 0.0);
        assert_eq!(b.ray_frame(part, Feature::Wrist, w), w);
    }
    let knee = b.frame(Part::LeftLeg, Feature::Knee, 0.0);
    assert_eq!(b.ray_frame(Part::LeftLeg, Feature::Knee, knee), knee);
}

#[test]
fn a_ray_placed_from_two_features_starts_halfway_between_their_placements() {
    let b = body();
    let h = b.surface.height();
    let leg = b.axis(Part::LeftLeg);
    let (tip, ankle) = (0.0, leg.feature(Feature::Ankle).unwrap());
    assert_eq!(
        b.ray_origin(Part::LeftLeg, Feature::Tip, 0.09, &[]),
        b.frame(Part::LeftLeg, Feature::Tip, 0.09)
    );
    let f = b.ray_origin(Part::LeftLeg, Feature::Tip, 0.09, &[(Feature::Ankle, 0.01)]);
    let want = leg.frame_at_s(0.5 * (tip + 0.09 * h + ankle + 0.01 * h), 0.05 * h);
    assert!((f.origin - want.origin).norm() < 1e-12);
    // A feature the part lacks places nothing.
    assert_eq!(
        b.ray_origin(Part::LeftLeg, Feature::Tip, 0.09, &[(Feature::Wrist, 0.5)]),
        b.frame(Part::LeftLeg, Feature::Tip, 0.09)
    );
}

#[test]
fn the_crotch_landmark_stays_at_the_crotch_whatever_depth_it_is_asked_at() {
    let b = body();
    let h = b.surface.height();
    let t = &b.torso;
    let (p, c) = b.place_crotch(t.crotch.z);
    assert!((p - t.crotch).norm() < 0.01 * h, "{p:?} {:?}", t.crotch);
    assert!(c > 0.99, "{c}");
    // Rays in front of the belly or behind the buttocks meet no crotch: the landmark is
    // not the next downward-facing surface above (the chin, an arm), and is less sure.
    for dz in [-0.3, -0.15, 0.15, 0.3] {
        let (p, c) = b.place_crotch(t.crotch.z + dz * h);
        assert!((p.y - t.crotch.y).abs() <= CROTCH_REACH * h, "{dz}: {p:?}");
        assert!(c < 0.5, "{dz}: {c}");
    }
}

#[test]
fn the_head_top_learned_as_a_ray_from_the_heads_centre_is_placed_back_where_it_was() {
    let set = samples::generate(&SampleOptions { count: 1, seed: 1 }, &Job::silent()).unwrap();
    let model = &set.reference.model;
    let b = Body::analyze(&model.mesh).unwrap();
    let lm = model.landmarks.as_ref().unwrap();
    let conv = Convention::learn(&b, lm, &model.mesh.positions, "samples");
    let probe = &conv.landmarks["head_top"];
    assert!(matches!(probe, Probe::Head { .. }), "{probe:?}");
    let given =
        b.surface.rotation.transpose() * lm.point("head_top", &model.mesh.positions).unwrap();
    let (got, confidence) = b.place(probe);
    assert!((got - given).norm() < 1e-3, "{got:?} vs {given:?}");
    assert!(confidence > 0.9, "{confidence}");
    // The ray starts inside the head, below the top.
    assert!(b.torso.head_center.y < given.y - 0.02 * b.surface.height());
}
