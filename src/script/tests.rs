//! Unit tests of the script engine's parts: limits, option maps, multi-line detection, help.

use super::console::is_incomplete;
use super::convert::{Opts, params};
use super::*;

fn incomplete(src: &str) -> bool {
    let e = Engine::new().compile(src).expect_err("does not compile");
    is_incomplete(e.err_type(), e.position(), src)
}

#[test]
fn a_zero_limit_is_refused() {
    assert!(Limits::default().check().is_ok());
    for l in [
        Limits {
            operations: 0,
            ..Limits::default()
        },
        Limits {
            call_depth: 0,
            ..Limits::default()
        },
        Limits {
            map_size: 0,
            ..Limits::default()
        },
    ] {
        let e = l.check().unwrap_err().to_string();
        assert!(e.contains("can be raised but not removed"), "{e}");
    }
}

#[test]
fn open_input_waits_and_broken_input_does_not() {
    assert!(incomplete("fn f(x) {"));
    assert!(incomplete("let a = [1,"));
    assert!(incomplete("let m = #{a: 1,"));
    assert!(incomplete("print(`one\nline"));
    assert!(!incomplete("let = 3;"));
    assert!(!incomplete("let a = [1,; 2]"));
    assert!(!incomplete("fn f(x) { x + }\nlet b = 1;"));
}

#[test]
fn options_reject_unknown_keys_and_wrong_types() {
    let mut m = rhai::Map::new();
    m.insert("bound".into(), Dynamic::from_float(2.0));
    m.insert("steps".into(), Dynamic::from("ten"));
    let mut o = Opts::new(&m, "solve");
    assert_eq!(o.f64("bound").unwrap(), Some(2.0));
    let e = o.finish().unwrap_err().to_string();
    assert!(
        e.contains("\"steps\"") && e.contains("known options: bound"),
        "{e}"
    );
    let mut o = Opts::new(&m, "solve");
    assert!(o.usize("steps").is_err());
    let mut p = rhai::Map::new();
    p.insert("stature".into(), Dynamic::from_int(180));
    assert_eq!(params(&p, "parameter").unwrap()["stature"], 180.0);
    p.insert("waist".into(), Dynamic::from_float(f64::NAN));
    assert!(params(&p, "parameter").is_err(), "NaN is not a parameter");
}

#[test]
fn every_registered_function_is_documented_with_a_signature() {
    let dir = tempfile::tempdir().unwrap();
    let (_, docs) = engine_with_docs(&ScriptConfig::new(dir.path())).unwrap();
    assert!(docs.len() > 40, "{} functions", docs.len());
    for d in docs.iter() {
        assert!(!d.doc.is_empty(), "{} has no help", d.signature);
        assert!(d.signature.contains(d.name.as_str()), "{}", d.signature);
    }
    let text = help_text(&docs, Some("solve"));
    assert!(text.contains("solve(db: Db, params: map) -> map"), "{text}");
    assert!(help_text(&docs, Some("no_such_fn")).contains("no function"));
}
