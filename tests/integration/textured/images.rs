//! `--images copy|embed|reference` end to end: a rigged reference whose texture is a file
//! (`textures/skin.png` beside it), normalized (posed, rigged), put in a database,
//! synthesized and batched under each policy; a missing texture refused with its name; a JPEG texture drawn.

use crate::common::{self, populace, text};
use populace::geom::Vec3;
use populace::io;
use populace::job::Job;
use populace::model::ImageSource;
use serde_json::{Value, json};
use std::path::{Path, PathBuf};

/// The image's URI in the reference made by [`external_reference`].
const URI: &str = "textures/skin.png";

/// The JSON and binary chunks of a GLB.
fn glb_split(bytes: &[u8]) -> (Value, Vec<u8>) {
    let len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let json = serde_json::from_slice(&bytes[20..20 + len]).unwrap();
    (json, bytes[20 + len + 8..].to_vec())
}

/// A GLB of `json` and `bin` (`bin` already padded to 4 bytes).
fn glb_pack(json: &Value, bin: &[u8]) -> Vec<u8> {
    let mut j = serde_json::to_vec(json).unwrap();
    while !j.len().is_multiple_of(4) {
        j.push(b' ');
    }
    let total = 12 + 8 + j.len() + 8 + bin.len();
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(j.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&j);
    out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(bin);
    out
}

/// The `images` entry of the GLB at `path`, and the bytes of its buffer view when embedded.
fn image_of(path: &Path) -> (Value, Option<Vec<u8>>) {
    let (json, bin) = glb_split(&std::fs::read(path).unwrap());
    let images = json["images"].as_array().expect("an images list");
    assert_eq!(images.len(), 1, "{}", path.display());
    let img = images[0].clone();
    let bytes = img["bufferView"].as_u64().map(|v| {
        let v = &json["bufferViews"][v as usize];
        let off = v["byteOffset"].as_u64().unwrap_or(0) as usize;
        bin[off..off + v["byteLength"].as_u64().unwrap() as usize].to_vec()
    });
    (img, bytes)
}

/// `reference-textured.glb` (and its sidecar) as `dir/ref.glb` with its texture moved out to
/// `dir/textures/skin.png`; returns the texture's bytes.
pub(crate) fn external_reference(mh: &Path, dir: &Path) -> Vec<u8> {
    let (mut json, bin) = glb_split(&std::fs::read(mh.join("reference-textured.glb")).unwrap());
    let view = &json["bufferViews"][json["images"][0]["bufferView"].as_u64().unwrap() as usize];
    let off = view["byteOffset"].as_u64().unwrap_or(0) as usize;
    let png = bin[off..off + view["byteLength"].as_u64().unwrap() as usize].to_vec();
    assert_eq!(&png[1..4], b"PNG");
    let name = json["images"][0]["name"].clone();
    json["images"][0] = json!({ "uri": URI, "name": name });
    std::fs::create_dir_all(dir.join("textures")).unwrap();
    std::fs::write(dir.join(URI), &png).unwrap();
    std::fs::write(dir.join("ref.glb"), glb_pack(&json, &bin)).unwrap();
    std::fs::copy(
        mh.join("reference-textured.landmarks.json"),
        dir.join("ref.landmarks.json"),
    )
    .unwrap();
    png
}

/// `dir/db.safetensors`: a small database of the reference [`external_reference`] wrote
/// (which it needs), stretched four ways.
pub(crate) fn textured_database(dir: &Path) -> PathBuf {
    let reference = io::load(dir.join("ref.glb")).unwrap();
    let bodies: Vec<Vec<Vec3>> = (0..4)
        .map(|k| {
            let k = k as f64;
            reference
                .mesh
                .positions
                .iter()
                .map(|p| {
                    Vec3::new(
                        p.x * (1.0 + 0.04 * k),
                        p.y * (1.0 + 0.01 * (k % 2.0)),
                        p.z * (1.0 - 0.03 * k + 0.01 * k * k),
                    )
                })
                .collect()
        })
        .collect();
    let refs: Vec<&[Vec3]> = bodies.iter().map(Vec::as_slice).collect();
    let pca = populace::pca::Pca::fit(&refs, &Default::default(), &Job::silent()).unwrap();
    let names = (0..4).map(|i| format!("wide_{i}")).collect();
    let db = populace::io::db::Database::new(pca, names, reference, None).unwrap();
    let path = dir.join("db.safetensors");
    db.save(&path).unwrap();
    path
}

/// The PNG files in `dir` (not below it).
fn pngs(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".png"))
        .collect();
    v.sort();
    v
}

