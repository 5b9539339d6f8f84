//! Size limits: each hostile file is refused with a limit or format error naming it, and the
//! process's peak RSS stays far below what reading it whole would take.

use super::measured;
use std::io::Write;
use std::path::Path;

/// Refusing must not read the file into memory: a refusal before any geometry is kept stays
/// under this (a bare `inspect` peaks at about 6 MiB).
const PEAK_MIB: f64 = 48.0;
/// The face-limit case keeps 8 million faces before refusing (about 315 MiB measured): at
/// most this, against the 80 MB file read whole plus its faces.
const FACES_PEAK_MIB: f64 = 400.0;

fn refuses(dir: &Path, file: &Path, want: &str) -> f64 {
    refuses_within(dir, file, want, PEAK_MIB)
}

fn refuses_within(dir: &Path, file: &Path, want: &str, max_mib: f64) -> f64 {
    let m = measured(dir, &["inspect", file.to_str().unwrap()]);
    assert_eq!(m.code, Some(2), "{}: {}", file.display(), m.stderr);
    assert!(
        m.stderr.contains(want),
        "expected {want:?} in {:?}",
        m.stderr
    );
    assert!(m.stderr.contains("what to do:"), "{:?}", m.stderr);
    assert!(
        m.peak_mib < max_mib,
        "{}: peak RSS {:.0} MiB",
        file.display(),
        m.peak_mib
    );
    eprintln!(
        "{}: refused, peak RSS {:.1} MiB",
        file.display(),
        m.peak_mib
    );
    m.peak_mib
}

#[test]
fn a_2gb_obj_is_refused_without_reading_it() {
    let dir = tempfile::tempdir().unwrap();
    // Sparse: 2 GiB long, a few bytes on disk.
    let p = dir.path().join("huge.obj");
    let mut f = std::fs::File::create(&p).unwrap();
    f.write_all(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
        .unwrap();
    f.set_len(2 << 30).unwrap();
    drop(f);
    refuses(
        dir.path(),
        &p,
        "huge.obj: file is 2147483648 bytes (limit 1073741824 bytes)",
    );
}

#[test]
fn a_2gb_obj_streamed_through_a_pipe_stops_at_the_limit() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("stream.obj");
    let c = std::ffi::CString::new(p.to_str().unwrap()).unwrap();
    // SAFETY: a valid NUL-terminated path.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
    // The writer offers 2 GiB of comment lines (nothing kept) and stops when the reader hangs
    // up; the pipe has no size, so only the streamed byte limit can stop it.
    let writer = {
        let p = p.clone();
        std::thread::spawn(move || {
            let mut f = std::fs::OpenOptions::new().write(true).open(&p).unwrap();
            let line = format!("#{}\n", "x".repeat(1022));
            let block = line.repeat(64);
            let mut sent = 0u64;
            while sent < 2 << 30 {
                if f.write_all(block.as_bytes()).is_err() {
                    break;
                }
                sent += block.len() as u64;
            }
            sent
        })
    };
    refuses(
        dir.path(),
        &p,
        "stream.obj: the stream is longer than the limit (limit 1073741824 bytes)",
    );
    let sent = writer.join().unwrap();
    assert!(sent < 2 << 30, "the reader read all {sent} bytes");
}

#[test]
fn ten_million_faces_hit_the_face_limit() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("faces.obj");
    let mut f = std::io::BufWriter::new(std::fs::File::create(&p).unwrap());
    f.write_all(b"v 0 0 0\nv 1 0 0\nv 0 1 0\n").unwrap();
    for _ in 0..10_000_000 {
        f.write_all(b"f 1 2 3\n").unwrap();
    }
    f.into_inner().unwrap().sync_all().unwrap();
    refuses_within(
        dir.path(),
        &p,
        "faces.obj: too many faces (limit 8000000)",
        FACES_PEAK_MIB,
    );
}

/// A GLB: 12-byte header, JSON chunk, optional BIN chunk.
fn glb(json: &str, bin: &[u8]) -> Vec<u8> {
    let mut j = json.as_bytes().to_vec();
    while !j.len().is_multiple_of(4) {
        j.push(b' ');
    }
    let mut out = Vec::new();
    let total = 12 + 8 + j.len() + if bin.is_empty() { 0 } else { 8 + bin.len() };
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(j.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&j);
    if !bin.is_empty() {
        out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(bin);
    }
    out
}

#[test]
fn a_glb_claiming_a_4gb_buffer_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let json = r#"{"asset":{"version":"2.0"},"buffers":[{"byteLength":4294967296}],
        "bufferViews":[{"buffer":0,"byteLength":4294967296}],
        "accessors":[{"bufferView":0,"componentType":5126,"count":357913941,"type":"VEC3","min":[0,0,0],"max":[1,1,1]}],
        "meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],
        "nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}]}"#;
    let p = dir.path().join("claims4g.glb");
    std::fs::write(&p, glb(json, &[0u8; 48])).unwrap();
    refuses(
        dir.path(),
        &p,
        "claims4g.glb (buffer 0): the buffer declares 4294967296 bytes (limit 1073741824 bytes in all buffers)",
    );
}

#[test]
fn a_sidecar_nested_10000_deep_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("deep.obj");
    std::fs::write(&p, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    let deep = format!(
        "{{\"format\":\"landmarks/1\",\"landmarks\":{}{}}}",
        "[".repeat(10_000),
        "]".repeat(10_000)
    );
    std::fs::write(dir.path().join("deep.landmarks.json"), deep).unwrap();
    refuses(dir.path(), &p, "deep.landmarks.json");
    let m = measured(dir.path(), &["inspect", "deep.obj"]);
    assert!(m.stderr.contains("recursion limit"), "{}", m.stderr);
}

#[test]
fn a_gltf_nested_10000_deep_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    // Nesting where the schema expects structure is a type error at the first level.
    let p = dir.path().join("deep.gltf");
    let deep = format!(
        "{{\"asset\":{{\"version\":\"2.0\"}},\"nodes\":{}{}}}",
        "[".repeat(10_000),
        "]".repeat(10_000)
    );
    std::fs::write(&p, deep).unwrap();
    refuses(
        dir.path(),
        &p,
        "deep.gltf:1: invalid glTF JSON: invalid type: sequence",
    );
    // Nesting inside `extras` is kept as raw JSON text, never recursed into (no stack
    // overflow, no tree built).
    let p = dir.path().join("deep_extras.gltf");
    let deep = format!(
        "{{\"asset\":{{\"version\":\"2.0\"}},\"extras\":{}0{}}}",
        "{\"a\":".repeat(10_000),
        "}".repeat(10_000)
    );
    std::fs::write(&p, deep).unwrap();
    refuses(
        dir.path(),
        &p,
        "deep_extras.gltf (at /nodes): the file has no mesh",
    );
}
