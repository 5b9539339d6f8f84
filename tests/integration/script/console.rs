//! The console the REPL and the workstation drive.

use super::config;
use populace::script::{Console, ErrorKind, Reply};

fn console() -> (Console, populace::script::OutputBuffer, tempfile::TempDir) {
    let dir = tempfile::tempdir().unwrap();
    let (cfg, buf) = config(dir.path());
    (Console::new(&cfg).unwrap(), buf, dir)
}

fn value(c: &mut Console, line: &str) -> Option<String> {
    match c.eval(line) {
        Ok(Reply::Value(v)) => v,
        other => panic!("{line:?} gave {other:?}"),
    }
}

#[test]
fn scope_and_functions_persist_between_inputs() {
    let (mut c, buf, _d) = console();
    assert_eq!(value(&mut c, "let x = 20;"), None);
    assert_eq!(value(&mut c, "fn twice(v) { 2 * v }"), None);
    assert_eq!(value(&mut c, "twice(x) + 2").as_deref(), Some("42"));
    assert_eq!(value(&mut c, "fn add(a, b) { a + b }"), None);
    assert_eq!(value(&mut c, "add(twice(1), x)").as_deref(), Some("22"));
    // An error keeps what was defined before it.
    let e = c.eval("let y = nope(1);").unwrap_err();
    assert_eq!(e.kind, ErrorKind::Runtime);
    assert!(e.message.contains("nope"), "{e}");
    assert_eq!(value(&mut c, "x").as_deref(), Some("20"));
    assert_eq!(value(&mut c, "print(\"hi\"); x + 1").as_deref(), Some("21"));
    assert_eq!(buf.take(), vec!["hi"]);
    assert_eq!(c.history().len(), 8);
    assert!(c.variables().contains(&"x".to_string()));
}

#[test]
fn multi_line_input_waits_for_the_end() {
    let (mut c, _b, _d) = console();
    assert_eq!(c.eval("fn sq(v) {").unwrap(), Reply::Incomplete);
    assert!(c.is_pending());
    assert_eq!(
        c.eval("").unwrap(),
        Reply::Incomplete,
        "a blank line inside a body"
    );
    assert_eq!(c.eval("  v * v").unwrap(), Reply::Incomplete);
    assert_eq!(c.eval("}").unwrap(), Reply::Value(None));
    assert_eq!(c.eval("let a = [1,").unwrap(), Reply::Incomplete);
    assert_eq!(c.eval("2, sq(3)];").unwrap(), Reply::Value(None));
    assert_eq!(value(&mut c, "a").as_deref(), Some("[1, 2, 9]"));
    assert_eq!(c.eval("let m = #{a: 1,").unwrap(), Reply::Incomplete);
    c.discard_pending();
    assert!(!c.is_pending());
    let h = c.history();
    assert_eq!(
        h[h.len() - 2],
        "let a = [1,\n2, sq(3)];",
        "one entry per input: {h:?}"
    );
    assert_eq!(h[h.len() - 1], "a");
    // A real syntax error is reported, not waited on.
    let e = c.eval("let = 3;").unwrap_err();
    assert_eq!(e.kind, ErrorKind::Parse);
    assert_eq!(e.line, Some(1));
    assert!(!c.is_pending());
}

#[test]
fn help_lists_signatures_and_explains_one() {
    let (mut c, _b, _d) = console();
    let all = value(&mut c, "help").unwrap();
    for sig in [
        "load(path: string) -> Model",
        "sample(db: Db, n: int, seed: int) -> array",
        "export(model: Model, path: string)",
        "Model.bounds -> map",
    ] {
        assert!(all.contains(sig), "{sig} missing from help:\n{all}");
    }
    let one = value(&mut c, "help solve").unwrap();
    assert!(
        one.contains("solve(db: Db, params: map) -> map") && one.contains("pinned"),
        "{one}"
    );
    assert_eq!(
        value(&mut c, "help(\"bounds\")").unwrap(),
        c.help(Some("bounds"))
    );
    assert!(
        value(&mut c, "help loda")
            .unwrap()
            .contains("no function \"loda\"")
    );
    assert_eq!(
        value(&mut c, "let help_me = 1; help_me").as_deref(),
        Some("1"),
        "not a help command"
    );
}

#[test]
fn the_console_is_send_and_cancellable_from_another_thread() {
    let dir = tempfile::tempdir().unwrap();
    let (mut cfg, _) = config(dir.path());
    cfg.limits.operations = u64::MAX / 2;
    let mut c = Console::new(&cfg).unwrap();
    let cancel = c.cancel_token();
    let h = std::thread::spawn(move || {
        let e = c.eval("let n = 0; loop { n += 1; }").unwrap_err();
        // The next input runs again: eval clears the token first.
        let v = c.eval("40 + 2");
        (e, v)
    });
    std::thread::sleep(std::time::Duration::from_millis(300));
    cancel.cancel();
    let (e, v) = h.join().unwrap();
    assert_eq!(e.kind, ErrorKind::Cancelled, "{e}");
    assert_eq!(v.unwrap(), Reply::Value(Some("42".into())));
}
