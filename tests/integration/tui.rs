//! The workstation: every screen at 80x24 and 160x48 as insta snapshots of a deterministic
//! session built on the samples (normalize, analyze, GA, slider moves, all run inline), the
//! session's commands end to end with their files, and the real binary driven in tmux.

mod textured;

use crate::common;
use populace::command::Command;
use populace::job::Job;
use populace::pca::Rule;
use populace::render::cells::ColorMode;
use populace::session::Session;
use populace::session::task::Task;
use populace::tui::app::{App, Screen};
use populace::tui::console::Commands;
use populace::tui::jobs::Jobs;
use populace::tui::keys::Action;
use populace::tui::theme::Theme;
use ratatui::Terminal;
use ratatui::backend::TestBackend;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

/// A fresh copy of the samples (reference and examples, no outputs) under the target dir.
pub(crate) fn project(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("tui")
        .join(name)
        .join("project");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let samples = common::root().join("samples");
    for e in std::fs::read_dir(&samples).unwrap() {
        let p = e.unwrap().path();
        let n = p.file_name().unwrap().to_string_lossy().into_owned();
        if n.starts_with("reference") || n.starts_with("example_") {
            std::fs::copy(&p, dir.join(&n)).unwrap();
        }
    }
    dir
}

pub(crate) fn app(session: Session) -> App {
    App::with(session, Theme::plain(), Jobs::inline(), Box::new(Commands))
}

/// Runs what the last action started (inline jobs finish at once) and applies it.
fn settle(app: &mut App) {
    app.tick(Instant::now());
    assert!(app.jobs.running().is_empty());
}

/// The samples normalized, analyzed, a GA run, and a body edited: built once per test run.
fn built() -> &'static Session {
    static S: OnceLock<Session> = OnceLock::new();
    S.get_or_init(|| {
        let dir = project("built");
        let s = Session::open(&dir, None, &Job::silent()).unwrap();
        assert_eq!(s.examples().len(), 12);
        let mut a = app(s);
        a.act(Action::NormalizeAll);
        settle(&mut a);
        assert_eq!(
            a.session.normalized_models().len(),
            12,
            "{:?}",
            a.session.log()
        );
        a.act(Action::Analyze);
        settle(&mut a);
        assert!(a.session.space().is_some(), "{:?}", a.session.log());
        a.apply(Command::Run(Task::MapGa {
            parameter: "stature".into(),
            example: 0,
            full: false,
        }));
        settle(&mut a);
        for line in ["set stature 180", "pin waist", "set pc2 1", "send"] {
            let c = Command::parse(line, &a.session).unwrap();
            a.apply(c);
        }
        a.session
    })
}

pub(crate) fn draw(app: &App, w: u16, h: u16) -> String {
    let mut t = Terminal::new(TestBackend::new(w, h)).unwrap();
    t.draw(|f| f.render_widget(app, f.area())).unwrap();
    t.backend().to_string()
}

#[test]
fn every_screen_at_80x24_and_160x48() {
    let mut a = app(built().clone());
    for (w, h) in [(80, 24), (160, 48)] {
        for s in Screen::ALL {
            a.screen = s;
            if s == Screen::Console {
                use ratatui::crossterm::event::{KeyCode, KeyEvent};
                for line in ["help", "set pc1 0.5", "pin nose"] {
                    for ch in line.chars() {
                        a.key(&KeyEvent::from(KeyCode::Char(ch)));
                    }
                    a.key(&KeyEvent::from(KeyCode::Enter));
                }
            }
            let name = format!("{}_{w}x{h}", s.title().to_lowercase());
            insta::assert_snapshot!(name, draw(&a, w, h));
        }
    }
    a.screen = Screen::Plots;
    for p in 1..4 {
        a.plot = p;
        insta::assert_snapshot!(format!("plot{p}_80x24"), draw(&a, 80, 24));
    }
    a.screen = Screen::Preview;
    a.act(Action::Help);
    insta::assert_snapshot!("help_80x24", draw(&a, 80, 24));
    a.key(&ratatui::crossterm::event::KeyEvent::from(
        ratatui::crossterm::event::KeyCode::Esc,
    ));
    assert!(!a.help, "Esc closes the key list");
    a.act(Action::CycleSource);
    a.act(Action::CycleSource);
    insta::assert_snapshot!("compare_80x24", draw(&a, 80, 24));
}

