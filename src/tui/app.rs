//! The workstation's state: the session (the document) and what only the screen needs
//! (screen, selections, camera, toggles, console, jobs). Events turn into [`Command`]s for the
//! session or into changes of this view state; drawing reads it.

use super::console::{Console, ConsoleState, Reply};
use super::jobs::Jobs;
use super::keys::{self, Action};
use super::preview::{Orbit, PreviewCache, Source};
use super::resynth::Resynth;
use super::theme::Theme;
use crate::command::{Command, Effect};
use crate::geom::Real;
use crate::session::Session;
use crate::session::body::ParamKind;
use crate::session::task::Task;
use ratatui::crossterm::event::{Event, KeyEvent, KeyEventKind, MouseButton, MouseEventKind};
use ratatui::layout::{Position, Rect};
use std::cell::{Cell, RefCell};
use std::time::{Duration, Instant};

/// The screens.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Screen {
    /// Reference, examples, database, mappings, jobs (the thesis's normalize/analyze panels).
    Pipeline,
    /// The model with the sliders (its synthesis panel).
    Preview,
    /// Energy, GA, fitting error and quality plots.
    Plots,
    /// The console.
    Console,
}

impl Screen {
    /// Every screen, in tab order.
    pub const ALL: [Screen; 4] = [
        Screen::Pipeline,
        Screen::Preview,
        Screen::Plots,
        Screen::Console,
    ];

    /// The tab title.
    pub fn title(self) -> &'static str {
        match self {
            Screen::Pipeline => "Pipeline",
            Screen::Preview => "Preview",
            Screen::Plots => "Plots",
            Screen::Console => "Console",
        }
    }
}

/// Preview toggles.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct Toggles {
    /// Polygon edges over the shading.
    pub wireframe: bool,
    /// Landmark markers.
    pub landmarks: bool,
    /// Clay instead of the base-colour texture (`render --flat`).
    pub flat: bool,
    /// Contour rings.
    pub contours: bool,
}

/// Where the last frame put things (for the mouse).
#[derive(Debug, Clone, Copy, Default)]
pub struct Areas {
    /// The preview image.
    pub preview: Rect,
    /// The slider rows (first row = `slider_top`).
    pub sliders: Rect,
    /// Index of the slider in the first row of `sliders`.
    pub slider_top: usize,
}

/// The workstation.
pub struct App {
    /// The document.
    pub session: Session,
    /// The screen shown.
    pub screen: Screen,
    /// Colours.
    pub theme: Theme,
    /// The full key list is open.
    pub help: bool,
    /// Quit after this frame.
    pub quit: bool,
    /// Selected example (pipeline list, preview of an example, GA start).
    pub example: usize,
    /// Selected slider: components first, then parameters.
    pub slider: usize,
    /// Selected plot when only one fits.
    pub plot: usize,
    /// Selected landmark of the example on the preview (index in name order).
    pub mark: usize,
    /// Camera orbit.
    pub orbit: Orbit,
    /// Preview toggles.
    pub toggles: Toggles,
    /// What the preview shows.
    pub source: Source,
    /// Walk clip time (s) while playing.
    pub play: Option<Real>,
    /// The console.
    pub console: ConsoleState,
    /// Background jobs.
    pub jobs: Jobs,
    /// Slider moves being re-synthesized on a worker (threaded jobs only).
    pub resynth: Resynth,
    /// The last message for the status line.
    pub status: Option<(bool, String)>,
    /// The terminal's image protocol for the preview; `None` draws half-block cells.
    pub graphics: Option<super::graphics::Graphics>,
    pub(crate) cache: RefCell<PreviewCache>,
    pub(crate) areas: Cell<Areas>,
    drag: Option<(u16, u16)>,
    last_tick: Option<Instant>,
}

impl App {
    /// A workstation on `session`, with threaded jobs and the command console.
    pub fn new(session: Session, theme: Theme) -> App {
        App::with(
            session,
            theme,
            Jobs::threaded(),
            Box::new(super::console::Commands),
        )
    }

    /// A workstation with given jobs and console engine.
    pub fn with(session: Session, theme: Theme, jobs: Jobs, engine: Box<dyn Console>) -> App {
        let screen = if session.space().is_some() {
            Screen::Preview
        } else {
            Screen::Pipeline
        };
        App {
            session,
            screen,
            theme,
            help: false,
            quit: false,
            example: 0,
            slider: 0,
            plot: 0,
            mark: 0,
            orbit: Orbit::default(),
            toggles: Toggles::default(),
            source: Source::Body,
            play: None,
            console: ConsoleState::new(engine),
            jobs,
            resynth: Resynth::default(),
            status: None,
            graphics: None,
            cache: RefCell::new(PreviewCache::default()),
            areas: Cell::new(Areas::default()),
            drag: None,
            last_tick: None,
        }
    }

