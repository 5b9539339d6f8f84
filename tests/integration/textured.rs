//! A textured reference (vertices split at UV seams, UVs, a material with an embedded
//! texture): it fits like the same surface without seams, and every body written from it is
//! textured the same way, with its seams closed.

pub(crate) mod images;

use crate::common;
use populace::fit::{self, FitConfig};
use populace::geom::Vec3;
use populace::io;
use populace::job::Job;
use populace::model::Model;
use serde_json::Value;
use std::collections::HashMap;

/// The JSON chunk of a GLB and its POSITION and NORMAL per file vertex.
pub(crate) fn glb_json_and_vertices(bytes: &[u8]) -> (Value, Vec<[f32; 3]>, Vec<[f32; 3]>) {
    let len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let json: Value = serde_json::from_slice(&bytes[20..20 + len]).unwrap();
    let bin = &bytes[20 + len + 8..];
    let attr = |name: &str| -> Vec<[f32; 3]> {
        let a = &json["accessors"][json["meshes"][0]["primitives"][0]["attributes"][name]
            .as_u64()
            .unwrap() as usize];
        let v = &json["bufferViews"][a["bufferView"].as_u64().unwrap() as usize];
        let off = v["byteOffset"].as_u64().unwrap_or(0) as usize;
        (0..a["count"].as_u64().unwrap() as usize)
            .map(|i| {
                let f = |k: usize| {
                    let o = off + (i * 3 + k) * 4;
                    f32::from_le_bytes(bin[o..o + 4].try_into().unwrap())
                };
                [f(0), f(1), f(2)]
            })
            .collect()
    };
    let (p, n) = (attr("POSITION"), attr("NORMAL"));
    (json, p, n)
}

fn dist(a: [f32; 3], b: [f32; 3]) -> f64 {
    (0..3)
        .map(|k| (a[k] as f64 - b[k] as f64).powi(2))
        .sum::<f64>()
        .sqrt()
}

fn key(p: &Vec3) -> [u64; 3] {
    [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()]
}