#[test]
fn the_preview_draws_colour_cells_and_follows_the_camera() {
    let mut a = App::with(
        built().clone(),
        Theme {
            mode: ColorMode::Ansi256,
        },
        Jobs::inline(),
        Box::new(Commands),
    );
    a.screen = Screen::Preview;
    let mut t = Terminal::new(TestBackend::new(80, 24)).unwrap();
    let grab = |a: &App, t: &mut Terminal<TestBackend>| {
        t.draw(|f| f.render_widget(a, f.area())).unwrap();
        let b = t.backend().buffer().clone();
        (0..20u16)
            .map(|y| {
                (0..40u16)
                    .map(|x| format!("{:?}", b[(x, y + 2)].fg))
                    .collect::<String>()
            })
            .collect::<Vec<_>>()
    };
    let front = grab(&a, &mut t);
    assert!(
        front.iter().any(|r| r.contains("Indexed")),
        "256-colour cells"
    );
    a.act(Action::Orbit(3, 0));
    let side = grab(&a, &mut t);
    assert_ne!(front, side, "orbiting changes the frame");
    a.act(Action::Wireframe);
    a.act(Action::Landmarks);
    a.act(Action::Play);
    a.tick(Instant::now());
    std::thread::sleep(Duration::from_millis(150));
    a.tick(Instant::now());
    assert!(a.play.unwrap() > 0.0, "the walk advances");
    assert_ne!(grab(&a, &mut t), side);
}

#[test]
fn sliders_pins_undo_batch_export_and_save_write_real_files() {
    let s = built().clone();
    let dir = s.dir().to_path_buf();
    let mut a = app(s);
    // The shared session ends on a component move (`set pc2 1`), which drops the targets and
    // moves the stature by however much pc2 carries: set the target again here.
    a.apply(Command::SetParameter {
        name: "stature".into(),
        value: 180.0,
    });
    let st = a.session.body().measured("stature").unwrap();
    assert!(
        (st - 180.0).abs() < 0.5,
        "the stature target is reached: {st}"
    );
    assert!(a.session.body().state.pins.contains("waist"));
    // A component move drops the measurement targets; undo brings them back.
    a.apply(Command::SetParameter {
        name: "stature".into(),
        value: 182.0,
    });
    let y = a.session.body().state.y.clone();
    a.apply(Command::SetComponent {
        index: 0,
        sigma: 2.0,
    });
    assert!(a.session.body().state.targets.is_empty());
    let moved = a.session.body().measured("stature").unwrap();
    assert!((moved - 182.0).abs() > 0.5);
    a.apply(Command::Undo);
    assert_eq!(a.session.body().state.targets.get("stature"), Some(&182.0));
    assert_eq!(a.session.body().state.y, y);
    // A pinned waist holds while the stature moves again.
    let waist = a.session.body().measured("waist").unwrap();
    a.apply(Command::SetParameter {
        name: "stature".into(),
        value: 176.0,
    });
    let w2 = a.session.body().measured("waist").unwrap();
    assert!((w2 - waist).abs() < 0.5, "pinned waist {waist} -> {w2}");
    // Random draws are seeded.
    a.apply(Command::Random { seed: 3 });
    let y3 = a.session.body().state.y.clone();
    a.apply(Command::Reset);
    assert!(a.session.body().state.y.iter().all(|v| *v == 0.0));
    a.apply(Command::Random { seed: 3 });
    assert_eq!(a.session.body().state.y, y3);
    // Batch, export, save.
    a.act(Action::SendToBatch);
    assert_eq!(a.session.batch().len(), 2);
    a.act(Action::Batch);
    settle(&mut a);
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("batch/manifest.json")).unwrap())
            .unwrap();
    assert_eq!(manifest["members"].as_array().unwrap().len(), 2);
    let b0 = populace::io::load(dir.join("batch/body_000.glb")).unwrap();
    assert!(b0.rig.is_some() && b0.clip("walk").is_some());
    a.act(Action::Export);
    settle(&mut a);
    let e = populace::io::load(dir.join("export/body_000.glb")).unwrap();
    let body = &a.session.body().model.as_ref().unwrap().mesh.positions;
    assert_eq!(e.mesh.positions.len(), body.len());
    let far = e
        .mesh
        .positions
        .iter()
        .zip(body)
        .map(|(p, q)| (p - q).norm())
        .fold(0.0, f64::max);
    assert!(
        far < 1e-5,
        "the exported body is the body on the sliders ({far} m)"
    );
    assert!(e.rig.is_some());
    a.act(Action::Save);
    settle(&mut a);
    assert!(a.session.database_file().1, "{:?}", a.session.log().last());
    // Reopening finds the database and the normalized examples with their reports.
    let back = Session::open(&dir, None, &Job::silent()).unwrap();
    assert_eq!(back.normalized_models().len(), 12);
    let db = back.database().unwrap();
    assert_eq!(db.pca().kept(), a.session.database().unwrap().pca().kept());
    assert!(back.space().unwrap().mappings.ga.contains_key("stature"));
    let f = back.examples()[0].fit().unwrap();
    assert!(f.report.to_example.mean_mm.is_finite());
}

