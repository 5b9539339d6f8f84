//! The landmark editor (issue 12): the `lm` commands on a session of the samples, and the
//! workstation's preview, where `.` selects a landmark and a right click moves it.

use crate::tui::{app, draw, project};
use populace::command::{Command, Effect, LandmarkEdit};
use populace::io;
use populace::job::Job;
use populace::landmarks::Anchor;
use populace::session::Session;
use populace::tui::app::Screen;
use populace::tui::keys::Action;
use ratatui::crossterm::event::{Event, KeyModifiers, MouseButton, MouseEvent, MouseEventKind};

/// `lm EXAMPLE detect` as the workstation runs it: the command hands back work for a worker
/// thread (run here), whose outcome the session then applies.
fn detect(s: &mut Session, example: &str) {
    let Ok(Effect::Spawn(work)) = s.apply(Command::Landmark {
        example: example.into(),
        edit: LandmarkEdit::Detect,
    }) else {
        panic!("lm {example} detect did not start a job");
    };
    let task = work.task.clone();
    let r = work.run(&Job::silent());
    assert!(r.is_ok(), "{:?}", r.err());
    s.apply(Command::Finish(task, r)).unwrap();
}

fn landmark(s: &Session, example: &str, name: &str) -> Option<Anchor> {
    let e = s.examples().iter().find(|e| e.name == example)?;
    e.model
        .as_ref()?
        .landmarks
        .as_ref()?
        .landmarks
        .get(name)
        .copied()
}

#[test]
fn lm_commands_edit_save_and_reload_an_examples_sidecar() {
    let dir = project("lm_commands");
    let mut s = Session::open(&dir, None, &Job::silent()).unwrap();
    let ex = "example_002";
    let run = |s: &mut Session, line: &str| {
        let c = Command::parse(line, s).unwrap_or_else(|e| panic!("{line}: {e}"));
        assert_eq!(c.to_string(), line, "the text form round-trips");
        s.apply(c)
    };
    run(&mut s, &format!("lm {ex} set l_elbow 17")).unwrap();
    assert_eq!(landmark(&s, ex, "l_elbow"), Some(Anchor::Vertex(17)));
    // A typed point snaps to the nearest vertex.
    let model = s.examples()[2].model.clone().unwrap();
    let p = model.mesh.positions[40];
    run(
        &mut s,
        &format!("lm {ex} set nose {:.4} {:.4} {:.4}", p.x, p.y, p.z),
    )
    .unwrap();
    let Some(Anchor::Vertex(v)) = landmark(&s, ex, "nose") else {
        panic!("nose was not added");
    };
    assert!((model.mesh.positions[v as usize] - p).norm() < 1e-3);
    run(&mut s, &format!("lm {ex} rename nose chin")).unwrap();
    assert!(landmark(&s, ex, "nose").is_none() && landmark(&s, ex, "chin").is_some());
    run(&mut s, &format!("lm {ex} delete chin")).unwrap();
    run(&mut s, &format!("lm {ex} delete l_calf")).unwrap();
    // Bad edits say what is wrong and change nothing.
    let too_far = model.mesh.vertex_count() + 5;
    let e = run(&mut s, &format!("lm {ex} set l_elbow {too_far}")).unwrap_err();
    assert!(e.to_string().contains("vertices"), "{e}");
    let e = run(&mut s, &format!("lm {ex} delete chin")).unwrap_err();
    assert!(e.to_string().contains("no landmark or contour"), "{e}");
    assert_eq!(landmark(&s, ex, "l_elbow"), Some(Anchor::Vertex(17)));
    let e = Command::parse("lm example_999 save", &s).unwrap_err();
    assert!(e.to_string().contains("no example named"), "{e}");
    // Saved, the sidecar reloads with the edits; the other examples' are untouched.
    let before = std::fs::read(dir.join("example_003.landmarks.json")).unwrap();
    run(&mut s, &format!("lm {ex} save")).unwrap();
    let back = io::load(dir.join(format!("{ex}.obj"))).unwrap();
    let lm = back.landmarks.unwrap();
    assert_eq!(lm.landmarks["l_elbow"], Anchor::Vertex(17));
    assert!(!lm.contours.contains_key("l_calf"));
    assert_eq!(
        std::fs::read(dir.join("example_003.landmarks.json")).unwrap(),
        before
    );
    // Detection replaces them all and keeps the annotations.
    let notes = lm.annotations.clone();
    detect(&mut s, ex);
    let e = &s.examples()[2];
    let lm = e.model.as_ref().unwrap().landmarks.as_ref().unwrap();
    assert!(lm.landmarks.contains_key("l_elbow") && lm.contours.contains_key("l_calf"));
    assert_eq!(lm.annotations, notes);
    // The convention came from the reference and the other examples, annotated by hand, and
    // the sidecar says so.
    let others = s.examples().len() - 1;
    let source = lm.extra["automatic"]["convention"]
        .as_str()
        .unwrap()
        .to_string();
    assert!(
        source.starts_with(&format!("{} bodies: reference, example_000", others + 1)),
        "{source}"
    );
    let said = &s.log().last().unwrap().text;
    assert!(
        said.contains(&format!("the reference and {others} annotated examples")),
        "{said}"
    );
    // A detected example does not teach the next detection: it was not annotated by hand.
    detect(&mut s, "example_003");
    let said = &s.log().last().unwrap().text;
    assert!(
        said.contains(&format!(
            "the reference and {} annotated examples",
            others - 1
        )),
        "{said}"
    );
}

