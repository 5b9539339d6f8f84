//! The wider poses of `../shared/data/makehuman-wide` (issue 28): arms from nearly touching the
//! hips to nearly level, elbows and knees bent, children to old age; both topologies, each
//! body's sidecar hidden from the detector and read only to compare.

use super::Errors;
use crate::common::{makehuman, makehuman_wide};
use populace::io;
use populace::landmarks::auto::{self, AutoConfig};
use populace::model::Model;
use rayon::prelude::*;
use std::path::Path;

/// The wide set's bodies.
const BODIES: usize = 12;

/// Detects every body of `wide/dir` with `cfg`; refusals count as misses and are returned
/// with their messages.
fn detect_wide(wide: &Path, dir: &str, cfg: &AutoConfig) -> (Errors, Vec<String>) {
    let found: Vec<(Model, Result<auto::Detection, String>)> = (0..BODIES)
        .into_par_iter()
        .map(|i| {
            let ex = io::load(wide.join(format!("{dir}/wide_{i:03}.obj"))).unwrap();
            let d = auto::detect(&ex.mesh, cfg).map_err(|e| format!("wide_{i:03}: {e}"));
            (ex, d)
        })
        .collect();
    let mut e = Errors::default();
    let mut refused = Vec::new();
    for (ex, d) in &found {
        match d {
            Ok(d) => {
                let given = ex.landmarks.as_ref().unwrap();
                let far: Vec<String> = populace::landmarks::LANDMARK_NAMES
                    .iter()
                    .filter_map(|n| {
                        let err = (d.landmarks.point(n, &[]).unwrap()
                            - given.point(n, &ex.mesh.positions).unwrap())
                        .norm()
                            * 1e3;
                        (err > 30.0).then(|| format!("{n} {err:.0}"))
                    })
                    .collect();
                if !far.is_empty() {
                    eprintln!("{dir} {}: over 30 mm: {}", ex.name, far.join(", "));
                }
                e.add(d, given, &ex.mesh.positions);
                let off = e.add_girths(d, ex);
                if !off.is_empty() {
                    eprintln!("{dir} {}: girths over 1.5 cm: {}", ex.name, off.join(", "));
                }
            }
            Err(msg) => {
                e.refused();
                refused.push(msg.clone());
            }
        }
    }
    for r in &refused {
        eprintln!("{dir} refused {r}");
    }
    (e, refused)
}