/// A fit `populace normalize` would name for checking (here a head-top landmark 25 cm above
/// the head) is marked CHECK in the pipeline's list and named in the log, as the command line
/// ends its run; the good fits are not.
#[test]
fn a_fit_to_check_is_marked_in_the_pipeline_and_named_in_the_log() {
    let dir = project("check");
    let side = dir.join("example_003.landmarks.json");
    let mut lm: serde_json::Value = serde_json::from_slice(&std::fs::read(&side).unwrap()).unwrap();
    let y = &mut lm["landmarks"]["head_top"]["point"][1];
    *y = serde_json::json!(y.as_f64().unwrap() + 0.25);
    std::fs::write(&side, serde_json::to_vec(&lm).unwrap()).unwrap();
    let mut a = app(Session::open(&dir, None, &Job::silent()).unwrap());
    a.act(Action::NormalizeAll);
    settle(&mut a);
    let fit = |i: usize| match &a.session.examples()[i].status {
        populace::session::ExampleStatus::Normalized(f) => f.report.clone(),
        other => panic!("{other:?}"),
    };
    assert!(!fit(3).concerns().is_empty(), "{:?}", fit(3));
    assert!(fit(2).concerns().is_empty(), "{:?}", fit(2));
    let log: Vec<&str> = a.session.log().iter().map(|l| l.text.as_str()).collect();
    assert!(
        log.contains(&"check before analyze: example_003"),
        "{log:?}"
    );
    let screen = draw(&a, 160, 48);
    let row = |name: &str| {
        screen
            .lines()
            .find(|l| l.contains(name))
            .unwrap_or_default()
            .to_string()
    };
    assert!(row("example_003").contains("CHECK fit"), "{screen}");
    assert!(!row("example_002").contains("CHECK"), "{screen}");
}

/// A project whose `normalized/` the command line made with other settings than the
/// workstation's (`--legs kept`) says so on opening, naming the bodies; its own are not named.
#[test]
fn bodies_normalized_with_other_settings_are_named_on_opening() {
    let dir = project("settings");
    let normalize = |flag: &str| {
        let o = common::populace(
            &dir,
            &[
                "normalize",
                "--reference",
                "reference.glb",
                "--out",
                "normalized",
                "example_000.obj",
                "example_001.obj",
                flag,
            ],
        );
        assert!(o.status.success(), "{:?}", common::text(&o));
        Session::open(&dir, None, &Job::silent()).unwrap()
    };
    let s = normalize("--legs=kept");
    let log: Vec<&str> = s.log().iter().map(|l| l.text.as_str()).collect();
    assert!(
        log.iter()
            .any(|l| l.contains("holds 2 made with other settings")
                && l.contains("pose refit joint, legs kept")
                && l.contains("example_000, example_001")),
        "{log:?}"
    );
    let s = normalize("--redo");
    assert!(
        !s.log().iter().any(|l| l.text.contains("other settings")),
        "{:?}",
        s.log()
    );
}