    /// Number of sliders: kept components, then parameters.
    pub fn slider_count(&self) -> usize {
        self.session
            .space()
            .map_or(0, |s| s.synth.space().dim() + s.params.len())
    }

    /// Applies a command to the session, starting its work and noting its result.
    ///
    /// With threaded jobs a slider move goes to the re-synthesis worker and lands on a later
    /// tick; any other command (but progress) first waits for the moves before it, so it sees
    /// the body they make.
    ///
    /// A task of a kind that is already running is refused whichever way it came (a key, a
    /// console line such as `:save`, a script): two saves or exports at once would race for
    /// the same files.
    pub fn apply(&mut self, cmd: Command) {
        if let Command::Run(task) = &cmd
            && self.jobs.is_running(task)
        {
            self.status = Some((
                true,
                format!("{} is already running (Esc cancels)", task.title()),
            ));
            return;
        }
        if !self.jobs.is_inline() {
            if cmd.moves_body() {
                self.resynth.push(cmd, &self.session);
                return;
            }
            if !matches!(cmd, Command::Progress(..)) {
                self.settle_body(true);
            }
        }
        let text = cmd.to_string();
        let quiet = matches!(cmd, Command::Progress(..) | Command::Finish(..));
        match self.session.apply(cmd) {
            Ok(Effect::Spawn(w)) => {
                self.status = Some((false, format!("started {}", w.task.title())));
                self.jobs.spawn(w);
            }
            Ok(Effect::Text(t)) => self.console.push_output(&t, false),
            Ok(Effect::Done) => {
                if !quiet {
                    self.status = Some((false, text));
                }
            }
            Err(e) => self.status = Some((true, e.to_string())),
        }
    }

    /// Adopts re-synthesized bodies: the one ready now, or with `block` every queued move
    /// (waiting for the worker).
    fn settle_body(&mut self, block: bool) {
        let wait = if block {
            Duration::from_secs(60)
        } else {
            Duration::ZERO
        };
        while let Some((sandbox, results)) = self.resynth.finished(wait) {
            self.session.adopt_body(sandbox);
            for (text, err) in results {
                match err {
                    Some(e) => {
                        self.session.error(e.clone());
                        self.status = Some((true, e));
                    }
                    None => self.status = Some((false, text)),
                }
            }
            self.resynth.resume(&self.session);
            if !block {
                break;
            }
        }
    }

    /// Time passes: job results and progress reach the session, re-synthesized bodies land,
    /// console replies arrive, the walk clip advances.
    pub fn tick(&mut self, now: Instant) {
        for c in self.jobs.drain() {
            if let Command::Finish(..) = &c {
                let n = self.session.log().len();
                self.apply(c);
                if let Some(l) = self.session.log().get(n) {
                    self.status = Some((l.level == crate::session::Level::Error, l.text.clone()));
                }
            } else {
                self.apply(c);
            }
        }
        self.settle_body(false);
        let replies = self.console.poll();
        self.handle_replies(replies);
        let dt = self
            .last_tick
            .map_or(0.0, |t| now.saturating_duration_since(t).as_secs_f64());
        self.last_tick = Some(now);
        if let Some(t) = &mut self.play {
            *t += dt.min(0.2);
        }
    }

    /// How long the loop may wait for input before the next tick.
    pub fn wait(&self) -> Duration {
        if self.play.is_some()
            || !self.jobs.running().is_empty()
            || self.console.busy()
            || self.resynth.busy()
        {
            Duration::from_millis(33)
        } else {
            Duration::from_millis(250)
        }
    }

    /// Handles a terminal event.
    pub fn event(&mut self, ev: &Event) {
        match ev {
            Event::Key(k) if k.kind == KeyEventKind::Press => self.key(k),
            Event::Mouse(m) => self.mouse(m.kind, m.column, m.row),
            Event::Paste(s) if self.screen == Screen::Console => self.console.paste(s),
            _ => {}
        }
    }

