//! Round trips and every kind of bad file.

use super::tensors::{Tensor, checksum};
use super::*;
use crate::geom::Mat4;
use crate::job::Job;
use crate::landmarks::{Anchor, Contour, Landmarks};
use crate::mesh::fixtures::cube;
use crate::pca::{Pca, PcaConfig, QualityConfig, Rule, quality};
use crate::rig::{Bone, Rig, Skeleton, SkinWeights, Transform};
use rand::{Rng, SeedableRng};
use safetensors::SafeTensors;
use std::collections::HashMap;

fn reference() -> Model {
    let mesh = cube();
    let bone = |name: &str, parent: Option<usize>, y: f64| Bone {
        name: name.into(),
        parent,
        rest: Transform::from_translation(Vec3::new(0.0, y, 0.0)),
    };
    let sk = Skeleton::new(
        vec![bone("root", None, 0.0), bone("top", Some(0), 0.5)],
        Mat4::identity(),
        None,
    )
    .unwrap();
    let rows = mesh.positions.iter().map(|p| {
        let w = p.y.clamp(0.25, 0.75);
        vec![(0u16, 1.0 - w), (1u16, w)]
    });
    let (skin, _) = SkinWeights::from_influences(rows);
    let mut m = Model::new("cube_ref", mesh);
    m.rig = Some(Rig::new(sk, skin).unwrap());
    let mut lm = Landmarks::default();
    lm.landmarks.insert("head_top".into(), Anchor::Vertex(6));
    lm.landmarks
        .insert("l_toe".into(), Anchor::Point(Vec3::new(0.1, 0.0, 0.2)));
    lm.contours
        .insert("waist".into(), Contour::Vertices(vec![0, 1, 2, 3]));
    lm.annotations.insert("weight".into(), 0.5);
    // As every sidecar read from a file has them (the writer adds them when missing).
    lm.extra.insert("up".into(), serde_json::json!("+y"));
    lm.extra.insert("front".into(), serde_json::json!("+z"));
    m.landmarks = Some(lm);
    m
}

fn database() -> Database {
    let r = reference();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
    let models: Vec<Vec<Vec3>> = (0..6)
        .map(|_| {
            r.mesh
                .positions
                .iter()
                .map(|p| p.map(|c| c + rng.random_range(-0.05..0.05)))
                .collect()
        })
        .collect();
    let refs: Vec<&[Vec3]> = models.iter().map(|m| m.as_slice()).collect();
    let cfg = PcaConfig {
        rule: Rule::Energy { threshold: 0.9 },
        alternatives: true,
        ..Default::default()
    };
    let pca = Pca::fit(&refs, &cfg, &Job::silent()).unwrap();
    let data = crate::pca::DataMatrix::from_models(&refs).unwrap();
    let mut qc = QualityConfig::curves(pca.kept());
    qc.draws = 20;
    let q = quality::evaluate(&data, &pca, &qc, &Job::silent()).unwrap();
    let names = (0..6).map(|i| format!("body_{i}")).collect();
    let mut db = Database::new(pca, names, r, Some(q)).unwrap();
    db.extensions.insert(
        "measurements".into(),
        serde_json::json!({"stature": [0, 6]}),
    );
    db.extension_tensors.insert(
        "map".into(),
        ExtTensor {
            shape: vec![2, 3],
            data: vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0],
        },
    );
    db
}

fn load_err(bytes: &[u8]) -> String {
    Database::from_bytes(bytes, Path::new("x.safetensors"))
        .unwrap_err()
        .to_string()
}

