//! The built-in samples: the committed set regenerates byte for byte, and every body in it is
//! a clean, closed, landmarked humanoid; the reference is rigged and walks without tearing.

use crate::common::{populace, root, text};
use populace::geom::{Real, Vec3};
use populace::landmarks::{Anchor, CONTOUR_NAMES, LANDMARK_NAMES, Plane};
use populace::model::Model;
use populace::rig::{ChannelValues, Interpolation};
use populace::samples::{self, SampleOptions, check, marks};
use populace::{io, job::Job};
use std::path::PathBuf;

fn committed() -> PathBuf {
    root().join("samples")
}

fn example_paths() -> Vec<PathBuf> {
    (0..12)
        .map(|i| committed().join(format!("example_{i:03}.obj")))
        .collect()
}

fn manifest() -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(committed().join("manifest.json")).unwrap()).unwrap()
}

#[test]
fn committed_set_regenerates_byte_identically() {
    let dir = tempfile::tempdir().unwrap();
    let o = populace(dir.path(), &["samples", "--out", "out"]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{out}\n{err}");
    assert!(
        out.contains("reference.glb (2600 vertices, 23 bones, walk)"),
        "{out}"
    );
    let mut names: Vec<String> = std::fs::read_dir(committed())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    let mut made: Vec<String> = std::fs::read_dir(dir.path().join("out"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    made.sort();
    assert_eq!(names, made, "the same files");
    assert_eq!(names.len(), 2 + 2 * 12 + 1);
    let mut total = 0;
    for n in &names {
        let a = std::fs::read(committed().join(n)).unwrap();
        let b = std::fs::read(dir.path().join("out").join(n)).unwrap();
        assert!(a == b, "{n} differs from a fresh `populace samples` run");
        total += a.len();
    }
    assert!(total <= 5_000_000, "committed set is {total} bytes");
}

#[test]
fn generation_does_not_depend_on_threads_or_count() {
    // Two examples on one thread: the same bytes as the committed set's first two.
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let set = pool
        .install(|| samples::generate(&SampleOptions { count: 2, seed: 1 }, &Job::silent()))
        .unwrap();
    for (name, bytes) in set.files().unwrap() {
        if name == "manifest.json" {
            continue;
        }
        let want = std::fs::read(committed().join(&name)).unwrap();
        assert!(bytes == want, "{name} differs");
    }
    let other = samples::generate(&SampleOptions { count: 1, seed: 2 }, &Job::silent()).unwrap();
    assert_ne!(
        other.examples[0].model.mesh.vertex_count(),
        set.examples[0].model.mesh.vertex_count(),
        "another seed, another body"
    );
}

fn load_all() -> Vec<Model> {
    let mut v = vec![io::load(committed().join("reference.glb")).unwrap()];
    v.extend(example_paths().iter().map(|p| io::load(p).unwrap()));
    v
}

#[test]
fn every_body_is_clean_closed_and_in_one_piece() {
    let models = load_all();
    let mut sizes = Vec::new();
    for m in &models {
        assert_eq!(check::surface_problem(&m.mesh), None, "{}", m.name);
        assert!(m.mesh.validate().is_clean(), "{}", m.name);
        assert!(m.mesh.edge_topology().is_closed(), "{}", m.name);
        assert_eq!(m.mesh.connected_components().1, 1, "{}", m.name);
        assert!(
            m.mesh.signed_volume() > 0.03,
            "{}: outward and body-sized",
            m.name
        );
        sizes.push((m.mesh.vertex_count(), m.mesh.face_count()));
    }
    // Every topology differs from the reference's and from each other's.
    let mut s = sizes.clone();
    s.sort();
    s.dedup();
    assert_eq!(s.len(), sizes.len(), "{sizes:?}");
    // Quads, split quads and simplified triangles all occur.
    assert!(models.iter().any(|m| m.mesh.polygons.is_some()));
    assert!(models.iter().filter(|m| m.mesh.polygons.is_none()).count() > 4);
}

#[test]
fn reference_is_rigged_like_makehuman_and_weighted_everywhere() {
    let m = io::load(committed().join("reference.glb")).unwrap();
    let n = m.mesh.vertex_count();
    assert!((1000..=3000).contains(&n), "{n} vertices");
    let rig = m.require_rig().unwrap();
    let names: Vec<&str> = rig
        .skeleton
        .bones()
        .iter()
        .map(|b| b.name.as_str())
        .collect();
    for want in [
        "pelvis",
        "spine_01",
        "spine_02",
        "spine_03",
        "neck_01",
        "head",
        "clavicle_l",
        "upperarm_l",
        "lowerarm_l",
        "hand_l",
        "thigh_l",
        "calf_l",
        "foot_l",
        "ball_l",
        "clavicle_r",
        "upperarm_r",
        "lowerarm_r",
        "hand_r",
        "thigh_r",
        "calf_r",
        "foot_r",
        "ball_r",
    ] {
        assert!(names.contains(&want), "bone {want} missing from {names:?}");
    }
    assert!((18..=26).contains(&names.len()));
    for v in 0..n {
        let (j, w) = rig.skin.influences(v);
        assert!(
            !j.is_empty() && j.len() <= 4,
            "vertex {v}: {} influences",
            j.len()
        );
        let s: Real = w.iter().sum();
        assert!((s - 1.0).abs() < 1e-6, "vertex {v}: weights sum to {s}");
    }
    let walk = m.clip("walk").expect("a walk clip");
    assert!((walk.duration() - 1.0).abs() < 1e-6);
    let animated: Vec<&str> = walk.channels.iter().map(|c| names[c.bone]).collect();
    for b in [
        "thigh_l",
        "thigh_r",
        "calf_l",
        "calf_r",
        "upperarm_l",
        "upperarm_r",
        "spine_02",
    ] {
        assert!(animated.contains(&b), "walk does not move {b}");
    }
    for c in &walk.channels {
        assert_eq!(c.interpolation, Interpolation::Linear);
        let ChannelValues::Rotation(q) = &c.values else {
            panic!("walk has a non-rotation channel")
        };
        let (a, b) = (q[0], q[q.len() - 1]);
        assert!(
            a.angle_to(&b) < 1e-6,
            "{}: first key != last key",
            names[c.bone]
        );
    }
}

#[test]
fn walking_keeps_every_edge_within_1_6x_of_rest() {
    let m = io::load(committed().join("reference.glb")).unwrap();
    let edges = m.mesh.edges();
    let rest = &m.mesh.positions;
    let len = |p: &[Vec3], (a, b): (u32, u32)| (p[a as usize] - p[b as usize]).norm();
    let (mut lo, mut hi) = (Real::INFINITY, 0.0 as Real);
    for k in 0..48 {
        let posed = m.animated_mesh("walk", k as Real / 48.0).unwrap();
        for &e in &edges {
            let r = len(&posed.positions, e) / len(rest, e);
            lo = lo.min(r);
            hi = hi.max(r);
        }
    }
    // The bar is the MakeHuman low-poly reference's own walk (0.58..1.62 measured the same
    // way): no edge stretches past 1.6x. Folds at the hip and behind the knee shorten some
    // edges more, as they do on the full MakeHuman reference (0.23), but none collapses.
    assert!(
        hi <= 1.6,
        "an edge stretches {hi:.3}x (range {lo:.3}..{hi:.3})"
    );
    assert!(
        lo >= 0.3,
        "an edge shrinks to {lo:.3}x (range {lo:.3}..{hi:.3})"
    );
}

fn surface_distance(m: &Model, p: &Vec3) -> Real {
    let sp = marks::closest_point(&m.mesh.positions, &m.mesh.triangles, p);
    (sp.at(&m.mesh.positions, &m.mesh.triangles) - p).norm()
}

#[test]
fn landmarks_lie_on_the_surface_and_contours_in_their_planes() {
    for m in load_all() {
        let lm = m.require_landmarks().unwrap();
        assert!(
            lm.missing_standard().is_empty(),
            "{}: {:?}",
            m.name,
            lm.missing_standard()
        );
        assert_eq!(lm.landmarks.len(), LANDMARK_NAMES.len());
        assert_eq!(lm.contours.len(), CONTOUR_NAMES.len());
        let reference = m.name == "reference";
        for (name, a) in &lm.landmarks {
            assert_eq!(
                matches!(a, Anchor::Vertex(_)),
                reference,
                "{}: {name}",
                m.name
            );
            let p = a.point(&m.mesh.positions).unwrap();
            let d = surface_distance(&m, &p);
            assert!(d < 1e-3, "{} {name}: {d} m off the surface", m.name);
        }
        for (name, c) in &lm.contours {
            let pts = c.points(&m.mesh.positions);
            assert!(pts.len() >= 4, "{} {name}: {} members", m.name, pts.len());
            let plane = Plane::fit(&pts).unwrap();
            let worst = pts
                .iter()
                .map(|p| plane.distance(p).abs())
                .fold(0.0, Real::max);
            assert!(worst < 5e-3, "{} {name}: {worst} m off its plane", m.name);
            for p in &pts {
                assert!(
                    surface_distance(&m, p) < 1e-3,
                    "{} {name}: member off the surface",
                    m.name
                );
            }
            // A contour goes round one limb or the torso: it is small against the body.
            let c0 = pts.iter().sum::<Vec3>() / pts.len() as Real;
            let r = pts.iter().map(|p| (p - c0).norm()).fold(0.0, Real::max);
            assert!(r < 0.3, "{} {name}: radius {r} m", m.name);
        }
        for k in ["height", "weight", "muscle", "orcish"] {
            let v = lm.annotations[k];
            assert!((0.0..=1.0).contains(&v), "{} {k} = {v}", m.name);
        }
    }
}

#[test]
fn manifest_is_the_ground_truth_of_the_files() {
    let man = manifest();
    let ex = man["examples"].as_array().unwrap();
    assert_eq!(ex.len(), 12);
    let reference = io::load(committed().join("reference.glb")).unwrap();
    let sk = &reference.require_rig().unwrap().skeleton;
    for (b, h) in sk.bones().iter().zip(sk.rest_heads()) {
        let want = &man["reference"]["rest_joint_heads_m"][&b.name];
        for k in 0..3 {
            assert!(
                (want[k].as_f64().unwrap() - h[k]).abs() < 1e-5,
                "{}",
                b.name
            );
        }
    }
    let mut statures = Vec::new();
    let mut yaws = Vec::new();
    for (e, path) in ex.iter().zip(example_paths()) {
        let m = io::load(&path).unwrap();
        assert_eq!(e["file"], format!("{}.obj", m.name));
        assert_eq!(
            e["mesh"]["vertices"].as_u64().unwrap() as usize,
            m.mesh.vertex_count()
        );
        let lm = m.require_landmarks().unwrap();
        for (k, v) in lm.annotations.iter() {
            assert!((e["annotations"][k].as_f64().unwrap() - v).abs() < 1e-9);
        }
        // The landmarks follow the pose: each elbow and knee landmark sits next to the posed
        // joint the manifest records.
        for (mark, joint) in [
            ("l_elbow", "lowerarm_l"),
            ("r_elbow", "lowerarm_r"),
            ("l_knee", "calf_l"),
            ("r_knee", "calf_r"),
            ("l_hand_tip", "hand_l"),
        ] {
            let j = &e["posed_joint_heads_m"][joint];
            let j = Vec3::new(
                j[0].as_f64().unwrap(),
                j[1].as_f64().unwrap(),
                j[2].as_f64().unwrap(),
            );
            let p = lm.point(mark, &m.mesh.positions).unwrap();
            assert!(
                (p - j).norm() < 0.25,
                "{} {mark} is {} m from {joint}",
                m.name,
                (p - j).norm()
            );
        }
        let b = m.mesh.bounds();
        statures.push(e["params"]["stature_m"].as_f64().unwrap());
        yaws.push(e["pose"]["yaw_deg"].as_f64().unwrap());
        assert!(b.extent().y > 1.3 && b.extent().y < 2.05, "{}", m.name);
    }
    let spread = |v: &[f64]| {
        v.iter().cloned().fold(f64::MIN, f64::max) - v.iter().cloned().fold(f64::MAX, f64::min)
    };
    assert!(spread(&statures) > 0.2, "statures vary: {statures:?}");
    assert!(spread(&yaws) > 20.0, "turns vary: {yaws:?}");
}

/// Whether segment `p`-`q` crosses triangle `t` (strictly inside both).
fn segment_hits(p: &Vec3, q: &Vec3, t: [Vec3; 3]) -> bool {
    let d = q - p;
    let (e1, e2) = (t[1] - t[0], t[2] - t[0]);
    let h = d.cross(&e2);
    let a = e1.dot(&h);
    if a.abs() < 1e-14 {
        return false;
    }
    let f = 1.0 / a;
    let s = p - t[0];
    let u = f * s.dot(&h);
    let qv = s.cross(&e1);
    let v = f * d.dot(&qv);
    let w = f * e2.dot(&qv);
    u > 1e-9 && v > 1e-9 && u + v < 1.0 - 1e-9 && w > 1e-9 && w < 1.0 - 1e-9
}

#[test]
fn reference_does_not_intersect_itself() {
    let m = io::load(committed().join("reference.glb")).unwrap();
    let (p, tris) = (&m.mesh.positions, &m.mesh.triangles);
    let cell = 0.03;
    let mut grid: std::collections::BTreeMap<(i64, i64, i64), Vec<usize>> = Default::default();
    for (i, t) in tris.iter().enumerate() {
        let b = populace::geom::Aabb::from_points(t.iter().map(|&k| &p[k as usize]));
        let c = |x: f64| (x / cell).floor() as i64;
        for x in c(b.min.x)..=c(b.max.x) {
            for y in c(b.min.y)..=c(b.max.y) {
                for z in c(b.min.z)..=c(b.max.z) {
                    grid.entry((x, y, z)).or_default().push(i);
                }
            }
        }
    }
    let mut hits = 0;
    for list in grid.values() {
        for (ia, &a) in list.iter().enumerate() {
            for &b in &list[ia + 1..] {
                let (ta, tb) = (tris[a], tris[b]);
                if ta.iter().any(|v| tb.contains(v)) {
                    continue;
                }
                let pa = ta.map(|k| p[k as usize]);
                let pb = tb.map(|k| p[k as usize]);
                let crosses = (0..3).any(|k| segment_hits(&pa[k], &pa[(k + 1) % 3], pb))
                    || (0..3).any(|k| segment_hits(&pb[k], &pb[(k + 1) % 3], pa));
                hits += usize::from(crosses);
            }
        }
    }
    assert_eq!(hits, 0, "triangle pairs that cross");
}

#[test]
fn bad_output_folder_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("taken"), b"x").unwrap();
    let o = populace(dir.path(), &["samples", "--out", "taken", "--count", "1"]);
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("taken") && err.contains("not a folder"),
        "{err}"
    );
    let o = populace(dir.path(), &["samples", "--out", "many", "--count", "5000"]);
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("5000"), "{err}");
    assert!(
        !dir.path().join("many/reference.glb").exists(),
        "nothing written on error"
    );
}