/// The conventions the wide set is detected with: `(label, reference or learned-from,
/// folder)`. The learned one is merged from the 24 annotated bodies of `makehuman/examples`
/// (another set: none of the bodies scored here teaches it).
fn conventions(mh: &Path, learned: bool) -> [(String, AutoConfig, &'static str); 2] {
    [
        ("full", "reference.glb", "examples"),
        ("low", "reference-low.glb", "examples-low"),
    ]
    .map(|(label, reference, dir)| {
        if learned {
            let models: Vec<Model> = (0..24)
                .into_par_iter()
                .map(|i| io::load(mh.join(format!("{dir}/body_{i:03}.obj"))).unwrap())
                .collect();
            let refs: Vec<&Model> = models.iter().collect();
            (
                format!("wide learned {label}"),
                AutoConfig::from_models(&refs).unwrap(),
                dir,
            )
        } else {
            let r = io::load(mh.join(reference)).unwrap();
            (
                format!("wide reference's {label}"),
                AutoConfig::from_reference(&r).unwrap(),
                dir,
            )
        }
    })
}

/// Both topologies of the wide set with the reference's convention alone (what `--reference`
/// gives without `--learn-from`: no body of either set teaches it): no refusal. The landmark bar (95% within 30 mm,
/// median at most 10 mm) and its girth bar (95% of (body, girth) pairs within 1.5 cm) are
/// **not met** (92.8%, 7.9 mm; 93.9%: the waist 16 of 24, the chest 18, the neck 22): the
/// figures reached are asserted with a little margin
/// (BENCHMARKS.md, `## Automatic landmarks`). Nothing was fitted to these bodies, but their
/// misses were looked at to find the causes of the fixes of issue 28 (crossed feet, the
/// crotch ray, the shoulder's frame, the ankle's placement, the torso contours' frame).
#[test]
fn makehuman_wide_with_the_references_convention() {
    let (Some(mh), Some(wide)) = (makehuman(), makehuman_wide()) else {
        return;
    };
    let mut all = Errors::default();
    let mut refused = Vec::new();
    for (label, cfg, dir) in conventions(&mh, false) {
        let (e, r) = detect_wide(&wide, dir, &cfg);
        e.report(&label);
        e.girth_report(&label);
        all.merge(e);
        refused.extend(r);
    }
    let (within, med, _) = all.report("wide reference's both");
    let girths = all.girth_report("wide reference's both");
    assert!(refused.is_empty(), "{refused:?}");
    assert!(within >= 0.91, "{within}");
    assert!(med <= 8.5, "{med}");
    assert!(girths >= 0.93, "{girths}");
}

/// The same with the convention learned from the 24 bodies of `makehuman/examples` (none of
/// the bodies scored): the landmark bar is met on each topology (97.0% and 98.5% within
/// 30 mm, medians 5.7 and 6.1 mm) and so is the girth bar (97.0%: 96.2% full, 97.7% low; the
/// chest 18 of 24, 20 when its height above the fold was the learned bodies' mean rather than
/// a line against the fold's sharpness: these bodies' rings lie lower under a bust than the
/// MakeHuman set's do).
#[test]
fn makehuman_wide_with_a_learned_convention() {
    let (Some(mh), Some(wide)) = (makehuman(), makehuman_wide()) else {
        return;
    };
    let mut all = Errors::default();
    let mut refused = Vec::new();
    for (label, cfg, dir) in conventions(&mh, true) {
        let (e, r) = detect_wide(&wide, dir, &cfg);
        let (within, med, _) = e.report(&label);
        assert!(within >= 0.95 && med <= 10.0, "{label}: {within} {med}");
        e.girth_report(&label);
        all.merge(e);
        refused.extend(r);
    }
    let (within, med, _) = all.report("wide learned both");
    let girths = all.girth_report("wide learned both");
    assert!(refused.is_empty(), "{refused:?}");
    assert!(within >= 0.965, "{within}");
    assert!(med <= 6.5, "{med}");
    assert!(girths >= 0.955, "{girths}");
}

/// The full topology of the wide set with the built-in convention (what `populace landmarks`
/// uses without `--reference`), learned from the MakeHuman reference and its 24 annotated
/// examples (another set: none of the bodies scored teaches it).
#[test]
fn makehuman_wide_full_topology_with_the_builtin_convention() {
    let Some(wide) = makehuman_wide() else {
        return;
    };
    let (e, refused) = detect_wide(&wide, "examples", &AutoConfig::default());
    let (within, med, _) = e.report("wide built-in full");
    let girths = e.girth_report("wide built-in full");
    assert!(refused.is_empty(), "{refused:?}");
    // Measured: 97.0%, 5.5 mm; girths 95.5%.
    assert!(within >= 0.95 && med <= 10.0, "{within} {med}");
    assert!(girths >= 0.95, "{girths}");
}

/// Every wide body's front is found within 15 degrees of its turn (the manifest's yaw),
/// both topologies, with the built-in convention.
#[test]
fn the_front_of_every_wide_body_is_found() {
    let Some(wide) = makehuman_wide() else {
        return;
    };
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(wide.join("manifest.json")).unwrap())
            .unwrap();
    let bodies = manifest["bodies"].as_array().unwrap();
    let wide = &wide;
    let off: Vec<String> = ["examples", "examples-low"]
        .par_iter()
        .flat_map(|dir| {
            bodies.par_iter().filter_map(move |b| {
                let name = b["name"].as_str().unwrap();
                let yaw = b["pose_deg"]["yaw"].as_f64().unwrap();
                let ex = io::load(wide.join(format!("{dir}/{name}.obj"))).unwrap();
                let d = auto::detect(&ex.mesh, &AutoConfig::default()).unwrap();
                let diff = (d.yaw_degrees() - yaw + 540.0).rem_euclid(360.0) - 180.0;
                eprintln!(
                    "{dir} {name}: yaw {yaw:.1}, detected {:.1}",
                    d.yaw_degrees()
                );
                (diff.abs() > 15.0).then(|| format!("{dir} {name} {diff:.0} deg"))
            })
        })
        .collect();
    assert!(off.is_empty(), "{off:?}");
}