#[test]
fn round_trip_keeps_everything() {
    let db = database();
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("db.safetensors");
    db.save(&p).unwrap();
    let back = Database::load(&p).unwrap();
    assert_eq!(back.pca(), db.pca());
    assert_eq!(back.names(), db.names());
    assert_eq!(back.quality(), db.quality());
    assert_eq!(back.extensions, db.extensions);
    assert_eq!(back.extension_tensors, db.extension_tensors);
    let (a, b) = (back.reference(), db.reference());
    assert_eq!(a.name, b.name);
    assert_eq!(a.mesh.positions, b.mesh.positions);
    assert_eq!(a.mesh.triangles, b.mesh.triangles);
    assert_eq!(a.landmarks, b.landmarks);
    let (ra, rb) = (a.rig.as_ref().unwrap(), b.rig.as_ref().unwrap());
    assert_eq!(ra.skeleton.bone_count(), 2);
    for v in 0..8 {
        let ((ja, wa), (jb, wb)) = (ra.skin.influences(v), rb.skin.influences(v));
        assert_eq!(ja, jb);
        wa.iter()
            .zip(wb)
            .for_each(|(x, y)| assert!((x - y).abs() < 1e-6));
    }
    assert!(back.growth_threshold_mm().is_some());
    // numpy's view: the file is plain safetensors with the documented tensors.
    let bytes = std::fs::read(&p).unwrap();
    let st = SafeTensors::deserialize(&bytes).unwrap();
    for name in [
        "mean",
        "components",
        "example_coords",
        "skin.joints",
        "skeleton.rest",
        "landmarks.vertices",
        "ext.map",
    ] {
        assert!(st.tensor(name).is_ok(), "{name}");
    }
    assert_eq!(
        st.tensor("components").unwrap().shape(),
        &[db.pca().kept(), 24]
    );
}

#[test]
fn truncated_files_say_so() {
    let bytes = database().to_bytes().unwrap();
    for cut in [3, 20, bytes.len() / 2, bytes.len() - 1] {
        let e = load_err(&bytes[..cut]);
        assert!(
            e.contains("truncated") && e.contains("x.safetensors"),
            "{cut}: {e}"
        );
    }
    let mut longer = bytes.clone();
    longer.push(0);
    assert!(load_err(&longer).contains("unexpected bytes"));
    assert!(load_err(b"not a database at all").contains("not a safetensors"));
}

#[test]
fn corruption_and_versions_are_caught() {
    let bytes = database().to_bytes().unwrap();
    let mut flipped = bytes.clone();
    let last = flipped.len() - 3;
    flipped[last] ^= 0x40;
    let e = load_err(&flipped);
    assert!(e.contains("checksum mismatch"), "{e}");
    let text = String::from_utf8_lossy(&bytes).into_owned();
    let at = text
        .find("\\\"version\\\":1")
        .expect("version in the header");
    let mut newer = bytes.clone();
    newer[at + 12] = b'7';
    let e = load_err(&newer);
    assert!(
        e.contains("version 7 is newer") && e.contains("update populace"),
        "{e}"
    );
    newer[at + 12] = b'0';
    assert!(load_err(&newer).contains("older"));
    // A plain safetensors file that is not a database.
    let t = Tensor::f64s(vec![2], &[1.0, 2.0]);
    let plain = safetensors::serialize([("x", &t)], None).unwrap();
    assert!(load_err(&plain).contains("not a populace database"));
}

/// Rewrites one tensor with a consistent checksum, as a buggy writer would.
fn with_tensor(bytes: &[u8], name: &str, replacement: Tensor) -> Vec<u8> {
    let st = SafeTensors::deserialize(bytes).unwrap();
    let (_, meta) = SafeTensors::read_metadata(bytes).unwrap();
    let json = meta.metadata().as_ref().unwrap()["populace"].clone();
    let owned: Vec<(String, Tensor)> = st
        .iter()
        .map(|(n, t)| {
            let t = if n == name {
                replacement.clone()
            } else {
                Tensor::from_raw(t.dtype(), t.shape().to_vec(), t.data().to_vec())
            };
            (n.to_string(), t)
        })
        .collect();
    let sum = checksum(owned.iter().map(|(n, t)| (n.as_str(), t.bytes())), &json);
    let info = HashMap::from([("populace".to_string(), json), ("sha256".to_string(), sum)]);
    safetensors::serialize(owned.iter().map(|(n, t)| (n.clone(), t)), Some(info)).unwrap()
}

#[test]
fn wrong_shapes_and_types_name_the_tensor() {
    let db = database();
    let bytes = db.to_bytes().unwrap();
    // Sanity: the rewriting itself keeps a valid file.
    let same = with_tensor(&bytes, "mean", Tensor::f64s(vec![24], db.pca().mean()));
    assert_eq!(
        Database::from_bytes(&same, Path::new("x")).unwrap().pca(),
        db.pca()
    );
    let short = with_tensor(&bytes, "components", Tensor::f64s(vec![1, 24], &[0.0; 24]));
    let e = load_err(&short);
    assert!(
        e.contains("tensor components") && e.contains("has shape [1, 24]"),
        "{e}"
    );
    let typed = with_tensor(&bytes, "mean", Tensor::f32s(vec![24], &[0.0; 24]));
    assert!(load_err(&typed).contains("has type F32, expected F64"));
    let nan = with_tensor(&bytes, "mean", Tensor::f64s(vec![24], &[f64::NAN; 24]));
    assert!(load_err(&nan).contains("not finite"));
}