/// What `--images POLICY` must have written for the body at `glb`: the texture embedded,
/// copied beside it as `skin.png`, or referenced by its URI with nothing copied.
pub(crate) fn check_policy(policy: &str, glb: &Path, png: &[u8]) {
    let (img, embedded) = image_of(glb);
    let folder = glb.parent().unwrap();
    let shown = format!("{policy}: {} {img}", glb.display());
    match policy {
        "embed" => {
            assert_eq!(embedded.as_deref(), Some(png), "{shown}");
            assert_eq!(img["mimeType"], "image/png", "{shown}");
            assert!(img.get("uri").is_none(), "{shown}");
            assert!(pngs(folder).is_empty(), "{shown}: {:?}", pngs(folder));
        }
        "copy" => {
            assert_eq!(img["uri"], "skin.png", "{shown}");
            assert!(embedded.is_none(), "{shown}");
            assert_eq!(
                std::fs::read(folder.join("skin.png")).unwrap(),
                png,
                "{shown}"
            );
        }
        "reference" => {
            assert_eq!(img["uri"], URI, "{shown}");
            assert!(embedded.is_none(), "{shown}");
            assert!(pngs(folder).is_empty(), "{shown}: {:?}", pngs(folder));
            assert!(!folder.join("textures").exists(), "{shown}");
        }
        _ => unreachable!(),
    }
}

pub(crate) const POLICIES: [&str; 3] = ["embed", "copy", "reference"];

