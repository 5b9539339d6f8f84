//! `populace run` and `populace repl` as a user runs them, and the generated reference.

use crate::common::{populace, root, text};
use std::io::Write;
use std::process::{Command, Stdio};

#[test]
fn run_passes_args_and_exits_0() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("a.rhai"),
        "print(`${args.len()} ${args[0]} ${args[1]}`);\nwrite_text(\"o.txt\", args[1]);\n",
    )
    .unwrap();
    let o = populace(dir.path(), &["run", "a.rhai", "--", "one", "--two"]);
    let (so, se) = text(&o);
    assert!(o.status.success(), "{se}");
    assert_eq!(so, "2 one --two\n");
    assert_eq!(
        std::fs::read_to_string(dir.path().join("o.txt")).unwrap(),
        "--two"
    );
}

#[test]
fn a_script_error_exits_1_with_file_line_col_source_and_caret() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("bad.rhai"),
        "let a = 1;\nlet m = load(\"nothing.obj\");\n",
    )
    .unwrap();
    let o = populace(dir.path(), &["run", "bad.rhai"]);
    let (_, se) = text(&o);
    assert_eq!(o.status.code(), Some(1), "{se}");
    assert!(se.contains("bad.rhai:2:9: "), "{se}");
    assert!(
        se.contains("nothing.obj") && se.contains("what to do"),
        "{se}"
    );
    assert!(
        se.contains(" 2 | let m = load(\"nothing.obj\");\n   |         ^"),
        "{se}"
    );
    // A parse error too.
    std::fs::write(dir.path().join("syntax.rhai"), "let x = ;\n").unwrap();
    let o = populace(dir.path(), &["run", "syntax.rhai"]);
    let (_, se) = text(&o);
    assert_eq!(o.status.code(), Some(1), "{se}");
    assert!(se.contains("syntax.rhai:1:9:") && se.contains("^"), "{se}");
    // A missing script is bad input (2), not a script error.
    let o = populace(dir.path(), &["run", "none.rhai"]);
    let (_, se) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{se}");
    assert!(
        se.contains("none.rhai: No such file or directory") && se.contains("what to do"),
        "{se}"
    );
    // Limits cannot be removed from the command line.
    let o = populace(dir.path(), &["run", "--max-operations", "0", "bad.rhai"]);
    let (_, se) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{se}");
    assert!(
        se.contains("invalid value '0' for '--max-operations <MAX_OPERATIONS>'"),
        "{se}"
    );
    let o = populace(dir.path(), &["run", "--max-call-depth", "0", "bad.rhai"]);
    let (_, se) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{se}");
    assert!(se.contains("0 would remove the limit"), "{se}");
}

#[test]
fn limits_are_raised_by_flags() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("l.rhai"),
        "let x = 0;\nwhile x < 3000000 { x += 1; }\nprint(x);\n",
    )
    .unwrap();
    let o = populace(dir.path(), &["run", "--max-operations", "1000", "l.rhai"]);
    let (_, se) = text(&o);
    assert_eq!(o.status.code(), Some(1));
    assert!(se.contains("too many operations"), "{se}");
    let o = populace(
        dir.path(),
        &["run", "--max-operations", "100000000", "l.rhai"],
    );
    assert_eq!(text(&o).0, "3000000\n");
}

#[test]
#[cfg(unix)]
fn ctrl_c_cancels_a_running_script_with_exit_130() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("spin.rhai"),
        "print(\"started\");\nloop { }\n",
    )
    .unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_populace"))
        .args(["run", "--max-operations", "100000000000000", "spin.rhai"])
        .current_dir(dir.path())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut line = String::new();
    std::io::BufRead::read_line(
        &mut std::io::BufReader::new(child.stdout.take().unwrap()),
        &mut line,
    )
    .unwrap();
    assert_eq!(line, "started\n");
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130));
    let se = String::from_utf8_lossy(&o.stderr);
    assert!(
        se.contains("spin.rhai:2:") && se.contains("cancelled"),
        "{se}"
    );
}

#[test]
fn repl_keeps_scope_takes_multi_line_input_and_helps() {
    let dir = tempfile::tempdir().unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_populace"))
        .args(["repl", "--no-history"])
        .current_dir(dir.path())
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let input = "fn sq(x) {\n  x * x\n}\nlet a = [1,\n 2];\nsq(a[1]) + 1\nhelp load\nnope()\nprint(`a has ${a.len()}`);\nsq(3)\n";
    child
        .stdin
        .take()
        .unwrap()
        .write_all(input.as_bytes())
        .unwrap();
    let o = child.wait_with_output().unwrap();
    let (so, se) = text(&o);
    assert!(o.status.success(), "{se}");
    let lines: Vec<&str> = so.lines().skip(1).collect();
    assert_eq!(lines[0], "5", "{so}");
    assert_eq!(lines[1], "load(path: string) -> Model");
    assert!(
        lines.contains(&"a has 2") && lines.last() == Some(&"9"),
        "{so}"
    );
    assert!(se.contains("nope"), "{se}");
}

#[test]
fn the_script_reference_is_generated_and_current() {
    let want = populace::script::reference_markdown(&populace::script::docs().unwrap());
    let path = root().join("docs/scripting.md");
    if std::env::var("POPULACE_BLESS").is_ok() {
        std::fs::write(&path, &want).unwrap();
    }
    let have = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        have == want,
        "docs/scripting.md is stale: run `populace run --api-docs > docs/scripting.md` (or POPULACE_BLESS=1 cargo test --test integration script)"
    );
    let o = populace(&root(), &["run", "--api-docs"]);
    assert_eq!(text(&o).0, want, "the command prints the same reference");
}