#[test]
fn failed_save_keeps_the_previous_file() {
    let mut db = database();
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("db.safetensors");
    db.save(&p).unwrap();
    let before = std::fs::read(&p).unwrap();
    db.extension_tensors.insert(
        "bad".into(),
        ExtTensor {
            shape: vec![5],
            data: vec![1.0],
        },
    );
    assert!(db.save(&p).is_err());
    assert_eq!(std::fs::read(&p).unwrap(), before);
    assert!(
        db.save(dir.path()).is_err(),
        "a folder is not a database path"
    );
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        1,
        "no temp file left"
    );
}

#[test]
fn new_checks_consistency_and_expansion_uses_bones() {
    let db = database();
    let r = reference();
    let e = Database::new(db.pca().clone(), vec!["a".into()], r.clone(), None).unwrap_err();
    assert!(e.to_string().contains("1 names for 6 examples"), "{e}");
    let mut bare = r.clone();
    bare.rig = None;
    assert!(Database::new(db.pca().clone(), db.names().to_vec(), bare, None).is_err());
    let mut p = r.mesh.positions.clone();
    p[7].y += 1.0;
    let ex = db.expansion(&p, 1.0).unwrap();
    assert!(ex.should_grow && ex.worst_region().is_some(), "{ex:?}");
    assert_eq!(ex.threshold_mm, db.growth_threshold_mm().unwrap());
}

#[test]
fn offsets_from_the_file_cannot_overflow() {
    // A tensor ending at u64::MAX: 8 + n + end wraps (or panics in debug) unless checked.
    let p = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/bad/db_offset_overflow.safetensors");
    let bytes = std::fs::read(&p).unwrap();
    let e = load_err(&bytes);
    assert!(
        e.starts_with("x.safetensors (byte 128): truncated: the tensors end at byte 8 + 112 + 18446744073709551615 (past any file) but the file has 128 bytes"),
        "{e}"
    );
    let e = Database::load(&p).unwrap_err().to_string();
    assert!(
        e.contains("db_offset_overflow.safetensors (byte 128): truncated"),
        "{e}"
    );
}

#[test]
fn the_header_is_checked_and_memory_asked_before_reading_the_whole_file() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("db.safetensors");
    database().save(&p).unwrap();
    let len = std::fs::metadata(&p).unwrap().len();
    assert!(super::check_before_reading(&p, Some(10 * len)).is_ok());
    let e = super::check_before_reading(&p, Some(len)).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains(&format!("db.safetensors: the database is {len} bytes"))
            && msg.contains("of memory and 0.0 GiB are available")
            && msg.contains(&format!("(limit {len} bytes of available memory)")),
        "{msg}"
    );
    assert_eq!(e.exit_code(), 2);
    // A 15 GiB sparse file whose header says so: refused without reading it (where the
    // memory would not hold it twice), or on its header alone when the header lies.
    let big = dir.path().join("big.safetensors");
    let header = br#"{"x":{"dtype":"U8","shape":[16106127240],"data_offsets":[0,16106127240]}}"#;
    let mut head = (header.len() as u64).to_le_bytes().to_vec();
    head.extend_from_slice(header);
    std::fs::write(&big, &head).unwrap();
    let f = std::fs::OpenOptions::new().write(true).open(&big).unwrap();
    f.set_len(head.len() as u64 + 16_106_127_240).unwrap();
    let t = std::time::Instant::now();
    let e = super::check_before_reading(&big, Some(8 << 30))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("the database is 16106127") && e.contains("(15.0 GiB)"),
        "{e}"
    );
    f.set_len(head.len() as u64 + 1000).unwrap();
    let e = Database::load(&big).unwrap_err().to_string();
    assert!(e.contains("truncated: the tensors end at byte"), "{e}");
    assert!(t.elapsed() < std::time::Duration::from_secs(5));
}
