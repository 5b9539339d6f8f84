//! The sandbox: limits stop runaway scripts cleanly, imports and paths stay inside the jail,
//! print never reaches stdout, the cancel token stops scripts and long core calls.

use super::{config, ok, run_in, run_with};
use crate::common::root;
use populace::script::{self, ErrorKind, Limits};
use std::time::{Duration, Instant};

#[test]
fn an_endless_loop_stops_with_too_many_operations() {
    let dir = tempfile::tempdir().unwrap();
    let t = Instant::now();
    let e = run_in(dir.path(), "let x = 0;\nloop { x += 1; }\n").unwrap_err();
    assert_eq!(e.kind, ErrorKind::Limit);
    assert!(e.message.contains("too many operations"), "{e}");
    assert_eq!(e.line, Some(2));
    assert!(
        t.elapsed() < Duration::from_secs(60),
        "the default limit ends it"
    );
}

#[test]
fn deep_recursion_stops_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let e = run_in(dir.path(), "fn down(n) { down(n + 1) }\ndown(0)\n").unwrap_err();
    assert_eq!(e.kind, ErrorKind::Limit);
    assert!(e.message.contains("stack overflow"), "{e}");
    // Within the limit, recursion works.
    let out = ok(
        dir.path(),
        "fn fact(n) { if n <= 1 { 1 } else { n * fact(n - 1) } }\nprint(fact(20));",
    );
    assert_eq!(out, vec!["2432902008176640000"]);
}

#[test]
fn data_sizes_are_limited_and_limits_can_be_raised_not_removed() {
    let dir = tempfile::tempdir().unwrap();
    let (mut cfg, _) = config(dir.path());
    cfg.limits.array_size = 1000;
    let e = run_with(&cfg, "let a = [];\nfor i in 0..2000 { a.push(i); }\n").unwrap_err();
    assert_eq!(e.kind, ErrorKind::Limit, "{e}");
    cfg.limits.array_size = 5000;
    run_with(&cfg, "let a = [];\nfor i in 0..2000 { a.push(i); }\n").unwrap();
    cfg.limits = Limits {
        string_size: 100,
        ..Limits::default()
    };
    let e = run_with(&cfg, "let s = \"\";\nfor i in 0..200 { s += \"x\"; }\n").unwrap_err();
    assert_eq!(e.kind, ErrorKind::Limit, "{e}");
    cfg.limits = Limits {
        map_size: 10,
        ..Limits::default()
    };
    // Rhai checks a map's size when the map is next used, not on the indexer assignment.
    let e = run_with(
        &cfg,
        "let m = #{};\nfor i in 0..20 { m[`k${i}`] = i; }\nm.len()\n",
    )
    .unwrap_err();
    assert_eq!(e.kind, ErrorKind::Limit, "{e}");
    cfg.limits = Limits {
        operations: 0,
        ..Limits::default()
    };
    let err = script::engine(&cfg).expect_err("a zero limit is refused");
    assert!(
        err.to_string().contains("cannot be removed") || err.to_string().contains("not removed"),
        "{err}"
    );
    cfg.limits = Limits {
        operations: 1000,
        ..Limits::default()
    };
    let e = run_with(&cfg, "let x = 0;\nwhile x < 100000 { x += 1; }\n").unwrap_err();
    assert!(e.message.contains("too many operations"));
}

#[test]
fn import_is_refused_unless_allowed_and_then_stays_in_the_jail() {
    let dir = tempfile::tempdir().unwrap();
    let work = dir.path().join("work");
    std::fs::create_dir_all(&work).unwrap();
    std::fs::write(work.join("lib.rhai"), "fn twice(x) { 2 * x }\n").unwrap();
    std::fs::write(dir.path().join("outside.rhai"), "fn evil() { 1 }\n").unwrap();
    let e = run_in(&work, "import \"lib\" as lib;\nprint(lib::twice(2));\n").unwrap_err();
    assert!(e.message.contains("--allow-import"), "{e}");
    assert_eq!((e.line, e.column), (Some(1), Some(8)));
    let (mut cfg, buf) = config(&work);
    cfg.allow_paths.clear();
    cfg.allow_import = true;
    run_with(&cfg, "import \"lib\" as lib;\nprint(lib::twice(21));\n").unwrap();
    assert_eq!(buf.take(), vec!["42"]);
    let e = run_with(&cfg, "import \"../outside\" as o;\n").unwrap_err();
    assert!(e.message.contains("outside the folders"), "{e}");
}

