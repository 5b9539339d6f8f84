//! A mesh placed by its node: positions, normals and morph deltas all follow the node.

use super::parse;
use crate::geom::{Real, Vec3};
use crate::mesh::Normals;
use base64::Engine as _;
use std::path::Path;

const POS: [[f32; 3]; 4] = [[0., 0., 0.], [1., 0., 0.], [0., 1., 0.], [0., 0., 1.]];
const NORMALS: [[f32; 3]; 4] = [[1., 0., 0.], [0., 1., 0.], [0., 0., 1.], [0.6, 0.8, 0.]];
const DELTAS: [[f32; 3]; 4] = [[0., 0., 0.1], [0.1, 0., 0.], [0., 0.1, 0.], [0.1, 0.1, 0.]];

/// An unskinned tetrahedron with normals and one morph target of `delta_count` deltas, on a
/// node turned 90 degrees about +Z, scaled by 2 and moved.
fn tetra(delta_count: usize) -> String {
    let mut blob = Vec::new();
    let mut views = Vec::new();
    let mut accessors = Vec::new();
    let mut add = |data: &[[f32; 3]], extra: serde_json::Value| {
        let offset = blob.len();
        data.iter()
            .flatten()
            .for_each(|x| blob.extend(x.to_le_bytes()));
        views.push(
            serde_json::json!({"buffer": 0, "byteOffset": offset, "byteLength": 12 * data.len()}),
        );
        let mut a = serde_json::json!({"bufferView": views.len() - 1, "componentType": 5126, "count": data.len(), "type": "VEC3"});
        if let (Some(a), Some(e)) = (a.as_object_mut(), extra.as_object()) {
            a.extend(e.clone());
        }
        accessors.push(a);
        accessors.len() - 1
    };
    let p = add(
        &POS,
        serde_json::json!({"min": [0, 0, 0], "max": [1, 1, 1]}),
    );
    let n = add(&NORMALS, serde_json::json!({}));
    let d = add(&DELTAS[..delta_count], serde_json::json!({}));
    let h = std::f64::consts::FRAC_1_SQRT_2;
    serde_json::json!({
        "asset": {"version": "2.0"},
        "scene": 0, "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0, "rotation": [0, 0, h, h], "scale": [2, 2, 2], "translation": [5, 0, 0]}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": p, "NORMAL": n}, "targets": [{"POSITION": d}]}]}],
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{"byteLength": blob.len(), "uri": format!("data:application/octet-stream;base64,{}", base64::engine::general_purpose::STANDARD.encode(&blob))}],
    })
    .to_string()
}

fn v(a: [f32; 3]) -> Vec3 {
    Vec3::new(a[0] as Real, a[1] as Real, a[2] as Real)
}

#[test]
fn an_unskinned_mesh_gets_its_node_transform_on_normals_and_morphs_too() {
    // Without indices, the first three vertices make the one triangle; all four are read.
    let m = parse(tetra(4).as_bytes(), Path::new("t.gltf")).unwrap();
    // 90 degrees about +Z: (x, y, z) -> (-y, x, z).
    let turn = |a: Vec3| Vec3::new(-a.y, a.x, a.z);
    for (i, p) in POS.iter().enumerate() {
        let want = turn(v(*p)) * 2.0 + Vec3::new(5.0, 0.0, 0.0);
        assert!((m.mesh.positions[i] - want).norm() < 1e-6, "position {i}");
    }
    let Some(Normals::PerVertex(ns)) = &m.mesh.normals else {
        panic!("normals are kept: {:?}", m.mesh.normals);
    };
    for (i, n) in NORMALS.iter().enumerate() {
        let want = turn(v(*n));
        assert!(
            (ns[i] - want).norm() < 1e-6,
            "normal {i}: {} vs {want}",
            ns[i]
        );
    }
    assert_eq!(m.morphs.len(), 1);
    for (i, d) in DELTAS.iter().enumerate() {
        let want = turn(v(*d)) * 2.0;
        assert!((m.morphs[0].deltas[i] - want).norm() < 1e-6, "delta {i}");
    }
}

#[test]
fn a_morph_target_of_another_count_is_refused() {
    let e = parse(tetra(3).as_bytes(), Path::new("t.gltf"))
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with(
            "t.gltf (accessor 2): morph target 0 moves 3 vertices but the primitive has 4"
        ),
        "{e}"
    );
}