#[test]
fn the_selection_moves_the_kept_count_and_analyze_applies_it() {
    let mut a = app(built().clone());
    let k = a.session.database().unwrap().pca().kept();
    a.apply(Command::SetThreshold(0.9));
    let k9 = a.session.kept_by_selection().unwrap();
    assert!(k9 < k, "{k9} < {k}");
    assert_eq!(
        a.session.database().unwrap().pca().kept(),
        k,
        "not applied yet"
    );
    a.act(Action::Analyze);
    settle(&mut a);
    assert_eq!(a.session.database().unwrap().pca().kept(), k9);
    assert_eq!(a.session.body().state.y.len(), k9);
    a.apply(Command::SetThreshold(0.999));
    a.act(Action::Analyze);
    settle(&mut a);
    assert!(
        a.session.database().unwrap().pca().kept() > k9,
        "raised again without a new PCA"
    );
    // `t` goes through the kinds of rule and back to the default, 1 mm; `-` keeps fewer.
    for _ in 0..3 {
        a.act(Action::RuleKind);
    }
    assert_eq!(a.session.selection(), Rule::MinStd { mm: 1.0 });
    let k1 = a.session.kept_by_selection().unwrap();
    a.act(Action::Selection(-3));
    let fewer = a.session.kept_by_selection().unwrap();
    assert!(fewer < k1, "{fewer} < {k1}");
    a.act(Action::Analyze);
    settle(&mut a);
    assert_eq!(a.session.database().unwrap().pca().kept(), fewer);
}

#[test]
fn a_background_job_reports_progress_and_esc_cancels_it() {
    let mut a = App::with(
        built().clone(),
        Theme::plain(),
        Jobs::threaded(),
        Box::new(Commands),
    );
    a.apply(Command::Run(Task::MapGa {
        parameter: "stature".into(),
        example: 1,
        full: true,
    }));
    assert_eq!(a.jobs.running().len(), 1);
    let t0 = Instant::now();
    while a.session.ga().is_none_or(|g| g.best_fitness.is_empty())
        && t0.elapsed() < Duration::from_secs(60)
    {
        std::thread::sleep(Duration::from_millis(20));
        a.tick(Instant::now());
    }
    assert!(
        !a.session.ga().unwrap().best_fitness.is_empty(),
        "live GA fitness"
    );
    a.act(Action::Cancel);
    for c in a.jobs.wait(Duration::from_secs(60)) {
        a.apply(c);
    }
    assert!(a.jobs.running().is_empty());
    let last = &a.session.log().last().unwrap().text;
    assert!(last.contains("cancelled"), "{last}");
}

