//! `populace rig`: a body of the reference's topology rigged like the reference.

use crate::common::{makehuman, populace, text};
use populace::geom::Vec3;
use populace::io;

#[test]
fn cli_rig_places_the_skeleton_at_a_makehuman_bodys_own_joints() {
    let Some(mh) = makehuman() else { return };
    let dir = tempfile::tempdir().unwrap();
    let man: serde_json::Value =
        serde_json::from_slice(&std::fs::read(mh.join("manifest.json")).unwrap()).unwrap();
    let r = mh.join("reference.glb");
    let body = mh.join("truth/body_011.rest.obj");
    let o = populace(
        dir.path(),
        &[
            "rig",
            "--reference",
            r.to_str().unwrap(),
            body.to_str().unwrap(),
            "tall.glb",
        ],
    );
    let (out, err) = text(&o);
    assert!(o.status.success(), "{out}\n{err}");
    assert!(out.contains("53 bones") && out.contains("1 clips"), "{out}");
    assert!(!out.contains("looks posed"), "{out}");
    let m = io::load(dir.path().join("tall.glb")).unwrap();
    assert_eq!(m.mesh.vertex_count(), 13380);
    assert!(m.clip("walk").is_some() && m.landmarks.is_some());
    // Its joints are MakeHuman's own for this body (the tallest, 1.98 m), not the reference's.
    let rig = m.rig.as_ref().unwrap();
    let want = &man["bodies"][11]["rest_joint_heads_m"];
    assert_eq!(man["bodies"][11]["name"], "body_011");
    let heads = rig.skeleton.rest_heads();
    let (mut sum, mut n) = (0.0, 0);
    for (b, h) in rig.skeleton.bones().iter().zip(&heads) {
        let w = &want[&b.name];
        let w = Vec3::new(
            w[0].as_f64().unwrap(),
            w[1].as_f64().unwrap(),
            w[2].as_f64().unwrap(),
        );
        sum += (h - w).norm();
        n += 1;
    }
    assert!(
        sum / n as f64 <= 0.006,
        "mean joint error {} mm",
        sum / n as f64 * 1e3
    );
    let head = rig
        .skeleton
        .bones()
        .iter()
        .position(|b| b.name == "head")
        .unwrap();
    let reference = io::load(&r).unwrap();
    let ref_head = reference.rig.as_ref().unwrap().skeleton.rest_heads()[head];
    assert!(
        heads[head].y - ref_head.y > 0.1,
        "the head joint rose with the body"
    );
    // The walk plays: a frame differs from the rest.
    let posed = m.animated_mesh("walk", 0.25).unwrap();
    assert!((posed.positions[0] - m.mesh.positions[0]).norm() > 1e-4);
}

#[test]
fn cli_rig_says_when_the_body_looks_posed() {
    let Some(mh) = makehuman() else { return };
    let dir = tempfile::tempdir().unwrap();
    let r = mh.join("reference.glb");
    // An example: the reference's topology, but posed (arms and legs moved).
    let body = mh.join("examples/body_005.obj");
    let o = populace(
        dir.path(),
        &[
            "rig",
            "--reference",
            r.to_str().unwrap(),
            body.to_str().unwrap(),
            "posed.glb",
        ],
    );
    let (out, err) = text(&o);
    assert!(o.status.success(), "{out}\n{err}");
    assert!(
        out.contains("looks posed") && out.contains("normalize"),
        "{out}"
    );
}

#[test]
fn cli_rig_refuses_another_topology_and_writes_nothing() {
    let Some(mh) = makehuman() else { return };
    let dir = tempfile::tempdir().unwrap();
    let r = mh.join("reference.glb");
    let low = mh.join("truth/body_000.rest-low.obj");
    let o = populace(
        dir.path(),
        &[
            "rig",
            "--reference",
            r.to_str().unwrap(),
            low.to_str().unwrap(),
            "x.glb",
        ],
    );
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("body_000.rest-low.obj")
            && err.contains("1229 vertices, the reference 13380")
            && err.contains("populace normalize"),
        "{err}"
    );
    let o = populace(
        dir.path(),
        &[
            "rig",
            "--reference",
            r.to_str().unwrap(),
            low.to_str().unwrap(),
            "x.obj",
        ],
    );
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("GLB"), "{err}");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}