#[test]
fn normalize_stores_an_external_texture_as_asked_and_refuses_a_missing_one() {
    let Some(mh) = common::makehuman() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let png = external_reference(&mh, d);
    let reference = io::load(d.join("ref.glb")).unwrap();
    let look = reference.look.as_ref().unwrap();
    assert!(
        matches!(&look.images[0].source, ImageSource::External { uri, .. } if uri == URI),
        "{:?}",
        look.images[0].source
    );
    let example = mh.join("examples-low/body_000.obj");
    let example = example.to_str().unwrap();
    for policy in POLICIES {
        let out = format!("out_{policy}");
        let o = populace(
            d,
            &[
                "normalize",
                "--reference",
                "ref.glb",
                "--out",
                &out,
                "--images",
                policy,
                example,
            ],
        );
        assert!(o.status.success(), "{policy}: {:?}", text(&o));
        check_policy(policy, &d.join(&out).join("body_000.glb"), &png);
    }
    // `pose` and `rig` take the flag too.
    for (args, policy, out) in [
        (
            vec!["pose", "ref.glb", "--clip", "walk", "--time", "0.25"],
            "reference",
            "posed/posed.glb",
        ),
        (
            vec!["rig", "--reference", "ref.glb", "out_copy/body_000.glb"],
            "embed",
            "rigged/body_000.glb",
        ),
    ] {
        std::fs::create_dir_all(d.join(out).parent().unwrap()).unwrap();
        let o = populace(d, &[&args[..], &["--images", policy, out]].concat());
        assert!(o.status.success(), "{args:?}: {:?}", text(&o));
        check_policy(policy, &d.join(out), &png);
    }
    // Copied, the body reads back with its texture; referenced from another folder, the URI
    // does not resolve there, and reading it says which texture is missing.
    let copied = io::load(d.join("out_copy/body_000.glb")).unwrap();
    assert_eq!(copied.look.unwrap().images[0].bytes.as_slice(), png);
    let o = populace(d, &["convert", "out_reference/body_000.glb", "again.glb"]);
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    for want in ["body_000.glb", "/images/0", URI, "what to do:"] {
        assert!(err.contains(want), "{want:?} in {err}");
    }
    assert!(!d.join("again.glb").exists());

    // The reference's texture gone: refused before anything is written.
    std::fs::remove_file(d.join(URI)).unwrap();
    let o = populace(
        d,
        &[
            "normalize",
            "--reference",
            "ref.glb",
            "--out",
            "out_missing",
            example,
        ],
    );
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    for want in ["ref.glb", "/images/0", URI, "is not there", "what to do:"] {
        assert!(err.contains(want), "{want:?} in {err}");
    }
    assert!(!d.join("out_missing").exists(), "nothing written");
    let leftovers: Vec<_> = std::fs::read_dir(d)
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[test]
fn synthesize_and_batch_from_a_database_store_its_external_texture_as_asked() {
    let Some(mh) = common::makehuman() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let png = external_reference(&mh, d);
    textured_database(d);
    // The database holds the texture and remembers where it came from.
    let back = populace::io::db::Database::load(d.join("db.safetensors")).unwrap();
    let img = &back.reference().look.as_ref().unwrap().images[0];
    assert_eq!(img.bytes.as_slice(), png);
    assert!(
        matches!(&img.source, ImageSource::External { uri, .. } if uri == URI),
        "{:?}",
        img.source
    );
    // Without the texture file: the database is self-contained.
    std::fs::remove_file(d.join(URI)).unwrap();
    for policy in POLICIES {
        let folder = format!("hero_{policy}");
        std::fs::create_dir(d.join(&folder)).unwrap();
        let out = format!("{folder}/hero.glb");
        let o = populace(
            d,
            &[
                "synthesize",
                "--db",
                "db.safetensors",
                "--y",
                "1",
                "--images",
                policy,
                &out,
            ],
        );
        assert!(o.status.success(), "{policy}: {:?}", text(&o));
        check_policy(policy, &d.join(&out), &png);

        let crowd = format!("crowd_{policy}");
        let o = populace(
            d,
            &[
                "batch",
                "--db",
                "db.safetensors",
                "--out",
                &crowd,
                "--count",
                "2",
                "--no-sheet",
                "--images",
                policy,
            ],
        );
        assert!(o.status.success(), "{policy}: {:?}", text(&o));
        let mut made = 0;
        for e in std::fs::read_dir(d.join(&crowd)).unwrap().flatten() {
            if e.path().extension().is_some_and(|x| x == "glb") {
                check_policy(policy, &e.path(), &png);
                made += 1;
            }
        }
        assert_eq!(made, 2, "{policy}");
    }
}

/// The checker texture of `body` re-encoded as JPEG.
fn as_jpeg(png: &[u8]) -> Vec<u8> {
    let rgb = image::load_from_memory(png).unwrap().to_rgb8();
    let mut out = Vec::new();
    image::codecs::jpeg::JpegEncoder::new_with_quality(&mut out, 90)
        .encode_image(&rgb)
        .unwrap();
    out
}

#[test]
fn a_jpeg_texture_is_drawn_embedded_and_from_a_file() {
    let Some(mh) = common::makehuman() else {
        return;
    };
    use populace::render::{Camera, RenderOptions, View, render_model};
    let mut body = super::textured_body(&mh);
    let look = body.look.as_mut().unwrap();
    let jpeg = as_jpeg(&look.images[0].bytes);
    assert_eq!(&jpeg[..3], [0xFF, 0xD8, 0xFF], "a JPEG");
    let png_body = body.clone();
    let look = body.look.as_mut().unwrap();
    look.images[0].bytes = std::sync::Arc::new(jpeg.clone());
    look.images[0].mime = "image/jpeg".into();
    // Written and read back: embedded with its type in a GLB, a `.jpg` beside an OBJ.
    let dir = tempfile::tempdir().unwrap();
    let glb = dir.path().join("jpeg.glb");
    io::save(&body, &glb).unwrap();
    let (img, bytes) = image_of(&glb);
    assert_eq!(img["mimeType"], "image/jpeg");
    assert_eq!(bytes.as_deref(), Some(jpeg.as_slice()));
    let obj = dir.path().join("jpeg.obj");
    io::save(&body, &obj).unwrap();
    let mtl = std::fs::read_to_string(dir.path().join("jpeg.mtl")).unwrap();
    let jpg: PathBuf = mtl
        .lines()
        .find_map(|l| l.strip_prefix("map_Kd "))
        .map(|n| dir.path().join(n))
        .unwrap();
    assert!(jpg.extension().is_some_and(|e| e == "jpg"), "{mtl}");
    assert_eq!(std::fs::read(&jpg).unwrap(), jpeg);

    let opts = RenderOptions::sized(120, 160);
    let cam = Camera::fit(&body.mesh.bounds(), View::Front, opts.aspect());
    let draw = |m: &populace::Model, textured: bool| {
        render_model(
            m,
            &cam,
            &RenderOptions {
                textured,
                ..opts.clone()
            },
        )
        .unwrap()
    };
    let flat = draw(&png_body, false);
    let with_png = draw(&png_body, true);
    let sum =
        |p: &tiny_skia::PremultipliedColorU8| p.red() as i32 + p.green() as i32 + p.blue() as i32;
    for (what, m) in [
        ("in memory", body.clone()),
        ("from the GLB", io::load(&glb).unwrap()),
        ("from the OBJ's .jpg", io::load(&obj).unwrap()),
    ] {
        let img = draw(&m, true);
        let (mut differ, mut darker, mut unlike_png) = (0, 0, 0);
        for ((a, b), c) in img
            .pixels()
            .iter()
            .zip(flat.pixels())
            .zip(with_png.pixels())
        {
            differ += usize::from(a != b);
            darker += usize::from(sum(b) - sum(a) > 150);
            unlike_png += usize::from((sum(a) - sum(c)).abs() > 60);
        }
        assert!(differ > 2000, "{what}: {differ} pixels differ from clay");
        assert!(
            darker > 200,
            "{what}: {darker} pixels on the checker's lines"
        );
        // The same picture as the PNG's, up to JPEG's loss at the lines' edges.
        assert!(
            unlike_png * 10 < differ,
            "{what}: {unlike_png} of {differ} pixels unlike the PNG's drawing"
        );
    }
}
