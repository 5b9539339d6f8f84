//! The workstation on textured models: a project of MakeHuman's `reference-textured.glb` as
//! the reference and as an example, seams and all (the preview's flat key, `lm NAME save`
//! naming the file's own vertices), and a database whose reference's texture is a file
//! (`images` deciding how export and batch store it).

use super::{app, draw};
use crate::common;
use populace::command::Command;
use populace::job::Job;
use populace::landmarks::Anchor;
use populace::render::cells::ColorMode;
use populace::session::Session;
use populace::tui::app::{App, Screen};
use populace::tui::console::Commands;
use populace::tui::jobs::Jobs;
use populace::tui::preview::Source;
use populace::tui::theme::Theme;
use ratatui::Terminal;
use ratatui::backend::TestBackend;
use ratatui::crossterm::event::{KeyCode, KeyEvent};
use std::path::{Path, PathBuf};

/// A project of the textured reference and one example `skin_000.glb`, the same file.
fn project(mh: &Path, name: &str) -> PathBuf {
    let dir = super::project(name);
    for e in std::fs::read_dir(&dir).unwrap().flatten() {
        std::fs::remove_file(e.path()).unwrap();
    }
    for (from, to) in [
        ("reference-textured.glb", "reference.glb"),
        (
            "reference-textured.landmarks.json",
            "reference.landmarks.json",
        ),
        ("reference-textured.glb", "skin_000.glb"),
        (
            "reference-textured.landmarks.json",
            "skin_000.landmarks.json",
        ),
    ] {
        std::fs::copy(mh.join(from), dir.join(to)).unwrap();
    }
    dir
}

/// The colours of the preview's cells.
fn cells(a: &App) -> Vec<String> {
    let mut t = Terminal::new(TestBackend::new(80, 24)).unwrap();
    t.draw(|f| f.render_widget(a, f.area())).unwrap();
    let b = t.backend().buffer().clone();
    (2..22u16)
        .map(|y| {
            (0..40u16)
                .map(|x| format!("{:?}{:?}", b[(x, y)].fg, b[(x, y)].bg))
                .collect()
        })
        .collect()
}

#[test]
fn the_f_key_draws_a_textured_body_in_clay_and_back() {
    let Some(mh) = common::makehuman() else {
        return;
    };
    let dir = project(&mh, "textured-flat");
    let s = Session::open(&dir, None, &Job::silent()).unwrap();
    let mut a = App::with(
        s,
        Theme {
            mode: ColorMode::Ansi256,
        },
        Jobs::inline(),
        Box::new(Commands),
    );
    a.screen = Screen::Preview;
    a.source = Source::Reference;
    let textured = cells(&a);
    a.key(&KeyEvent::from(KeyCode::Char('f')));
    assert!(a.toggles.flat, "f toggles the flat look");
    let flat = cells(&a);
    let changed = textured
        .iter()
        .zip(&flat)
        .map(|(r, s)| {
            r.split(')')
                .zip(s.split(')'))
                .filter(|(x, y)| x != y)
                .count()
        })
        .sum::<usize>();
    assert!(
        changed > 50,
        "{changed} cell colours change without the checker"
    );
    let mut plain = App::with(
        a.session.clone(),
        Theme::plain(),
        Jobs::inline(),
        Box::new(Commands),
    );
    plain.screen = Screen::Preview;
    plain.source = Source::Reference;
    plain.toggles = a.toggles;
    assert!(
        draw(&plain, 80, 24).contains("[flat]"),
        "the caption says so"
    );
    a.key(&KeyEvent::from(KeyCode::Char('f')));
    assert!(!a.toggles.flat);
    assert_eq!(cells(&a), textured, "f again: the texture is back");
    // The key list names it.
    let mut help = app(a.session.clone());
    help.screen = Screen::Preview;
    help.key(&KeyEvent::from(KeyCode::Char('?')));
    let shown = draw(&help, 80, 24);
    assert!(shown.contains("flat (clay) / textured"), "{shown}");
}

