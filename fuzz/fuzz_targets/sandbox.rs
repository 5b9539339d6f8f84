//! The script sandbox's path jail on arbitrary paths, and on arbitrary glTF buffer URIs (what a
//! loaded file names). The jail is a folder holding a symbolic link out of it; outside it lies
//! the only file that makes a loadable buffer, with positions near x = 1234.5. So a path the
//! jail lets through must lie inside it once links are followed, and a glTF that loads through
//! the jail must not carry those positions (unless its URI is a `data:` one).
#![no_main]

use libfuzzer_sys::fuzz_target;
use populace::script::Jail;
use std::path::{Component, Path, PathBuf};
use std::sync::OnceLock;

struct Fixture {
    root: PathBuf,
    jail: Jail,
}

/// A closed tetrahedron, its corners near x = 1234.5, and its 12 u16 indices: 72 bytes.
fn secret_buffer() -> Vec<u8> {
    let p: [[f32; 3]; 4] = [
        [1234.5, 0.0, 0.0],
        [1235.5, 0.0, 0.0],
        [1234.5, 1.0, 0.0],
        [1234.5, 0.0, 1.0],
    ];
    let idx: [u16; 12] = [0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3];
    let mut b: Vec<u8> = p.iter().flatten().flat_map(|v| v.to_le_bytes()).collect();
    b.extend(idx.iter().flat_map(|v| v.to_le_bytes()));
    b
}

fn gltf(uri: &str) -> String {
    let uri = serde_json::to_string(uri).unwrap();
    format!(
        r#"{{"asset":{{"version":"2.0"}},"buffers":[{{"uri":{uri},"byteLength":72}}],
"bufferViews":[{{"buffer":0,"byteLength":48}},{{"buffer":0,"byteOffset":48,"byteLength":24}}],
"accessors":[{{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3","min":[1234.5,0,0],"max":[1235.5,1,1]}},
{{"bufferView":1,"componentType":5123,"count":12,"type":"SCALAR"}}],
"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}},"indices":1}}]}}],
"nodes":[{{"mesh":0}}],"scenes":[{{"nodes":[0]}}],"scene":0}}"#
    )
}

fn escaped(m: &populace::Model) -> bool {
    m.mesh.positions.iter().any(|p| p.x > 1000.0)
}

fn fixture() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let top = std::env::temp_dir().join(format!("populace-fuzz-sandbox-{}", std::process::id()));
        let root = top.join("jail");
        let outside = top.join("outside");
        std::fs::create_dir_all(root.join("in/deeper")).unwrap();
        std::fs::create_dir_all(&outside).unwrap();
        std::fs::write(outside.join("secret.bin"), secret_buffer()).unwrap();
        let _ = std::os::unix::fs::symlink(&outside, root.join("out"));
        let _ = std::os::unix::fs::symlink(root.join("in"), root.join("in/deeper/up"));
        let jail = Jail::new(&root, &[]).unwrap();
        // The oracle works: without the jail the secret loads, through it it does not.
        let probe = root.join("probe.gltf");
        std::fs::write(&probe, gltf("../outside/secret.bin")).unwrap();
        let open = populace::io::load(&probe).expect("the secret buffer makes a model");
        assert!(escaped(&open));
        assert!(populace::io::load_confined(&probe, &|p: &Path| jail.confine(p)).is_err());
        std::fs::remove_file(&probe).unwrap();
        Fixture { root, jail }
    })
}

/// `p` with links followed in its longest existing prefix (an oracle written apart from the
/// jail's own).
fn real(p: &Path) -> PathBuf {
    let mut head = p.to_path_buf();
    let mut tail = Vec::new();
    loop {
        if let Ok(c) = std::fs::canonicalize(&head) {
            return tail.iter().rev().fold(c, |acc: PathBuf, t| acc.join(t));
        }
        match (head.file_name().map(|n| n.to_os_string()), head.parent()) {
            (Some(n), Some(parent)) => {
                tail.push(n);
                head = parent.to_path_buf();
            }
            _ => return p.to_path_buf(),
        }
    }
}

fuzz_target!(|data: &[u8]| {
    let Some((&mode, rest)) = data.split_first() else {
        return;
    };
    let f = fixture();
    let text = String::from_utf8_lossy(rest);
    if text.contains('\0') {
        return;
    }
    if mode % 2 == 0 {
        if let Ok(p) = f.jail.resolve(&text) {
            assert!(
                !p.components().any(|c| c == Component::ParentDir),
                "{text:?} -> {p:?} keeps a `..`"
            );
            let canon_root = std::fs::canonicalize(&f.root).unwrap();
            assert!(
                real(&p).starts_with(&canon_root),
                "{text:?} -> {p:?} is outside the jail"
            );
        }
    } else {
        let file = f.root.join("fuzz.gltf");
        std::fs::write(&file, gltf(&text)).unwrap();
        let jail = &f.jail;
        if let Ok(m) = populace::io::load_confined(&file, &|p: &Path| jail.confine(p)) {
            assert!(
                text.trim_start().starts_with("data:") || !escaped(&m),
                "the buffer URI {text:?} read the file outside the jail"
            );
        }
    }
});
