//! Hostile files (`tests/fixtures/bad/hostile/`): inputs that made the gltf crate's readers
//! panic, hang or allocate without bound, overflowing indices, and what the fuzzers found.
//! Each fails with its asserted message, fast, and writes nothing.

use crate::common::fixture;

const HOSTILE: &[(&str, &str)] = &[
    (
        "count_zero.gltf",
        "count_zero.gltf (accessor 0): POSITION has a count of 0",
    ),
    (
        "node_cycle.gltf",
        "node_cycle.gltf (at /nodes/1/children): the node hierarchy has a cycle (a node is its own ancestor)",
    ),
    (
        "position_u16.gltf",
        "position_u16.gltf (accessor 0): POSITION has elements of U16 Vec3; expected [Vec3] of [F32]",
    ),
    (
        "sparse_billion.gltf",
        "sparse_billion.gltf (accessor 0): POSITION claims 1000000000 elements (limit 4000000)",
    ),
    (
        "stride_short.gltf",
        "stride_short.gltf (accessor 0): the byte stride is shorter than one element",
    ),
    (
        "uri_http.gltf",
        "uri_http.gltf (at /buffers/0): unsupported buffer URI scheme in \"http://example.com/a.bin\"",
    ),
    (
        "uri_not_utf8.gltf",
        "uri_not_utf8.gltf (at /buffers/0): the buffer URI \"%ff%fe.bin\" is not valid percent-encoded UTF-8",
    ),
    // Found by the `glb` fuzz target after 8,090 runs: gltf-json's validation indexed the
    // accessors with POSITION's index before checking it, and panicked.
    (
        "fuzz_glb_position_index.gltf",
        "fuzz_glb_position_index.gltf (at /meshes/0/primitives/0/attributes/POSITION): accessor 1 does not exist (the file has 1)",
    ),
    // Found by the `glb` fuzz target (second run, after 82,104 runs): an animation channel
    // whose target path is not a glTF one passed the gltf crate's validation and its
    // `property()` unwrapped it.
    (
        "fuzz_glb_channel_path.glb",
        "fuzz_glb_channel_path.glb (at /animations/0/channels/5): the channel's target path or its sampler's interpolation is not one glTF defines",
    ),
    (
        "glb_length_short.glb",
        "glb_length_short.glb (byte 8): GLB header declares a length of 4 bytes, shorter than the header itself",
    ),
    (
        "index_i64_min.obj",
        "index_i64_min.obj:4: face index -9223372036854775808 points before the first vertex",
    ),
    (
        "index_past_u32.obj",
        "index_past_u32.obj:4: face index 4294967297 is beyond the 4000000-vertex limit",
    ),
    (
        "negative_vertex.obj",
        "negative_vertex.landmarks.json (at /landmarks/l_toe/vertex): -1 is not a vertex index",
    ),
];

#[test]
fn hostile_files_fail_with_their_message_and_write_nothing() {
    crate::common::assert_conversions_refused("bad/hostile", HOSTILE);
    // Every model in the folder is covered, but the control and the accepted ones below.
    for e in std::fs::read_dir(fixture("bad/hostile")).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().to_string();
        let model = [".obj", ".glb", ".gltf"].iter().any(|x| name.ends_with(x));
        if model && !ACCEPTED.contains(&name.as_str()) {
            assert!(
                HOSTILE.iter().any(|(f, _)| *f == name),
                "fixture {name} has no asserted message"
            );
        }
    }
}

/// Files that load: the control (the hostile glTFs are each one change away from it), and a
/// buffer URI naming `/dev/zero`, of which only the declared 36 bytes are read (the gltf
/// crate's own loader reads such a file until memory runs out).
const ACCEPTED: &[&str] = &["control_triangle.gltf", "uri_dev_zero.gltf"];

#[test]
fn the_control_and_a_dev_zero_buffer_load() {
    for file in ACCEPTED {
        let m = populace::io::load(fixture(&format!("bad/hostile/{file}")))
            .unwrap_or_else(|e| panic!("{file}: {e}"));
        assert_eq!(m.mesh.vertex_count(), 3, "{file}");
    }
}

#[test]
fn an_obj_without_line_breaks_is_refused_at_the_line_limit() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("one_line.obj");
    std::fs::write(&p, format!("v 0 0 0 {}", "1".repeat(3 << 20))).unwrap();
    let e = populace::io::load(&p).unwrap_err().to_string();
    assert!(
        e.contains("one_line.obj:1: line longer than 1048576 bytes"),
        "{e}"
    );
}

/// Found by the `db` fuzz target after 23,580 runs (the same gltf-json panic, reached through
/// the database's embedded reference GLB); the fixture is the fuzzer's input re-sealed with
/// its checksum, as the target does.
#[test]
fn a_database_whose_reference_names_a_missing_accessor_is_refused() {
    let p = fixture("bad/hostile/fuzz_db_reference_position.safetensors");
    let e = populace::io::db::Database::load(&p)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains(
            "fuzz_db_reference_position.safetensors (at /meshes/0/primitives/0/attributes/POSITION): accessor 0 does not exist (the file has 0)"
        ),
        "{e}"
    );
}
