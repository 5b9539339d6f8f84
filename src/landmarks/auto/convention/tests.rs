//! Unit tests of the convention's name tables and its file format.

use super::*;
use crate::geom::Vec3;

#[test]
fn standard_names_map_to_their_part_and_anchor() {
    use Feature as F;
    use Part as P;
    let table = [
        ("l_shoulder", P::LeftArm, F::Shoulder),
        ("r_upper_arm", P::RightArm, F::Shoulder),
        ("l_elbow", P::LeftArm, F::Wrist),
        ("r_forearm", P::RightArm, F::Wrist),
        ("l_wrist", P::LeftArm, F::Wrist),
        ("r_hand_tip", P::RightArm, F::Tip),
        ("l_hip", P::LeftLeg, F::CrotchLevel),
        ("r_thigh", P::RightLeg, F::CrotchLevel),
        ("l_mid_thigh", P::LeftLeg, F::CrotchLevel),
        ("r_knee", P::RightLeg, F::Knee),
        ("l_calf", P::LeftLeg, F::Tip),
        ("r_ankle", P::RightLeg, F::Tip),
        ("l_heel", P::LeftLeg, F::Tip),
        ("r_toe", P::RightLeg, F::Tip),
        ("head_top", P::Torso, F::Top),
        ("nape", P::Torso, F::NeckBase),
        ("throat", P::Torso, F::NeckBase),
        ("neck", P::Torso, F::NeckBase),
        ("crotch", P::Torso, F::Crotch),
        ("chest", P::Torso, F::Crotch),
        ("waist", P::Torso, F::Crotch),
        ("hips", P::Torso, F::Crotch),
    ];
    for (name, part, anchor) in table {
        assert_eq!(part_of(name), Some(part), "{name}");
        assert_eq!(anchor_of(name), Some(anchor), "{name}");
    }
    // Names the tables do not know go to the nearest part and feature when learned.
    for name in ["belly_button", "x_knee", "l_", "", "left_knee", "l_nose"] {
        assert_eq!(part_of(name), None, "{name}");
        assert_eq!(anchor_of(name), None, "{name}");
    }
    // A limb name without its side has no part.
    assert_eq!(part_of("knee"), None);
    assert_eq!(part_of("shoulder"), None);
    assert_eq!(side("l_knee"), Some(0));
    assert_eq!(side("r_knee"), Some(1));
    assert_eq!(side("nape"), None);
}

#[test]
fn only_the_ankles_are_placed_from_a_second_feature_and_only_the_ends_are_extreme() {
    assert_eq!(also_of("l_ankle"), &[Feature::Ankle]);
    assert_eq!(also_of("r_ankle"), &[Feature::Ankle]);
    for name in ["l_knee", "r_wrist", "nape", "crotch", "ankle_x"] {
        assert!(also_of(name).is_empty(), "{name}");
    }
    for name in ["l_hand_tip", "r_hand_tip", "l_toe", "r_heel"] {
        assert!(is_extreme(name), "{name}");
    }
    // The head top is a ray from the head's centre (`Probe::Head`).
    for name in [
        "head_top", "l_knee", "r_ankle", "nape", "throat", "crotch", "l_wrist",
    ] {
        assert!(!is_extreme(name), "{name}");
    }
}

#[test]
fn parts_are_listed_in_part_order() {
    for (i, p) in PARTS.iter().enumerate() {
        assert_eq!(*p as usize, i, "{p:?}");
    }
}

