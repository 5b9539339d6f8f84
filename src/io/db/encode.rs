//! Writing the database.

use super::Database;
use super::meta::{FORMAT, LAYOUT, Meta, ReferenceMeta, VERSION};
use super::tensors::{Tensor, checksum};
use crate::error::{Error, Result};
use crate::io::{glb, sidecar};
use crate::landmarks::Anchor;
use std::collections::{BTreeMap, HashMap};

pub(super) fn to_bytes(db: &Database) -> Result<Vec<u8>> {
    let pca = &db.pca;
    let (m, k, r, n) = (
        pca.dimension(),
        pca.kept(),
        pca.eigenvalues().len(),
        pca.example_count(),
    );
    let reference = &db.reference;
    let v = reference.mesh.vertex_count();
    let mut t: BTreeMap<String, Tensor> = BTreeMap::new();
    let mut put = |name: &str, tensor: Tensor| {
        t.insert(name.to_string(), tensor);
    };
    put("mean", Tensor::f64s(vec![m], pca.mean()));
    put("components", Tensor::f64s(vec![k, m], pca.components()));
    put("eigenvalues", Tensor::f64s(vec![r], pca.eigenvalues()));
    put("energy", Tensor::f64s(vec![r], pca.energy()));
    put("example_coords", Tensor::f64s(vec![n, k], pca.coords()));
    if let Some(s) = pca.standardized_eigenvalues() {
        put("standardized_eigenvalues", Tensor::f64s(vec![s.len()], s));
    }
    let pos: Vec<f64> = reference
        .mesh
        .positions
        .iter()
        .flat_map(|p| [p.x, p.y, p.z])
        .collect();
    put("reference.positions", Tensor::f64s(vec![v, 3], &pos));
    let tri: Vec<u32> = reference.mesh.triangles.iter().flatten().copied().collect();
    put(
        "reference.triangles",
        Tensor::u32s(vec![reference.mesh.triangles.len(), 3], &tri),
    );
    put(
        "reference.glb",
        Tensor::u8s(glb::to_bytes_remembering_images(reference)?),
    );
    let rig = reference.require_rig()?;
    let (mut joints, mut weights) = (Vec::with_capacity(4 * v), Vec::with_capacity(4 * v));
    for i in 0..rig.skin.vertex_count() {
        let (j, w) = rig.skin.top4(i);
        joints.extend_from_slice(&j);
        weights.extend_from_slice(&w);
    }
    put("skin.joints", Tensor::u16s(vec![v, 4], &joints));
    put("skin.weights", Tensor::f32s(vec![v, 4], &weights));
    let sk = &rig.skeleton;
    let b = sk.bone_count();
    let parents: Vec<i32> = sk
        .bones()
        .iter()
        .map(|bn| bn.parent.map_or(-1, |p| p as i32))
        .collect();
    put("skeleton.parents", Tensor::i32s(vec![b], &parents));
    let rows = |ms: &mut dyn Iterator<Item = crate::geom::Mat4>| -> Vec<f64> {
        ms.flat_map(|mat| {
            let mut o = [0.0; 16];
            for r in 0..4 {
                for c in 0..4 {
                    o[r * 4 + c] = mat[(r, c)];
                }
            }
            o
        })
        .collect()
    };
    let rest = rows(&mut sk.bones().iter().map(|bn| bn.rest.matrix()));
    put("skeleton.rest", Tensor::f64s(vec![b, 4, 4], &rest));
    let ibm = rows(&mut sk.inverse_bind().iter().copied());
    put("skeleton.inverse_bind", Tensor::f64s(vec![b, 4, 4], &ibm));
    let mut lm_names = Vec::new();
    let mut lm_json = None;
    if let Some(lm) = &reference.landmarks {
        let mut idx = Vec::new();
        for (name, a) in &lm.landmarks {
            if let Anchor::Vertex(i) = a {
                lm_names.push(name.clone());
                idx.push(*i);
            }
        }
        put("landmarks.vertices", Tensor::u32s(vec![idx.len()], &idx));
        let doc: serde_json::Value =
            serde_json::from_str(&sidecar::to_string(lm)).map_err(|e| {
                Error::invalid("database", format!("landmarks: {e}"), "report this bug")
            })?;
        lm_json = Some(doc);
    }
    for (name, x) in &db.extension_tensors {
        if x.shape.iter().product::<usize>() != x.data.len() || name.is_empty() {
            return Err(Error::invalid(
                "database",
                format!(
                    "extension tensor {name:?} has shape {:?} but {} values",
                    x.shape,
                    x.data.len()
                ),
                "give a non-empty name and as many values as the shape holds",
            ));
        }
        put(
            &format!("ext.{name}"),
            Tensor::f64s(x.shape.clone(), &x.data),
        );
    }
    let meta = Meta {
        format: FORMAT.into(),
        version: VERSION,
        writer: format!("populace {}", env!("CARGO_PKG_VERSION")),
        layout: LAYOUT.into(),
        units: "m".into(),
        vertices: pca.vertex_count(),
        dimension: m,
        components: k,
        eigenvalues: r,
        examples: db.names.clone(),
        selection: pca.selection().clone(),
        reference: ReferenceMeta {
            name: reference.name.clone(),
            vertices: v,
            triangles: reference.mesh.triangles.len(),
            bones: sk.bones().iter().map(|bn| bn.name.clone()).collect(),
            clips: reference.clips.iter().map(|c| c.name.clone()).collect(),
            landmarks: lm_json,
            landmark_vertices: lm_names,
        },
        quality: db.quality.clone(),
        extensions: db.extensions.clone(),
    };
    let json = serde_json::to_string(&meta)
        .map_err(|e| Error::invalid("database", format!("metadata: {e}"), "report this bug"))?;
    let sum = checksum(t.iter().map(|(n, x)| (n.as_str(), x.bytes())), &json);
    let info = HashMap::from([("populace".to_string(), json), ("sha256".to_string(), sum)]);
    safetensors::serialize(t.iter().map(|(n, x)| (n.clone(), x)), Some(info)).map_err(|e| {
        Error::invalid(
            "database",
            format!("safetensors: {e}"),
            "the database is too large for one file",
        )
    })
}