#[test]
fn paths_outside_the_jail_are_refused_and_catchable() {
    let dir = tempfile::tempdir().unwrap();
    let (mut cfg, buf) = config(dir.path());
    cfg.allow_paths.clear();
    let samples = root().join("samples/example_000.obj");
    let src = format!(
        "let m = \"\";\ntry {{ load(\"{}\"); }} catch (e) {{ m = e; }}\nprint(m);\ntry {{ write_text(\"../escape.txt\", \"x\"); }} catch (e) {{ print(e); }}\nprint(exists(\"/etc/passwd\"));\n",
        samples.display()
    );
    run_with(&cfg, &src).unwrap();
    let out = buf.take();
    assert!(
        out[0].contains("outside the folders") && out[0].contains("--allow-path"),
        "{out:?}"
    );
    assert!(out[1].contains("outside the folders"), "{out:?}");
    assert_eq!(out[2], "false");
    assert!(!dir.path().parent().unwrap().join("escape.txt").exists());
    // Allowed explicitly, the same load works.
    cfg.allow_paths = vec![root().join("samples")];
    run_with(&cfg, &format!("load(\"{}\");", samples.display())).unwrap();
}

#[test]
fn print_and_debug_go_to_the_buffer() {
    let dir = tempfile::tempdir().unwrap();
    let out = ok(
        dir.path(),
        "print(\"one\");\ndebug(2);\nprint(`three ${1 + 2}`);\n",
    );
    assert_eq!(out, vec!["one", "[debug (line 2)] 2", "three 3"]);
}

#[test]
fn the_cancel_token_stops_a_script_and_a_long_core_call() {
    let dir = tempfile::tempdir().unwrap();
    let (mut cfg, _) = config(dir.path());
    cfg.limits.operations = u64::MAX / 2;
    let cancel = cfg.cancel.clone();
    let t = Instant::now();
    let h = std::thread::spawn(move || {
        std::thread::sleep(Duration::from_millis(300));
        cancel.cancel();
    });
    let e = run_with(&cfg, "loop { }\n").unwrap_err();
    h.join().unwrap();
    assert_eq!(e.kind, ErrorKind::Cancelled, "{e}");
    assert!(t.elapsed() < Duration::from_secs(20));
    // Inside normalize: the core's job sees the token.
    cfg.cancel.reset();
    let cancel = cfg.cancel.clone();
    let src = format!(
        "let r = load_reference(\"{0}/reference.glb\");\nlet n = normalize(r, files(\"{0}\", \"obj\"));\nprint(\"not reached\");\n",
        root().join("samples").display()
    );
    let h = std::thread::spawn(move || {
        std::thread::sleep(Duration::from_millis(800));
        cancel.cancel();
    });
    let t = Instant::now();
    let e = run_with(&cfg, &src).unwrap_err();
    h.join().unwrap();
    assert_eq!(e.kind, ErrorKind::Cancelled, "{e}");
    assert!(t.elapsed() < Duration::from_secs(30), "{:?}", t.elapsed());
}

#[test]
fn long_calls_and_the_script_report_progress() {
    let dir = tempfile::tempdir().unwrap();
    let (mut cfg, _) = config(dir.path());
    let seen = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
    let s = seen.clone();
    cfg.progress = Some(std::sync::Arc::new(move |p: &populace::job::Progress| {
        s.lock().unwrap().push((p.done, p.total, p.message.clone()));
    }));
    let src = format!(
        "let r = load_reference(\"{0}/reference.glb\");\nlet n = normalize(r, [\"{0}/example_000.obj\", \"{0}/example_001.obj\"]);\nfor i in 0..4 {{ progress(i + 1, 4); }}\n",
        root().join("samples").display()
    );
    run_with(&cfg, &src).unwrap();
    let seen = seen.lock().unwrap();
    assert!(
        seen.iter()
            .any(|(d, t, m)| *d == 2 && *t == 2 && m.starts_with("normalized")),
        "{seen:?}"
    );
    assert_eq!(seen.last().unwrap(), &(4, 4, "script".to_string()));
}

/// `tests/fixtures/bad/sandbox/`: glTFs inside the working folder whose buffer names a file
/// outside it, with the message `populace run` gives for `load` of each.
const NAMED_OUTSIDE: &[(&str, &str)] = &[
    (
        "buffer_absolute.gltf",
        "buffer_absolute.gltf (at /buffers/0): the buffer's file \"/dev/zero\" is outside the folders this script may use",
    ),
    (
        "buffer_file_uri.gltf",
        "buffer_file_uri.gltf (at /buffers/0): the buffer's file \"/dev/zero\" is outside the folders this script may use",
    ),
    (
        "buffer_parent.gltf",
        "buffer_parent.gltf (at /buffers/0): the buffer's file \"../outside/triangle.bin\" is outside the folders this script may use",
    ),
    (
        "buffer_encoded_parent.gltf",
        "buffer_encoded_parent.gltf (at /buffers/0): the buffer's file \"../outside/triangle.bin\" is outside the folders this script may use",
    ),
];