#[test]
fn the_binary_refuses_without_a_terminal_and_benchmarks_frames() {
    let dir = built().dir().to_path_buf();
    let o = common::populace(&dir, &["open", "."]);
    let (_, err) = common::text(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("not a terminal") && err.contains("populace run"),
        "{err}"
    );
    let empty = project("bench-empty");
    let o = common::populace(&empty, &["open", ".", "--bench-frames", "4"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(common::text(&o).1.contains("no database"));
    // The saved project of the test above may not exist yet; make one here.
    let p = project("bench");
    let mut a = app(Session::open(&p, None, &Job::silent()).unwrap());
    a.act(Action::NormalizeAll);
    settle(&mut a);
    a.act(Action::Analyze);
    settle(&mut a);
    a.act(Action::Save);
    settle(&mut a);
    let o = common::populace(
        &p,
        &["open", ".", "--bench-frames", "8", "--size", "100x30"],
    );
    let (out, err) = common::text(&o);
    assert!(o.status.success(), "{err}");
    assert!(
        out.starts_with("frames at 100x30 cells (cells), 2600 vertices"),
        "{out}"
    );
    assert!(
        out.contains("component") && out.contains("stature"),
        "{out}"
    );
    let o = common::populace(
        &p,
        &["open", ".", "--bench-frames", "4", "--graphics", "sixel"],
    );
    let (out, err) = common::text(&o);
    assert!(o.status.success(), "{err}");
    assert!(out.starts_with("frames at 160x48 cells (sixel)"), "{out}");
}

#[test]
fn the_preview_sends_a_picture_where_the_terminal_has_an_image_protocol() {
    use populace::tui::graphics::Graphics;
    use ratatui_image::picker::ProtocolType;
    let colour = Theme::detect("", "truecolor");
    for (proto, marker) in [
        (ProtocolType::Kitty, "\x1b_G"),
        (ProtocolType::Sixel, "\x1bP"),
    ] {
        let mut a = App::with(built().clone(), colour, Jobs::inline(), Box::new(Commands));
        a.screen = Screen::Preview;
        a.graphics = Some(Graphics::assumed(proto, (10, 20)));
        let mut t = Terminal::new(TestBackend::new(160, 48)).unwrap();
        t.draw(|f| f.render_widget(&a, f.area())).unwrap();
        let cells: String = t
            .backend()
            .buffer()
            .content
            .iter()
            .map(|c| c.symbol())
            .collect();
        assert!(
            cells.contains(marker),
            "{proto:?}: no picture in the preview"
        );
        assert!(
            cells.contains("stature"),
            "the sliders still draw beside it"
        );
        assert!(
            !cells.contains('▀') && !cells.contains('▄'),
            "no half blocks"
        );
    }
    // NO_COLOR keeps the cells (a picture would be in colour).
    let mut a = App::with(
        built().clone(),
        Theme::plain(),
        Jobs::inline(),
        Box::new(Commands),
    );
    a.screen = Screen::Preview;
    a.graphics = Some(Graphics::assumed(ProtocolType::Kitty, (10, 20)));
    let text = draw(&a, 160, 48);
    assert!(!text.contains("\x1b_G") && text.contains('▄'), "{text}");
}

fn tmux(sock: &str, args: &[&str]) -> std::process::Output {
    std::process::Command::new("tmux")
        .args(["-L", sock, "-f", "/dev/null"])
        .args(args)
        .output()
        .expect("tmux runs")
}

fn wait_for(sock: &str, what: &str, secs: u64) -> String {
    let t0 = Instant::now();
    loop {
        let o = tmux(sock, &["capture-pane", "-p", "-t", "w"]);
        let screen = String::from_utf8_lossy(&o.stdout).into_owned();
        if screen.contains(what) {
            return screen;
        }
        if t0.elapsed() > Duration::from_secs(secs) {
            tmux(sock, &["kill-server"]);
            panic!("waited {secs} s for {what:?}; the screen:\n{screen}");
        }
        std::thread::sleep(Duration::from_millis(200));
    }
}

fn have_tmux() -> bool {
    let ok = std::process::Command::new("tmux")
        .arg("-V")
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        if std::env::var("CI").is_ok_and(|v| v == "true" || v == "1") {
            panic!("CI=true but tmux is missing: apt-get install -y tmux");
        }
        eprintln!("skipped: tmux is not installed (apt-get install -y tmux)");
    }
    ok
}

#[test]
fn end_to_end_in_tmux_analyze_move_export_quit() {
    if !have_tmux() {
        return;
    }
    let dir = project("tmux");
    let examples: Vec<String> = (0..12).map(|i| format!("example_{i:03}.obj")).collect();
    let mut args = vec![
        "normalize",
        "--reference",
        "reference.glb",
        "--out",
        "normalized",
    ];
    args.extend(examples.iter().map(String::as_str));
    let o = common::populace(&dir, &args);
    assert!(o.status.success(), "{}", common::text(&o).1);
    let sock = format!("populace-test-{}", std::process::id());
    let bin = env!("CARGO_BIN_EXE_populace");
    let o = tmux(
        &sock,
        &[
            "new-session",
            "-d",
            "-s",
            "w",
            "-x",
            "100",
            "-y",
            "30",
            "-c",
            dir.to_str().unwrap(),
            "sh",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let line = format!("{bin} open . ; echo EXIT=$? ; stty -a > stty.txt");
    tmux(&sock, &["send-keys", "-t", "w", &line, "Enter"]);
    wait_for(&sock, "12 normalized", 60);
    tmux(&sock, &["send-keys", "-t", "w", "a"]);
    wait_for(&sock, "components (per-vertex std", 300);
    tmux(&sock, &["send-keys", "-t", "w", "2"]);
    wait_for(&sock, "Sliders 1/", 30);
    for _ in 0..3 {
        tmux(&sock, &["send-keys", "-t", "w", "l"]);
    }
    wait_for(&sock, "+0.30 σ", 30);
    tmux(&sock, &["send-keys", "-t", "w", "e"]);
    wait_for(&sock, "exported export/body_000.glb", 60);
    tmux(&sock, &["send-keys", "-t", "w", "q"]);
    wait_for(&sock, "EXIT=0", 30);
    let o = tmux(
        &sock,
        &[
            "display-message",
            "-p",
            "-t",
            "w",
            "#{alternate_on} #{mouse_any_flag}",
        ],
    );
    let flags = String::from_utf8_lossy(&o.stdout).trim().to_string();
    std::thread::sleep(Duration::from_millis(300));
    tmux(&sock, &["kill-server"]);
    assert_eq!(
        flags, "0 0",
        "alternate screen and mouse capture are off after quitting"
    );
    let stty = std::fs::read_to_string(dir.join("stty.txt")).unwrap();
    assert!(
        stty.contains(" icanon") && stty.contains(" echo "),
        "cooked mode again:\n{stty}"
    );
    let m = populace::io::load(dir.join("export/body_000.glb")).unwrap();
    assert_eq!(m.mesh.vertex_count(), 2600);
    assert!(
        m.rig.is_some() && m.clip("walk").is_some(),
        "a rigged body with the walk clip"
    );
    assert!(m.mesh.validate().is_usable());
    assert!(Path::new(&dir.join("export/body_000.landmarks.json")).exists());
}

fn type_line(a: &mut App, line: &str) {
    use ratatui::crossterm::event::{KeyCode, KeyEvent};
    for ch in line.chars() {
        a.key(&KeyEvent::from(KeyCode::Char(ch)));
    }
    a.key(&KeyEvent::from(KeyCode::Enter));
}

/// Ticks until the console and the body worker are idle.
fn idle(a: &mut App) {
    let t0 = Instant::now();
    a.tick(Instant::now());
    while (a.console.busy() || a.resynth.busy()) && t0.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(10));
        a.tick(Instant::now());
    }
    assert!(!a.console.busy() && !a.resynth.busy(), "idle within 60 s");
}

#[test]
fn slider_moves_resynthesize_on_a_worker_in_order() {
    let mut a = App::with(
        built().clone(),
        Theme::plain(),
        Jobs::threaded(),
        Box::new(Commands),
    );
    let rev = a.session.revision();
    for _ in 0..3 {
        a.apply(Command::NudgeComponent { index: 0, by: 0.1 });
    }
    a.apply(Command::SetParameter {
        name: "stature".into(),
        value: 175.0,
    });
    assert!(a.resynth.busy(), "the moves run on the worker");
    idle(&mut a);
    assert!(a.session.revision() > rev);
    let st = a.session.body().measured("stature").unwrap();
    assert!((st - 175.0).abs() < 0.5, "the last move wins: {st}");
    assert_eq!(a.session.body().state.targets.get("stature"), Some(&175.0));
    // A command that reads the body waits for the moves before it.
    a.apply(Command::SetComponent {
        index: 1,
        sigma: -1.5,
    });
    a.apply(Command::SendToBatch);
    assert!(!a.resynth.busy());
    let queued = &a.session.batch().last().unwrap().1;
    assert_eq!(queued, &a.session.body().state.y);
    let s1 = a.session.body().sigmas(a.session.space().unwrap())[1];
    assert!((s1 + 1.5).abs() < 1e-9, "{s1}");
    // A failing move reports like a synchronous one.
    a.apply(Command::SetComponent {
        index: 999,
        sigma: 1.0,
    });
    idle(&mut a);
    let (err, text) = a.status.clone().unwrap();
    assert!(err && text.contains("component 1000"), "{text}");
}

#[test]
fn the_console_runs_rhai_on_a_worker_and_workstation_commands_after_a_colon() {
    use populace::tui::scripting::ScriptEngine;
    let s = built().clone();
    let engine = ScriptEngine::new(&s).unwrap();
    let mut a = App::with(s, Theme::plain(), Jobs::threaded(), Box::new(engine));
    a.screen = Screen::Console;
    idle(&mut a);
    assert!(
        a.console.output[0].text.contains("Rhai console"),
        "{:?}",
        a.console.output[0]
    );
    let text = |a: &App| {
        a.console
            .output
            .iter()
            .map(|l| l.text.clone())
            .collect::<Vec<_>>()
    };
    type_line(&mut a, "let x = 40 + 2;");
    type_line(&mut a, "print(\"hi \" + x);");
    type_line(&mut a, "fn twice(v) {");
    idle(&mut a);
    assert!(a.console.prompt().starts_with("    "), "continues");
    type_line(&mut a, "  v * 2 }");
    type_line(&mut a, "twice(x)");
    type_line(&mut a, "reference.vertex_count");
    idle(&mut a);
    let out = text(&a);
    assert!(out.iter().any(|l| l == "hi 42"), "{out:?}");
    assert!(out.iter().any(|l| l == "84"), "{out:?}");
    assert!(
        out.iter().any(|l| l == "2600"),
        "the preloaded reference: {out:?}"
    );
    type_line(&mut a, "undefined_thing(1)");
    idle(&mut a);
    assert!(a.console.output.last().unwrap().error);
    // `:` lines are the workstation's commands and change the panels.
    type_line(&mut a, ":set pc1 0.5");
    idle(&mut a);
    let s0 = a.session.body().sigmas(a.session.space().unwrap())[0];
    assert!((s0 - 0.5).abs() < 1e-9, "{s0}");
    // Esc stops a running script.
    type_line(&mut a, "print(\"started\"); loop { }");
    a.tick(Instant::now());
    assert!(a.console.busy());
    // Cancel as soon as the script runs (its print shows): earlier, the worker's eval would
    // clear the token; much later, on a quiet machine, the loop ends by the operation limit
    // (20M operations in tens of milliseconds) instead of the cancel.
    let t = Instant::now();
    while !a
        .console
        .output
        .iter()
        .any(|l| !l.input && l.text == "started")
    {
        assert!(
            t.elapsed() < Duration::from_secs(20),
            "the script never started"
        );
        std::thread::sleep(Duration::from_millis(1));
        a.tick(Instant::now());
    }
    a.act(Action::Cancel);
    idle(&mut a);
    let at = a
        .console
        .output
        .iter()
        .rposition(|l| l.input && l.text.contains("loop"))
        .unwrap();
    let after = &a.console.output[at + 1..];
    assert!(
        after
            .iter()
            .any(|l| l.error && l.text.contains("cancelled")),
        "{after:?}"
    );
}

/// `save` and `export` typed in the console while one of the same kind runs are refused like
/// the keys are (the check was on keys only), so two jobs never write the same files at once.
#[test]
fn console_save_and_export_do_not_start_a_second_job_while_one_runs() {
    let mut a = App::with(
        built().clone(),
        Theme::plain(),
        Jobs::threaded(),
        Box::new(Commands),
    );
    a.screen = Screen::Console;
    for cmd in ["save", "export"] {
        // Jobs leave the running list only when a tick drains them, so the second line
        // always meets the first job in the list.
        type_line(&mut a, cmd);
        type_line(&mut a, cmd);
        assert_eq!(a.jobs.running().len(), 1, "{cmd}: one job");
        let last = a.console.output.last().unwrap();
        assert!(
            last.error && last.text == format!("{cmd} is already running (Esc cancels)"),
            "{cmd}: {last:?}"
        );
        for c in a.jobs.wait(Duration::from_secs(120)) {
            a.apply(c);
        }
        assert!(a.jobs.running().is_empty());
    }
}

/// Esc pressed after an input is sent but before the worker starts it stops it: the worker
/// used to clear the cancel token when it began, losing the Esc.
#[test]
fn esc_before_the_console_starts_an_input_still_stops_it() {
    use populace::tui::scripting::ScriptEngine;
    let s = built().clone();
    let engine = ScriptEngine::new(&s).unwrap();
    let mut a = App::with(s, Theme::plain(), Jobs::threaded(), Box::new(engine));
    a.screen = Screen::Console;
    idle(&mut a);
    // The worker is busy with the first input while the second waits behind it.
    type_line(&mut a, "let t = 0; for i in 0..3000000 { t += i; }");
    type_line(&mut a, "let second = 1; loop { }");
    a.act(Action::Cancel);
    idle(&mut a);
    let at = a
        .console
        .output
        .iter()
        .rposition(|l| l.input && l.text.contains("let second"))
        .unwrap();
    let out = &a.console.output;
    // Both inputs end cancelled: the second is not left to run into the operation limit.
    let errors: Vec<&str> = out[at..]
        .iter()
        .filter(|l| l.error)
        .map(|l| l.text.as_str())
        .collect();
    assert!(
        errors.first().is_some_and(|e| e.ends_with("cancelled"))
            && !errors.iter().any(|e| e.contains("too many operations")),
        "{out:?}"
    );
}

/// Runs work the session handed out and applies its outcome, as the workstation's worker and
/// event loop do.
fn finish(s: &mut Session, work: populace::session::task::Work) {
    let task = work.task.clone();
    let r = work.run(&Job::silent());
    s.apply(Command::Finish(task, r)).unwrap();
}

fn spawn(s: &mut Session, task: Task) -> populace::session::task::Work {
    spawn_command(s, Command::Run(task))
}

fn spawn_command(s: &mut Session, c: Command) -> populace::session::task::Work {
    match s.apply(c).unwrap() {
        populace::command::Effect::Spawn(w) => w,
        e => panic!("expected background work, got {e:?}"),
    }
}

/// A constrained mapping or a GA started on one database and finishing after an analysis
/// replaced it is dropped with a line in the log, not applied to components it was not
/// computed for; finishing on the same database, it is applied and keeps the body.
#[test]
fn mapping_and_ga_results_of_a_replaced_database_are_dropped() {
    let mut s = built().clone();
    let map = spawn(&mut s, Task::MapConstrained);
    let ga = spawn(
        &mut s,
        Task::MapGa {
            parameter: "waist".into(),
            example: 1,
            full: false,
        },
    );
    s.apply(Command::SetThreshold(0.9)).unwrap();
    let analyze = spawn(&mut s, Task::Analyze);
    finish(&mut s, analyze);
    let db = s.space().unwrap().db.clone();
    let kept = db.pca().kept();
    finish(&mut s, map);
    finish(&mut s, ga);
    let log: Vec<&str> = s.log().iter().map(|l| l.text.as_str()).collect();
    let dropped = log
        .iter()
        .filter(|l| l.contains("dropped, the database was analyzed again"));
    assert_eq!(dropped.count(), 2, "{log:?}");
    assert_eq!(
        s.database().unwrap().pca().kept(),
        kept,
        "the analysis stays"
    );
    assert!(
        std::sync::Arc::ptr_eq(&s.space().unwrap().db, &db)
            && !s.space().unwrap().mappings.ga.contains_key("waist"),
        "the GA of the old database is not in the new one's mappings"
    );

    // On the database they started from: applied, the body stays, a GA that finished
    // meanwhile is kept.
    s.apply(Command::parse("set pc1 1", &s).unwrap()).unwrap();
    let y = s.body().state.y.clone();
    let map = spawn(&mut s, Task::MapConstrained);
    let ga = spawn(
        &mut s,
        Task::MapGa {
            parameter: "waist".into(),
            example: 1,
            full: false,
        },
    );
    finish(&mut s, ga);
    finish(&mut s, map);
    assert!(s.space().unwrap().mappings.ga.contains_key("waist"));
    assert_eq!(s.body().state.y, y, "the body on the sliders stays");
    assert!(
        s.log()
            .last()
            .unwrap()
            .text
            .contains("learned the mappings"),
        "{:?}",
        s.log().last()
    );
}
