//! Degenerate geometry through the normalizer: transforms of the built-in samples that
//! artists' files really show. Each case either normalizes to finite, full-size results or
//! fails with an error that names the cause and a remedy; none panics.

use crate::common::root;
use populace::fit::{self, FitConfig};
use populace::geom::{Mat3, Quat, Vec3};
use populace::job::Job;
use populace::landmarks::{Anchor, Contour, Landmarks};
use populace::mesh::Mesh;
use populace::model::Model;
use populace::rig::Pose;

fn map_points(lm: &mut Landmarks, f: impl Fn(Vec3) -> Vec3) {
    for a in lm.landmarks.values_mut() {
        if let Anchor::Point(p) = a {
            *p = f(*p);
        }
    }
    for c in lm.contours.values_mut() {
        if let Contour::Points(ps) = c {
            for p in ps {
                *p = f(*p);
            }
        }
    }
}

/// `example` with its mesh replaced (landmark vertex indices stay valid: vertices are only
/// appended, never removed or reordered).
fn with_mesh(example: &Model, positions: Vec<Vec3>, triangles: Vec<[u32; 3]>) -> Model {
    let mut m = example.clone();
    m.mesh = Mesh::from_triangles(positions, triangles);
    m
}

/// Arms raised to the horizontal: each upper arm turned about the forward axis, in the world
/// frame, by the angle between it and the horizontal.
fn t_pose(reference: &Model) -> Model {
    let rig = reference.rig.as_ref().unwrap();
    let sk = &rig.skeleton;
    let mut pose = Pose::rest(sk);
    let rest = sk.posed(&pose);
    let (heads, tails) = (sk.rest_heads(), sk.rest_tails());
    for name in ["upperarm_l", "upperarm_r"] {
        let b = sk.find(name).unwrap();
        let d = tails[b] - heads[b];
        // Turn the arm up to the horizontal (left arm at +x: counter-clockwise about +z).
        let angle = d.y.atan2(d.x.abs()).abs() * d.x.signum();
        let world = Quat::from_axis_angle(&Vec3::z_axis(), angle);
        let parent = sk.bones()[b].parent.unwrap();
        let pr: Mat3 = rest.world[parent].fixed_view::<3, 3>(0, 0).into_owned();
        let pq = Quat::from_matrix(&pr);
        let bp = &mut pose.bones[b];
        bp.rotation = pq.inverse() * world * pq * bp.rotation;
    }
    let mesh = reference.posed_mesh(&pose).unwrap();
    let mut m = Model::new("t_pose", mesh);
    m.landmarks = reference.landmarks.clone();
    m
}