#[test]
fn a_detection_finishing_after_an_edit_is_dropped_and_says_so() {
    let dir = project("lm_stale");
    let mut s = Session::open(&dir, None, &Job::silent()).unwrap();
    let ex = "example_001";
    let Ok(Effect::Spawn(work)) = s.apply(Command::Landmark {
        example: ex.into(),
        edit: LandmarkEdit::Detect,
    }) else {
        panic!("lm {ex} detect did not start a job");
    };
    // The artist moves a landmark while the worker detects.
    s.apply(Command::parse(&format!("lm {ex} set l_elbow 17"), &s).unwrap())
        .unwrap();
    let task = work.task.clone();
    let r = work.run(&Job::silent());
    s.apply(Command::Finish(task, r)).unwrap();
    assert_eq!(landmark(&s, ex, "l_elbow"), Some(Anchor::Vertex(17)));
    let said = &s.log().last().unwrap().text;
    assert!(
        said.contains("changed while they were being detected") && said.contains("detect` again"),
        "{said}"
    );
    // Started again, it lands.
    detect(&mut s, ex);
    assert_ne!(landmark(&s, ex, "l_elbow"), Some(Anchor::Vertex(17)));
}

#[test]
fn the_workstation_detects_on_a_worker_thread() {
    use populace::tui::app::App;
    use populace::tui::{console::Commands, jobs::Jobs, theme::Theme};
    use std::time::{Duration, Instant};
    let dir = project("lm_worker");
    let s = Session::open(&dir, None, &Job::silent()).unwrap();
    let mut a = App::with(s, Theme::plain(), Jobs::threaded(), Box::new(Commands));
    let ex = "example_004";
    let before = landmark(&a.session, ex, "l_elbow");
    a.apply(Command::parse(&format!("lm {ex} detect"), &a.session).unwrap());
    // The command returns with the job started; the landmarks change when it is done.
    assert_eq!(a.jobs.running().len(), 1, "detection runs as a job");
    for c in a.jobs.wait(Duration::from_secs(120)) {
        a.apply(c);
    }
    a.tick(Instant::now());
    assert!(a.jobs.running().is_empty());
    let after = landmark(&a.session, ex, "l_elbow");
    assert!(
        after.is_some() && after != before,
        "{before:?} -> {after:?}"
    );
    assert!(a.session.unsaved_landmarks().contains(&ex));
    let said = &a.session.log().last().unwrap().text;
    assert!(said.contains("placed automatically"), "{said}");
}

fn right_click(a: &mut populace::tui::app::App, column: u16, row: u16) {
    a.event(&Event::Mouse(MouseEvent {
        kind: MouseEventKind::Down(MouseButton::Right),
        column,
        row,
        modifiers: KeyModifiers::NONE,
    }));
}

/// Where the selected landmark's diamond is drawn.
fn diamond(screen: &str) -> Option<(usize, usize)> {
    screen.lines().enumerate().find_map(|(r, l)| {
        l.chars()
            .position(|c| c == '◆')
            .map(|c| (c, r))
            .filter(|_| !l.contains("· ◆"))
    })
}

#[test]
fn a_right_click_on_the_preview_moves_the_selected_landmark_there() {
    let dir = project("lm_preview");
    let s = Session::open(&dir, None, &Job::silent()).unwrap();
    let mut a = app(s);
    a.screen = Screen::Preview;
    a.act(Action::SelectMark(1));
    let (name, i, n) = a.mark().expect("the example's landmarks");
    assert_eq!(i, 1);
    assert!(n > 10);
    let screen = draw(&a, 120, 40);
    assert!(screen.contains(&format!("◆ {name} 2/{n}")), "{screen}");
    let before = landmark(&a.session, "example_000", &name);
    // The middle of the preview is on the body; the top left corner is not.
    right_click(&mut a, 1, 3);
    assert_eq!(landmark(&a.session, "example_000", &name), before);
    let (col, row) = (40, 20);
    right_click(&mut a, col, row);
    let after = landmark(&a.session, "example_000", &name);
    assert!(
        matches!(after, Some(Anchor::Vertex(_))) && after != before,
        "{before:?} -> {after:?}"
    );
    // The landmark is now drawn where the click was.
    let (c, r) = diamond(&draw(&a, 120, 40)).expect("the diamond is drawn");
    assert!(
        c.abs_diff(col as usize) <= 1 && r.abs_diff(row as usize) <= 1,
        "drawn at {c},{r}, clicked {col},{row}"
    );
    // Quitting with the edit unsaved asks first; a second quit goes.
    a.act(Action::Quit);
    assert!(!a.quit);
    let (err, text) = a.status.clone().unwrap();
    assert!(err && text.contains("lm example_000 save"), "{text}");
    a.act(Action::Quit);
    assert!(a.quit);
    // Saved, it quits at once.
    a.quit = false;
    a.apply(Command::parse("lm example_000 save", &a.session).unwrap());
    assert!(a.session.unsaved_landmarks().is_empty());
    a.act(Action::Quit);
    assert!(a.quit);
}

#[test]
fn an_example_of_the_references_topology_gets_its_landmarks_by_index() {
    let dir = project("lm_same_topology");
    let reference = io::load(dir.join("reference.glb")).unwrap();
    // The reference's own mesh, moved, as a bare example.
    let mut bare = populace::model::Model::new("example_009", reference.mesh.clone());
    for p in &mut bare.mesh.positions {
        p.x += 0.5;
    }
    io::save(&bare, dir.join("example_009.obj")).unwrap();
    let mut s = Session::open(&dir, None, &Job::silent()).unwrap();
    detect(&mut s, "example_009");
    let said = &s.log().last().unwrap().text;
    assert!(said.contains("by vertex index"), "{said}");
    let given = reference.landmarks.as_ref().unwrap();
    assert_eq!(
        landmark(&s, "example_009", "l_elbow"),
        Some(given.landmarks["l_elbow"])
    );
}