    /// Handles a key press.
    pub fn key(&mut self, k: &KeyEvent) {
        if self.help {
            // Any key closes the list; Esc and ? only close it.
            self.help = false;
            if matches!(
                keys::action(self.screen, k),
                Some(Action::Help | Action::Cancel)
            ) {
                return;
            }
        }
        match keys::action(self.screen, k) {
            Some(a) => self.act(a),
            None if self.screen == Screen::Console => {
                if let Some(src) = self.console.key(k) {
                    let replies = self.console.submit(&src, &self.session);
                    self.handle_replies(replies);
                }
            }
            None => {}
        }
    }

    fn handle_replies(&mut self, replies: Vec<Reply>) {
        for r in replies {
            match r {
                Reply::Text(t) => self.console.push_output(&t, false),
                Reply::Error(t) => self.console.push_output(&t, true),
                Reply::Command(c) => {
                    self.status = None;
                    self.apply(c);
                    if let Some((err, t)) = &self.status {
                        self.console.push_output(t, *err);
                    }
                }
            }
        }
    }

    fn mouse(&mut self, kind: MouseEventKind, x: u16, y: u16) {
        let areas = self.areas.get();
        let at = Position::new(x, y);
        match kind {
            MouseEventKind::Down(MouseButton::Left) => {
                if self.screen == Screen::Preview && areas.sliders.contains(at) {
                    let i = areas.slider_top + (y - areas.sliders.y) as usize;
                    if i < self.slider_count() {
                        self.slider = i;
                    }
                }
                self.drag = Some((x, y));
            }
            MouseEventKind::Drag(MouseButton::Left) => {
                if let Some((x0, y0)) = self.drag
                    && self.screen == Screen::Preview
                    && areas.preview.contains(Position::new(x0, y0))
                {
                    self.orbit.yaw -= (x as Real - x0 as Real) * 0.06;
                    self.orbit.pitch += (y as Real - y0 as Real) * 0.08;
                    self.orbit.clamp();
                }
                self.drag = Some((x, y));
            }
            MouseEventKind::Down(MouseButton::Right) if self.screen == Screen::Preview => {
                self.place_mark(x, y);
            }
            MouseEventKind::Up(_) => self.drag = None,
            MouseEventKind::ScrollUp | MouseEventKind::ScrollDown => {
                let up = kind == MouseEventKind::ScrollUp;
                match self.screen {
                    Screen::Preview if areas.preview.contains(at) => {
                        self.orbit.zoom *= if up { 1.1 } else { 1.0 / 1.1 };
                        self.orbit.clamp();
                    }
                    Screen::Console => self.console.scroll(if up { 3 } else { -3 }),
                    _ => {}
                }
            }
            _ => {}
        }
    }

    /// Performs a key's action.
    pub fn act(&mut self, a: Action) {
        match a {
            Action::Quit => self.quit_unless_unsaved(),
            Action::Show(s) => self.screen = s,
            Action::CycleScreen(d) => {
                let i = Screen::ALL
                    .iter()
                    .position(|s| *s == self.screen)
                    .unwrap_or(0);
                let n = Screen::ALL.len() as i8;
                self.screen = Screen::ALL[((i as i8 + d).rem_euclid(n)) as usize];
            }
            Action::Help => self.help = !self.help,
            Action::Cancel => {
                let n = self.jobs.cancel_all() + usize::from(self.console.cancel());
                self.status = Some((false, format!("cancelling {n} job(s)")));
            }
            Action::Save => self.run(Task::Save),
            Action::Export => self.run(Task::Export(None)),
            Action::Orbit(dy, dp) => {
                self.orbit.yaw += dy as Real * 15f64.to_radians();
                self.orbit.pitch += dp as Real * 10f64.to_radians();
                self.orbit.clamp();
            }
            Action::Pan(dx, dy) => {
                self.orbit.pan.0 += dx as Real * 0.05;
                self.orbit.pan.1 += dy as Real * 0.05;
            }
            Action::Zoom(f) => {
                self.orbit.zoom *= f;
                self.orbit.clamp();
            }
            Action::ResetView => self.orbit = Orbit::default(),
            Action::SelectSlider(d) => {
                let n = self.slider_count();
                if n > 0 {
                    self.slider = (self.slider as i64 + d as i64).clamp(0, n as i64 - 1) as usize;
                }
            }
            Action::Adjust(steps) => self.adjust(steps),
            Action::Pin => {
                if let Some(p) = self.selected_param() {
                    let on = !self.session.body().state.pins.contains(&p);
                    self.apply(Command::Pin { name: p, on });
                }
            }
            Action::Wireframe => self.toggles.wireframe = !self.toggles.wireframe,
            Action::Landmarks => self.toggles.landmarks = !self.toggles.landmarks,
            Action::Contours => self.toggles.contours = !self.toggles.contours,
            Action::Flat => self.toggles.flat = !self.toggles.flat,
            Action::Play => self.play = if self.play.is_some() { None } else { Some(0.0) },
            Action::CycleSource => self.source = self.source.next(),
            Action::SelectExample(d) => {
                let n = self.session.examples().len();
                if n > 0 {
                    self.example = (self.example as i64 + d as i64).clamp(0, n as i64 - 1) as usize;
                }
            }
            Action::SelectMark(d) => self.select_mark(d),
            Action::ResetBody => self.apply(Command::Reset),
            Action::Random => {
                let seed = self.session.revision();
                self.apply(Command::Random { seed });
            }
            Action::SendToBatch => self.apply(Command::SendToBatch),
            Action::Undo => self.apply(Command::Undo),
            Action::NormalizeOne => self.run(Task::Normalize(vec![self.example])),
            Action::NormalizeAll => self.run(Task::Normalize(Vec::new())),
            Action::Analyze => self.run(Task::Analyze),
            Action::Selection(d) => self.apply(Command::NudgeSelection(d)),
            Action::RuleKind => {
                let kept = self.session.kept_by_selection().unwrap_or(1);
                let rule = crate::session::selection::next_kind(self.session.selection(), kept);
                self.apply(Command::SetRule(rule));
            }
            Action::Ga => {
                let parameter = self.ga_parameter();
                let example = self.ga_example();
                self.run(Task::MapGa {
                    parameter,
                    example,
                    full: false,
                });
            }
            Action::MapConstrained => self.run(Task::MapConstrained),
            Action::Batch => self.run(Task::Batch),
            Action::CyclePlot(d) => self.plot = (self.plot as i32 + d).rem_euclid(4) as usize,
        }
    }