#[test]
fn a_loaded_file_cannot_name_a_file_outside_the_jail() {
    use crate::common::{fixture, populace, text};
    let dir = tempfile::tempdir().unwrap();
    let work = dir.path().join("work");
    let outside = dir.path().join("outside");
    std::fs::create_dir_all(&work).unwrap();
    std::fs::create_dir_all(&outside).unwrap();
    // The triangle the control's data: URI holds, as a .bin outside the jail.
    let tri: Vec<u8> = [0f32, 0., 0., 1., 0., 0., 0., 1., 0.]
        .iter()
        .flat_map(|x| x.to_le_bytes())
        .collect();
    std::fs::write(outside.join("triangle.bin"), &tri).unwrap();
    let fixtures = fixture("bad/sandbox");
    for e in std::fs::read_dir(&fixtures).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().to_string();
        assert!(
            NAMED_OUTSIDE.iter().any(|(f, _)| *f == name),
            "fixture {name} has no asserted message"
        );
    }
    for (file, want) in NAMED_OUTSIDE {
        std::fs::copy(fixtures.join(file), work.join(file)).unwrap();
        std::fs::write(work.join("evil.rhai"), format!("load(\"{file}\");\n")).unwrap();
        let o = populace(&work, &["run", "evil.rhai"]);
        let (_, err) = text(&o);
        assert_eq!(o.status.code(), Some(1), "{file}: {err}");
        assert!(err.contains(want), "{file}: expected {want:?} in {err:?}");
        assert!(err.contains("--allow-path"), "{file}: {err}");
        // Outside a script the same file loads (the CLI reads what the user names).
        if *file != "buffer_absolute.gltf" && *file != "buffer_file_uri.gltf" {
            let m = populace::io::load(work.join(file)).unwrap();
            assert_eq!(m.mesh.vertex_count(), 3, "{file}");
        }
    }
    // Allowed explicitly, the buffer beside it is read.
    std::fs::write(
        work.join("ok.rhai"),
        "print(load(\"buffer_parent.gltf\").vertex_count);\n",
    )
    .unwrap();
    let o = populace(&work, &["run", "--allow-path", "../outside", "ok.rhai"]);
    assert_eq!(text(&o).0, "3\n", "{}", text(&o).1);
    // data: URIs are fine.
    std::fs::copy(
        fixture("bad/hostile/control_triangle.gltf"),
        work.join("control.gltf"),
    )
    .unwrap();
    std::fs::write(
        work.join("ok.rhai"),
        "print(load(\"control.gltf\").vertex_count);\n",
    )
    .unwrap();
    let o = populace(&work, &["run", "ok.rhai"]);
    assert_eq!(text(&o).0, "3\n", "{}", text(&o).1);
    // A link inside the jail to a model or a sidecar outside it is refused, in load and
    // load_all (a folder's entries are checked too).
    #[cfg(unix)]
    {
        std::fs::copy(
            fixture("bad/hostile/control_triangle.gltf"),
            outside.join("secret.gltf"),
        )
        .unwrap();
        std::fs::write(
            outside.join("secret.landmarks.json"),
            r#"{"format": "landmarks/1", "landmarks": {}}"#,
        )
        .unwrap();
        let sub = work.join("linked");
        std::fs::create_dir_all(&sub).unwrap();
        std::os::unix::fs::symlink(outside.join("secret.gltf"), sub.join("secret.gltf")).unwrap();
        std::fs::write(
            work.join("links.rhai"),
            "try { load_all(\"linked\"); print(\"loaded\"); } catch (e) { print(e); }\n\
             try { load(\"side.gltf\"); print(\"loaded\"); } catch (e) { print(e); }\n",
        )
        .unwrap();
        std::fs::copy(
            fixture("bad/hostile/control_triangle.gltf"),
            work.join("side.gltf"),
        )
        .unwrap();
        std::os::unix::fs::symlink(
            outside.join("secret.landmarks.json"),
            work.join("side.landmarks.json"),
        )
        .unwrap();
        let o = populace(&work, &["run", "links.rhai"]);
        let (out, err) = text(&o);
        assert!(!out.contains("loaded"), "{out}{err}");
        assert!(
            out.contains("linked/secret.gltf\": is outside the folders"),
            "{out}"
        );
        assert!(
            out.contains("side.landmarks.json\": is outside the folders"),
            "{out}"
        );
    }
}
