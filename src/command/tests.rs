use super::*;
use crate::session::Session;

#[test]
fn text_forms_round_trip_without_a_database() {
    let s = Session::empty("/tmp");
    for line in [
        "set pc2 1.50",
        "nudge pc1 -0.50",
        "reset",
        "random 7",
        "send",
        "clear-batch",
        "undo",
        "threshold 0.950",
        "nudge selection -2",
        "rule min-std 0.7",
        "rule energy 0.99",
        "rule standardized 0.95",
        "rule count 8",
        "normalize all",
        "analyze",
        "map",
        "ga stature",
        "save",
        "export out/a.glb",
        "batch",
        "images embed",
        "images reference",
        "images copy",
        "help",
    ] {
        let c = Command::parse(line, &s).unwrap_or_else(|e| panic!("{line}: {e}"));
        assert_eq!(c.to_string(), line);
    }
}

#[test]
fn bad_lines_say_what_is_wrong() {
    let s = Session::empty("/tmp");
    let msg = |l: &str| Command::parse(l, &s).unwrap_err().to_string();
    assert!(msg("").contains("empty command"));
    assert!(msg("fly away").contains("unknown command \"fly\""));
    assert!(msg("set pc1 lots").contains("\"lots\" is not a number"));
    assert!(msg("reset now").contains("unexpected \"now\""));
    // Parameters need a database to name them.
    assert!(msg("set stature 180").contains("no database"));
    assert!(msg("normalize body_9").contains("no example named"));
    assert!(msg("images").contains("the policy is missing"));
    assert!(msg("images inline").contains("\"inline\" is not an image policy"));
}

#[test]
fn the_image_policy_is_a_session_setting() {
    let mut s = Session::empty("/tmp");
    assert_eq!(s.images(), crate::io::glb::ImagePolicy::Copy, "as --images");
    let c = Command::parse("images embed", &s).unwrap();
    s.apply(c).unwrap();
    assert_eq!(s.images(), crate::io::glb::ImagePolicy::Embed);
    assert!(s.log().last().unwrap().text.contains("embedded"));
}

#[test]
fn sliders_need_a_database_and_the_threshold_is_checked() {
    let mut s = Session::empty("/tmp");
    let e = s
        .apply(Command::SetComponent {
            index: 0,
            sigma: 1.0,
        })
        .unwrap_err();
    assert!(e.to_string().contains("analyze"), "{e}");
    assert_eq!(s.log().len(), 1, "failures are logged");
    // The default is the command line's: every component moving the body by 1 mm or more.
    assert_eq!(s.selection(), crate::pca::Rule::MinStd { mm: 1.0 });
    assert!(s.apply(Command::SetThreshold(1.5)).is_err());
    assert_eq!(
        s.selection(),
        crate::pca::Rule::MinStd { mm: 1.0 },
        "unchanged"
    );
    s.apply(Command::SetThreshold(0.9)).unwrap();
    assert_eq!(s.selection(), crate::pca::Rule::Energy { threshold: 0.9 });
    s.apply(Command::NudgeSelection(1)).unwrap();
    assert_eq!(s.selection(), crate::pca::Rule::Energy { threshold: 0.91 });
    let c = Command::parse("rule min-std 2", &s).unwrap();
    s.apply(c).unwrap();
    s.apply(Command::NudgeSelection(1)).unwrap();
    assert_eq!(s.selection(), crate::pca::Rule::MinStd { mm: 1.5 });
    let e = Command::parse("rule min-std -1", &s)
        .unwrap_err()
        .to_string();
    assert!(e.contains("non-negative"), "{e}");
    assert!(s.apply(Command::Run(Task::Analyze)).is_err());
    assert!(matches!(s.apply(Command::Help), Ok(Effect::Text(_))));
}
