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
        "nudge threshold 0.010",
        "normalize all",
        "analyze",
        "map",
        "ga stature",
        "save",
        "export out/a.glb",
        "batch",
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
    assert!(s.apply(Command::SetThreshold(1.5)).is_err());
    s.apply(Command::SetThreshold(0.9)).unwrap();
    assert_eq!(s.threshold(), 0.9);
    s.apply(Command::NudgeThreshold(0.01)).unwrap();
    assert_eq!(s.threshold(), 0.91);
    // Near 1 the steps are ten times finer, and 1 is the end.
    s.apply(Command::SetThreshold(0.99)).unwrap();
    s.apply(Command::NudgeThreshold(0.01)).unwrap();
    assert_eq!(s.threshold(), 0.991);
    s.apply(Command::NudgeThreshold(-0.01)).unwrap();
    assert_eq!(s.threshold(), 0.99);
    s.apply(Command::SetThreshold(1.0)).unwrap();
    s.apply(Command::NudgeThreshold(0.01)).unwrap();
    assert_eq!(s.threshold(), 1.0, "clamped");
    assert!(s.apply(Command::Run(Task::Analyze)).is_err());
    assert!(matches!(s.apply(Command::Help), Ok(Effect::Text(_))));
}