/// The built-in convention was learned with these tables: each of its probes and cuts is on
/// the part its name says, from the feature its name says.
#[test]
fn the_built_in_convention_follows_the_name_tables() {
    let c = Convention::makehuman();
    assert!(c.landmarks.len() >= 20 && c.contours.len() >= 20);
    for (name, probe) in &c.landmarks {
        match probe {
            Probe::Crotch { front } => {
                assert_eq!(name, "crotch");
                assert!(front.abs() < 0.05, "{front}");
            }
            Probe::Head { dir, radius } => {
                assert_eq!(name, "head_top");
                let n = Vec3::from(*dir).norm();
                assert!((n - 1.0).abs() < 1e-3, "{name}: {dir:?}");
                assert!(*radius > 0.0 && *radius < 0.2, "{name}: {radius}");
            }
            Probe::Extreme { part, dir, window } => {
                assert!(is_extreme(name), "{name}");
                assert_eq!(Some(*part), part_of(name), "{name}");
                let n = Vec3::from(*dir).norm();
                assert!((n - 1.0).abs() < 1e-3, "{name}: {dir:?}");
                assert!(window[0] < window[1], "{name}: {window:?}");
            }
            Probe::Ray {
                part,
                anchor,
                dir,
                radius,
                also,
                ..
            } => {
                assert!(!is_extreme(name), "{name}");
                assert_eq!(Some(*part), part_of(name), "{name}");
                assert_eq!(Some(*anchor), anchor_of(name), "{name}");
                let n = Vec3::from(*dir).norm();
                assert!((n - 1.0).abs() < 1e-3, "{name}: {dir:?}");
                assert!(*radius > 0.0 && *radius < 0.2, "{name}: {radius}");
                let features: Vec<Feature> = also.iter().map(|a| a.0).collect();
                assert_eq!(features, also_of(name), "{name}");
            }
        }
    }
    for (name, cut) in &c.contours {
        assert_eq!(Some(cut.part), part_of(name), "{name}");
        assert_eq!(Some(cut.anchor), anchor_of(name), "{name}");
        // Normals point along the axis (the learner keeps that sign).
        assert!(cut.normal[0] > 0.0, "{name}: {:?}", cut.normal);
        assert_eq!(cut.fold.is_some(), name == "chest", "{name}");
    }
}

#[test]
fn a_convention_round_trips_through_json() {
    let c = Convention::makehuman();
    let text = serde_json::to_string(&c).unwrap();
    let back: Convention = serde_json::from_str(&text).unwrap();
    assert_eq!(back, c);
    // A convention with every optional field set round-trips too.
    let mut full = c.clone();
    let cut = full.contours.get_mut("waist").unwrap();
    cut.along = vec![
        Along::Offset,
        Along::Between(Between {
            from: Feature::Crotch,
            to: Feature::Armpit,
            at: 0.4,
        }),
    ];
    cut.facing = Some(Facing {
        at: Feature::Crotch,
        normal: [1.0, 0.0, 0.0],
    });
    cut.trend = Some(Trend {
        by: Measure::TorsoShape { tenth: 3 },
        mean: 0.7,
        range: [0.6, 0.8],
        slope: [0.0, 0.1, 0.0],
    });
    let text = serde_json::to_string(&full).unwrap();
    assert_eq!(serde_json::from_str::<Convention>(&text).unwrap(), full);
}

#[test]
fn the_file_format_is_tagged_snake_case_and_leaves_empty_fields_out() {
    let probe = Probe::Ray {
        part: Part::LeftLeg,
        anchor: Feature::CrotchLevel,
        offset: -0.01,
        dir: [0.0, 1.0, 0.0],
        radius: 0.05,
        also: vec![],
    };
    let v = serde_json::to_value(&probe).unwrap();
    assert_eq!(v["kind"], "ray");
    assert_eq!(v["part"], "left_leg");
    assert_eq!(v["anchor"], "crotch_level");
    assert!(v.get("also").is_none(), "{v}");
    let m = serde_json::to_value(Measure::TorsoDepth { tenth: 2 }).unwrap();
    assert_eq!(m, serde_json::json!({"kind": "torso_depth", "tenth": 2}));
    // A cut written with only its required fields reads back with the rest empty.
    let cut: Cut = serde_json::from_value(serde_json::json!({
        "part": "torso", "anchor": "crotch", "offset": 0.1,
        "normal": [1.0, 0.0, 0.0], "shift": [0.0, 0.0, 0.0],
    }))
    .unwrap();
    assert!(cut.spans.is_empty() && cut.normals.is_empty() && cut.along.is_empty());
    assert!(cut.facing.is_none() && cut.trend.is_none() && cut.fold.is_none());
    let back = serde_json::to_value(&cut).unwrap();
    let keys: Vec<&String> = back.as_object().unwrap().keys().collect();
    assert_eq!(keys, ["anchor", "normal", "offset", "part", "shift"]);
    // An unknown part is refused, not read as another.
    let bad = serde_json::json!({"kind": "extreme", "part": "tail", "dir": [0.0, 1.0, 0.0],
        "window": [0.0, 0.1]});
    assert!(serde_json::from_value::<Probe>(bad).is_err());
}