fn cases(reference: &Model, example: &Model) -> Vec<(&'static str, Model)> {
    let p = &example.mesh.positions;
    let t = &example.mesh.triangles;
    let n = p.len() as u32;
    let mut out = Vec::new();

    // Zero-area faces: a repeated corner and a collinear triple on 300 edges.
    let (mut pos, mut tri) = (p.clone(), t.clone());
    for f in t.iter().step_by(t.len() / 300) {
        tri.push([f[0], f[0], f[1]]);
        pos.push((p[f[0] as usize] + p[f[1] as usize]) / 2.0);
        tri.push([f[0], pos.len() as u32 - 1, f[1]]);
    }
    out.push(("zero-area faces", with_mesh(example, pos, tri)));

    // Duplicate vertices: every tenth face re-pointed at fresh copies of its corners (an
    // exporter that splits at UV seams).
    let (mut pos, mut tri) = (p.clone(), t.clone());
    for f in tri.iter_mut().step_by(10) {
        for c in f.iter_mut() {
            pos.push(p[*c as usize]);
            *c = pos.len() as u32 - 1;
        }
    }
    out.push(("duplicate vertices", with_mesh(example, pos, tri)));

    // Non-manifold edges: 200 edges given a third face (a fin sticking out of the body).
    let (mut pos, mut tri) = (p.clone(), t.clone());
    for f in t.iter().step_by(t.len() / 200) {
        let (a, b) = (p[f[0] as usize], p[f[1] as usize]);
        pos.push((a + b) / 2.0 + Vec3::new(0.0, 0.0, 0.01));
        tri.push([f[1], f[0], pos.len() as u32 - 1]);
    }
    out.push(("non-manifold edges", with_mesh(example, pos, tri)));

    // Disconnected pieces: a box beside the body and a lone triangle above its head.
    let (mut pos, mut tri) = (p.clone(), t.clone());
    let cube = populace::mesh::Mesh::from_triangles(
        [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [1.0, 0.0, 1.0],
            [1.0, 1.0, 1.0],
            [0.0, 1.0, 1.0],
        ]
        .iter()
        .map(|c| Vec3::new(0.8 + 0.2 * c[0], 0.2 * c[1], 0.2 * c[2]))
        .collect(),
        vec![
            [0, 2, 1],
            [0, 3, 2],
            [4, 5, 6],
            [4, 6, 7],
            [0, 1, 5],
            [0, 5, 4],
            [1, 2, 6],
            [1, 6, 5],
            [2, 3, 7],
            [2, 7, 6],
            [3, 0, 4],
            [3, 4, 7],
        ],
    );
    tri.extend(cube.triangles.iter().map(|f| f.map(|i| i + n)));
    pos.extend(cube.positions.iter().copied());
    let k = pos.len() as u32;
    pos.extend([
        Vec3::new(0.0, 2.2, 0.0),
        Vec3::new(0.1, 2.2, 0.0),
        Vec3::new(0.0, 2.3, 0.0),
    ]);
    tri.push([k, k + 1, k + 2]);
    out.push(("disconnected pieces", with_mesh(example, pos, tri)));

    // Holes: the faces within 6 cm of three points on the torso and a thigh removed.
    let b = example.mesh.bounds();
    let (lo, hi) = (b.min, b.max);
    let at = |fx: f64, fy: f64| {
        let q = Vec3::new(lo.x + fx * (hi.x - lo.x), lo.y + fy * (hi.y - lo.y), 0.0);
        // The nearest vertex to that point in x and y, on the front of the body.
        *p.iter()
            .filter(|v| v.z > 0.0)
            .min_by(|a, b| {
                let da = (a.x - q.x).powi(2) + (a.y - q.y).powi(2);
                let db = (b.x - q.x).powi(2) + (b.y - q.y).powi(2);
                da.total_cmp(&db)
            })
            .unwrap()
    };
    let centres = [at(0.5, 0.7), at(0.55, 0.6), at(0.45, 0.35)];
    let tri: Vec<[u32; 3]> = t
        .iter()
        .copied()
        .filter(|f| {
            let c = (p[f[0] as usize] + p[f[1] as usize] + p[f[2] as usize]) / 3.0;
            centres.iter().all(|h| (c - h).norm() > 0.06)
        })
        .collect();
    assert!(tri.len() < t.len(), "the holes removed nothing");
    out.push(("holes", with_mesh(example, p.clone(), tri)));

    // 100 times larger (centimetres exported as metres).
    let mut m = with_mesh(example, p.iter().map(|v| v * 100.0).collect(), t.clone());
    map_points(m.landmarks.as_mut().unwrap(), |v| v * 100.0);
    out.push(("100x larger", m));

    // Mirrored in x (winding flipped, as a mirror modifier writes it), landmarks kept.
    let mirror = |v: Vec3| Vec3::new(-v.x, v.y, v.z);
    let mut m = with_mesh(
        example,
        p.iter().map(|&v| mirror(v)).collect(),
        t.iter().map(|f| [f[0], f[2], f[1]]).collect(),
    );
    map_points(m.landmarks.as_mut().unwrap(), mirror);
    out.push(("mirrored", m));

    out.push(("T-pose", t_pose(reference)));
    out
}

#[test]
fn degenerate_examples_normalize_or_name_the_cause() {
    let reference = populace::io::load(root().join("samples/reference.glb")).unwrap();
    let example = populace::io::load(root().join("samples/example_000.obj")).unwrap();
    let v = reference.mesh.vertex_count();
    let mut report = Vec::new();
    for (case, ex) in cases(&reference, &example) {
        let got = std::panic::catch_unwind(|| {
            fit::normalize(&reference, &ex, &FitConfig::default(), &Job::silent())
        });
        let got = got.unwrap_or_else(|_| panic!("{case}: the normalizer panicked"));
        match got {
            Ok(n) => {
                assert_eq!(n.rest.len(), v, "{case}");
                assert!(
                    n.rest.iter().all(|p| p.iter().all(|c| c.is_finite())),
                    "{case}"
                );
                let r = &n.report;
                report.push(format!(
                    "{case}: normalized, scale {:.3}, yaw {:.1} deg, landmarks {:.1} mm rms, surface {:.2} mm mean, {} flips",
                    r.scale, r.yaw_deg, r.landmark_rms_mm, r.to_example.mean_mm, r.flips
                ));
                // The report names a size off by 100 (wrong units) in its scale.
                if case == "100x larger" {
                    assert!((r.scale / 100.0 - 1.0).abs() < 0.1, "scale {}", r.scale);
                } else {
                    assert!((r.scale - 1.0).abs() < 0.2, "{case}: scale {}", r.scale);
                }
            }
            Err(e) => {
                let msg = e.to_string();
                assert!(msg.contains("what to do:"), "{case}: no remedy in {msg:?}");
                report.push(format!("{case}: refused: {}", msg.replace('\n', " ")));
            }
        }
    }
    for line in &report {
        eprintln!("{line}");
    }
    // The benign defects are cleaned or ignored, not refused.
    for case in [
        "zero-area faces",
        "duplicate vertices",
        "disconnected pieces",
        "holes",
    ] {
        assert!(
            report
                .iter()
                .any(|l| l.starts_with(&format!("{case}: normalized"))),
            "{report:#?}"
        );
    }
}