    fn run(&mut self, task: Task) {
        self.apply(Command::Run(task));
    }

    /// The selected slider's parameter name, when it is a measurement or annotation.
    pub fn selected_param(&self) -> Option<String> {
        let sp = self.session.space()?;
        let k = sp.synth.space().dim();
        self.slider
            .checked_sub(k)
            .and_then(|i| sp.params.get(i))
            .map(|p| p.name.clone())
    }

    /// The measurement the GA learns: the selected slider's when it is one, else stature.
    fn ga_parameter(&self) -> String {
        let sp = self.session.space();
        self.selected_param()
            .filter(|n| {
                sp.and_then(|s| s.params.iter().find(|p| &p.name == n))
                    .is_some_and(|p| p.kind == ParamKind::Measurement)
            })
            .unwrap_or_else(|| "stature".into())
    }

    /// The database index of the selected example (the first when it is not in the database).
    fn ga_example(&self) -> usize {
        let name = self
            .session
            .examples()
            .get(self.example)
            .map(|e| e.name.clone());
        self.session
            .database()
            .and_then(|d| d.names().iter().position(|n| Some(n) == name.as_ref()))
            .unwrap_or(0)
    }

    fn adjust(&mut self, steps: f64) {
        let Some(sp) = self.session.space() else {
            self.status = Some((
                true,
                "no database yet: analyze first (screen 1, key a)".into(),
            ));
            return;
        };
        let k = sp.synth.space().dim();
        if self.slider < k {
            self.apply(Command::NudgeComponent {
                index: self.slider,
                by: steps * 0.1,
            });
        } else if let Some(p) = sp.params.get(self.slider - k) {
            let step = param_step(p.range);
            let (name, kind) = (p.name.clone(), p.kind);
            let by = steps * step;
            if kind == ParamKind::Annotation
                && !self.session.body().state.annotations.contains_key(&name)
            {
                // An annotation not set yet starts from the middle of its range.
                let v = (p.range.0 + p.range.1) / 2.0 + by;
                self.apply(Command::SetParameter { name, value: v });
            } else {
                self.apply(Command::NudgeParameter { name, by });
            }
        }
    }
}

/// A slider step: a fiftieth of the range, rounded to 1, 2 or 5 times a power of ten.
pub fn param_step(range: (Real, Real)) -> Real {
    let raw = ((range.1 - range.0) / 50.0).abs().max(1e-9);
    let p = 10f64.powf(raw.log10().floor());
    let m = raw / p;
    let nice = if m < 1.5 {
        1.0
    } else if m < 3.5 {
        2.0
    } else if m < 7.5 {
        5.0
    } else {
        10.0
    };
    nice * p
}