#[test]
fn a_textured_reference_normalizes_like_the_same_surface_without_seams() {
    let Some(mh) = common::makehuman() else {
        return;
    };
    let textured = io::load(mh.join("reference-textured.glb")).unwrap();
    let plain = io::load(mh.join("reference.glb")).unwrap();
    let layout = textured.layout.as_ref().expect("a layout");
    assert_eq!(layout.file_vertex_count(), 14_517);
    assert_eq!(textured.mesh.vertex_count(), plain.mesh.vertex_count());
    assert!(
        textured.mesh.edge_topology().is_closed(),
        "welded, the surface is closed"
    );
    assert_eq!(textured.mesh.connected_components().1, 1);
    // The welded vertices are reference.glb's, in another order.
    let plain_index: HashMap<[u64; 3], usize> = plain
        .mesh
        .positions
        .iter()
        .enumerate()
        .map(|(i, p)| (key(p), i))
        .collect();
    let to_plain: Vec<usize> = textured
        .mesh
        .positions
        .iter()
        .map(|p| plain_index[&key(p)])
        .collect();
    // The sidecar's first copies land on the plain reference's landmark vertices.
    let (tl, pl) = (
        textured.landmarks.as_ref().unwrap(),
        plain.landmarks.as_ref().unwrap(),
    );
    for (name, a) in &tl.landmarks {
        let (populace::landmarks::Anchor::Vertex(t), populace::landmarks::Anchor::Vertex(p)) =
            (a, &pl.landmarks[name])
        else {
            panic!("{name} is a vertex in both");
        };
        assert_eq!(to_plain[*t as usize], *p as usize, "{name}");
    }

    let example = io::load(mh.join("examples-low/body_000.obj")).unwrap();
    let cfg = FitConfig::default();
    let nt = fit::normalize(&textured, &example, &cfg, &Job::silent()).unwrap();
    let np = fit::normalize(&plain, &example, &cfg, &Job::silent()).unwrap();
    let worst = nt
        .rest
        .iter()
        .enumerate()
        .map(|(i, p)| (p - np.rest[to_plain[i]]).norm())
        .fold(0.0, f64::max);
    println!(
        "textured vs plain reference, normalized body_000: {:.6} mm apart at most",
        worst * 1e3
    );
    assert!(worst < 1e-4, "{} mm apart", worst * 1e3);

    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("body_000.glb");
    io::save(&nt.model(&textured).unwrap(), &out).unwrap();
    let bytes = std::fs::read(&out).unwrap();
    let (json, pos, nrm) = glb_json_and_vertices(&bytes);
    assert_eq!(pos.len(), 14_517, "the file's own vertices");
    // Every copy of a vertex sits where its first copy is, with the same normal.
    let first = layout.first_copies(textured.mesh.vertex_count());
    let (mut seam, mut normal) = (0.0f64, 0.0f64);
    for (f, &w) in layout.welded.iter().enumerate() {
        let g = first[w as usize] as usize;
        seam = seam.max(dist(pos[f], pos[g]));
        normal = normal.max(dist(nrm[f], nrm[g]));
    }
    assert!(seam < 1e-5, "seam copies {} mm apart", seam * 1e3);
    assert!(normal < 1e-6, "seam normals differ by {normal}");
    let prim = &json["meshes"][0]["primitives"][0];
    assert!(prim["attributes"]["TEXCOORD_0"].is_u64(), "{prim}");
    assert_eq!(prim["material"], 0);
    assert_eq!(json["materials"][0]["name"], "skin");
    let tex = &json["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["index"];
    let img = &json["textures"][tex.as_u64().unwrap() as usize]["source"];
    let image = &json["images"][img.as_u64().unwrap() as usize];
    assert!(image["bufferView"].is_u64(), "embedded: {image}");
    assert_eq!(image["mimeType"], "image/png");
    // Read back, it is the same textured body.
    let back = io::load(&out).unwrap();
    assert_eq!(back.layout.as_ref().unwrap().welded, layout.welded);
    assert_eq!(back.look, textured.look);
    assert_eq!(back.landmarks.as_ref().unwrap().landmarks, tl.landmarks);
}

/// A textured body (the reference rigged at other positions, as synthesis makes them).
fn textured_body(mh: &std::path::Path) -> Model {
    let reference = io::load(mh.join("reference-textured.glb")).unwrap();
    let rigger = populace::synth::Rigger::new(reference.clone()).unwrap();
    let wider: Vec<Vec3> = reference
        .mesh
        .positions
        .iter()
        .map(|p| Vec3::new(p.x * 1.1, p.y, p.z * 1.05))
        .collect();
    rigger.rig(wider, "wide").unwrap()
}

#[test]
fn a_textured_body_goes_to_obj_with_vt_and_mtl_and_back_to_glb() {
    let Some(mh) = common::makehuman() else {
        return;
    };
    let body = textured_body(&mh);
    let dir = tempfile::tempdir().unwrap();
    let obj = dir.path().join("wide.obj");
    io::save(&body, &obj).unwrap();
    let text = std::fs::read_to_string(&obj).unwrap();
    assert!(text.contains("mtllib wide.mtl\n"));
    assert_eq!(
        text.lines().filter(|l| l.starts_with("vt ")).count(),
        14_517
    );
    assert!(text.lines().any(|l| l.starts_with("usemtl skin")));
    let mtl = std::fs::read_to_string(dir.path().join("wide.mtl")).unwrap();
    assert!(
        mtl.contains("newmtl skin") && mtl.contains("map_Kd checker.png"),
        "{mtl}"
    );
    assert!(dir.path().join("checker.png").exists());

    let back = io::load(&obj).unwrap();
    assert_eq!(back.mesh.vertex_count(), body.mesh.vertex_count());
    let (a, b) = (back.layout.as_ref().unwrap(), body.layout.as_ref().unwrap());
    assert_eq!(a.file_vertex_count(), b.file_vertex_count());
    let look = back.look.as_ref().unwrap();
    let (img, _) = look.base_color(0).unwrap().texture.unwrap();
    assert_eq!(img.bytes, body.look.as_ref().unwrap().images[0].bytes);
    // The same UV at the same place, corner by corner, within the OBJ's 8 decimals.
    for (ta, tb) in a.triangles.iter().zip(&b.triangles).take(500) {
        for k in 0..3 {
            let (ua, ub) = (a.uvs[0][ta[k] as usize], b.uvs[0][tb[k] as usize]);
            assert!((ua[0] - ub[0]).abs() < 1e-6 && (ua[1] - ub[1]).abs() < 1e-6);
        }
    }
    let glb = dir.path().join("again.glb");
    io::save(&back, &glb).unwrap();
    let (json, pos, _) = glb_json_and_vertices(&std::fs::read(&glb).unwrap());
    assert_eq!(pos.len(), 14_517);
    assert!(json["meshes"][0]["primitives"][0]["attributes"]["TEXCOORD_0"].is_u64());
    assert_eq!(json["images"].as_array().unwrap().len(), 1);
    // The OBJ's texture is a file: copied beside the GLB and named by it.
    assert_eq!(json["images"][0]["uri"], "checker.png");
}

#[test]
fn render_draws_the_checker_and_flat_keeps_the_clay() {
    let Some(mh) = common::makehuman() else {
        return;
    };
    use populace::render::{Camera, RenderOptions, View, render_model};
    let body = textured_body(&mh);
    let opts = RenderOptions::sized(120, 160);
    let cam = Camera::fit(&body.mesh.bounds(), View::Front, opts.aspect());
    let textured = render_model(&body, &cam, &opts).unwrap();
    let flat = render_model(
        &body,
        &cam,
        &RenderOptions {
            textured: false,
            ..opts.clone()
        },
    )
    .unwrap();
    let sum =
        |p: &tiny_skia::PremultipliedColorU8| p.red() as i32 + p.green() as i32 + p.blue() as i32;
    let (mut differ, mut darker) = (0, 0);
    for (a, b) in textured.pixels().iter().zip(flat.pixels()) {
        differ += usize::from(a != b);
        // The checker's dark lines: far darker than the clay under the same light.
        darker += usize::from(sum(b) - sum(a) > 150);
    }
    assert!(differ > 2000, "{differ} pixels differ");
    assert!(darker > 200, "{darker} pixels on the checker's lines");
}