#[test]
fn lm_save_of_a_textured_example_names_the_files_own_vertices() {
    let Some(mh) = common::makehuman() else {
        return;
    };
    let dir = project(&mh, "textured-lm-save");
    let mut s = Session::open(&dir, None, &Job::silent()).unwrap();
    let i = s.example_index("skin_000").unwrap();
    let model = s.examples()[i].model.clone().unwrap();
    let layout = model.layout.as_ref().expect("seams: a layout");
    let welded = model.mesh.vertex_count();
    let first = layout.first_copies(welded);
    // A welded vertex whose first copy in the file has another index: a sidecar that named
    // welded vertices would point elsewhere in the file.
    let w = (0..welded).rev().find(|&w| first[w] as usize != w).unwrap();
    let p = model.mesh.positions[w];
    for line in [
        format!("lm skin_000 set head_top {} {} {}", p.x, p.y, p.z),
        "lm skin_000 save".to_string(),
    ] {
        let c = Command::parse(&line, &s).unwrap();
        s.apply(c).unwrap_or_else(|e| panic!("{line}: {e}"));
    }
    let side: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("skin_000.landmarks.json")).unwrap())
            .unwrap();
    let (_, file_positions, _) =
        crate::textured::glb_json_and_vertices(&std::fs::read(dir.join("skin_000.glb")).unwrap());
    assert_eq!(file_positions.len(), layout.file_vertex_count());
    let at = |v: u64| {
        let q = file_positions[v as usize];
        [q[0] as f64, q[1] as f64, q[2] as f64]
    };
    let head = side["landmarks"]["head_top"]["vertex"].as_u64().unwrap();
    assert_eq!(
        head, first[w] as u64,
        "the first copy, not welded vertex {w}"
    );
    assert_eq!(
        at(head),
        [p.x, p.y, p.z],
        "the file's vertex {head} is there"
    );
    // Every vertex the sidecar names is in the file and where the landmark is.
    let lm = s.examples()[i]
        .model
        .as_ref()
        .unwrap()
        .landmarks
        .clone()
        .unwrap();
    let mut checked = 0;
    for (name, a) in &lm.landmarks {
        if let Anchor::Vertex(v) = a {
            let f = side["landmarks"][name]["vertex"].as_u64().unwrap();
            let q = model.mesh.positions[*v as usize];
            assert_eq!(at(f), [q.x, q.y, q.z], "{name}");
            checked += 1;
        }
    }
    for (name, c) in &side["contours"].as_object().unwrap().clone() {
        for v in c["vertices"].as_array().into_iter().flatten() {
            let f = v.as_u64().unwrap();
            assert!((f as usize) < file_positions.len(), "{name}: {f}");
            checked += 1;
        }
    }
    assert!(checked > 100, "{checked} vertices checked");
    // Read back, the sidecar puts head_top on the welded vertex it was set to.
    let back = populace::io::load(dir.join("skin_000.glb")).unwrap();
    assert_eq!(
        back.landmarks.unwrap().landmarks["head_top"],
        Anchor::Vertex(w as u32)
    );
}

#[test]
fn export_and_batch_store_a_textured_body_s_images_as_the_session_says() {
    use crate::textured::images::{POLICIES, check_policy, external_reference, textured_database};
    use populace::session::task::Task;
    let Some(mh) = common::makehuman() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let png = external_reference(&mh, d);
    let db = textured_database(d);
    std::fs::remove_file(d.join("textures/skin.png")).unwrap();
    let mut s = Session::open(&db, None, &Job::silent()).unwrap();
    assert_eq!(
        s.images(),
        populace::io::glb::ImagePolicy::Copy,
        "the default"
    );
    for policy in POLICIES {
        let c = Command::parse(&format!("images {policy}"), &s).unwrap();
        s.apply(c).unwrap();
        let out = d.join(format!("export_{policy}/body.glb"));
        let c = Command::parse(&format!("export {}", out.display()), &s).unwrap();
        assert!(matches!(c, Command::Run(Task::Export(_))));
        let work = super::spawn_command(&mut s, c);
        super::finish(&mut s, work);
        check_policy(policy, &out, &png);
    }
    // The batch too (into the project's batch/, one policy: the folder is shared).
    s.apply(Command::SendToBatch).unwrap();
    let work = super::spawn_command(&mut s, Command::Run(Task::Batch));
    super::finish(&mut s, work);
    let body = std::fs::read_dir(d.join("batch"))
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .find(|p| p.extension().is_some_and(|x| x == "glb"))
        .expect("a body in batch/");
    check_policy("reference", &body, &png);
}
