//! The terminal workstation (`populace`, `populace open DIR|DB`): the thesis's 3D Studio Max
//! panels in a terminal, for technical artists working over SSH.
//!
//! Four screens: the pipeline (reference, examples and their fits, database, mappings, jobs),
//! the preview with the sliders (components in sigma, intuitive parameters with pins), the
//! plots (energy and threshold, GA fitness, fitting error, quality curves) and the console
//! (the Rhai engine of `populace repl`, [`scripting`]; `:CMD` lines are workstation commands).
//!
//! Shape (after ratatui's own apps and gitui): [`App`] holds the [`Session`] (the document,
//! changed only by [`crate::command::Command`]s) and the view state; events become commands
//! or view changes; `impl Widget for &App` draws by reading; slow work runs in [`jobs`] on
//! worker threads and comes back as commands. `ratatui::init` puts the terminal in raw mode
//! on the alternate screen and installs a panic hook that restores it; [`run`] adds mouse
//! capture to that hook and restores on every exit path. Only this module uses ratatui and
//! crossterm (through ratatui's re-export, so their versions cannot drift).
//!
//! The preview draws Kitty, Sixel or iTerm2 pictures where the terminal has them ([`graphics`],
//! `POPULACE_GRAPHICS`), half-block cells elsewhere.
//!
//! Not here yet: the landmark editor of issue 12, whose place is the preview's
//! [`preview::Source::Example`] view (select a landmark there, move it to the vertex under the
//! mouse, save the sidecar) once `landmarks::auto` lands.

pub mod app;
pub mod bench;
pub mod console;
pub mod graphics;
pub mod jobs;
pub mod keys;
mod marks;
pub mod pipeline;
pub mod plots;
pub mod preview;
pub mod resynth;
pub mod scripting;
pub mod sliders;
pub mod theme;
mod view;

pub use app::{App, Screen};
pub use theme::Theme;

use crate::error::{Error, Result};
use crate::session::Session;
use ratatui::crossterm::event::{self, DisableMouseCapture, EnableMouseCapture};
use ratatui::crossterm::execute;
use std::io::IsTerminal;
use std::time::Instant;

/// Refuses to start when stdout is not a terminal, pointing to the scriptable commands.
///
/// # Errors
/// [`Error::Invalid`] when stdout is redirected or piped.
pub fn require_terminal() -> Result<()> {
    if std::io::stdout().is_terminal() && std::io::stdin().is_terminal() {
        return Ok(());
    }
    Err(Error::invalid(
        "populace (the workstation)",
        "stdin or stdout is not a terminal",
        "run it in a terminal (over SSH: ssh -t); for scripted work use `populace run SCRIPT.rhai` \
         or `populace repl`, or the subcommands (`populace --help`)",
    ))
}

/// Puts the terminal back even when the loop returns early.
struct Restore;

impl Drop for Restore {
    fn drop(&mut self) {
        let _ = execute!(std::io::stdout(), DisableMouseCapture);
        ratatui::restore();
    }
}

/// Runs the workstation on `session` until the user quits.
///
/// # Errors
/// As [`require_terminal`]; [`Error::Io`] when the terminal cannot be set up or read.
pub fn run(session: Session) -> Result<()> {
    require_terminal()?;
    let io_err = |e: std::io::Error| Error::io("terminal", e);
    let mut terminal = ratatui::try_init().map_err(io_err)?;
    let _restore = Restore;
    // ratatui's hook restores raw mode and the screen; mouse capture must go too.
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let _ = execute!(std::io::stdout(), DisableMouseCapture);
        hook(info);
    }));
    execute!(std::io::stdout(), EnableMouseCapture).map_err(io_err)?;
    // Ask the terminal for an image protocol now: its answer must be read before any event.
    let choice = graphics::Choice::from_env();
    let pictures = choice
        .as_ref()
        .ok()
        .and_then(|c| graphics::Graphics::detect(*c));
    // The console runs the Rhai engine of `populace repl`, confined to the project folder.
    let engine = scripting::ScriptEngine::new(&session)?;
    let mut app = App::with(
        session,
        Theme::from_env(),
        jobs::Jobs::threaded(),
        Box::new(engine),
    );
    app.graphics = pictures;
    if let Err(e) = choice {
        app.status = Some((true, format!("{e}; the preview uses half blocks")));
    }
    loop {
        app.tick(Instant::now());
        terminal
            .draw(|f| f.render_widget(&app, f.area()))
            .map_err(io_err)?;
        if app.quit {
            break;
        }
        if event::poll(app.wait()).map_err(io_err)? {
            // Take every queued event before the next frame, so a held key or a drag does
            // not queue up frames.
            loop {
                let ev = event::read().map_err(io_err)?;
                app.event(&ev);
                if app.quit || !event::poll(std::time::Duration::ZERO).map_err(io_err)? {
                    break;
                }
            }
        }
    }
    app.jobs.cancel_all();
    Ok(())
}
