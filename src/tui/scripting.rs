//! The Rhai console of `populace repl` as the workstation's console engine: the same
//! [`script::Console`] (persistent scope, functions that stay defined, multi-line input, help),
//! evaluated on its own thread so a long script never freezes the screen; prints arrive while
//! it runs, Esc stops it through the engine's cancel token.
//!
//! A line starting with `:` is a workstation command instead (`:set stature 180`, `:analyze`,
//! `:help`): it goes to [`Commands`] and updates the panels like a key. When the project has a
//! saved database and a reference, the scope starts with `db` and `reference` loaded from them,
//! so scripts work on what the panels show.
//!
//! Rhai itself stays in `crate::script`; this module only calls its API.

use super::console::{Commands, Console, Reply};
use crate::error::{Error, Result};
use crate::job::Cancel;
use crate::script::{self, Output, OutputBuffer, ScriptConfig};
use crate::session::Session;
use std::path::Path;
use std::sync::mpsc::{Receiver, Sender, channel};

/// What the worker answers for one input.
enum Answer {
    /// The input is still open (a brace, a bracket, a call).
    More,
    /// It ran: the value of its last expression, if any.
    Value(Option<String>),
    /// A parse or run error, as text.
    Failed(String),
}

/// The script console on a worker thread.
pub struct ScriptEngine {
    tx: Option<Sender<String>>,
    rx: Receiver<Answer>,
    output: OutputBuffer,
    cancel: Cancel,
    /// Inputs sent and not answered yet.
    running: usize,
    /// The engine holds an unfinished multi-line input.
    open: bool,
}

/// `path` as a Rhai string literal.
fn literal(path: &Path) -> String {
    let s = path.to_string_lossy();
    format!("\"{}\"", s.replace('\\', "\\\\").replace('"', "\\\""))
}

impl ScriptEngine {
    /// A console confined to the session's folder (the same sandbox as `populace repl` run
    /// there), with `db` and `reference` in scope when the project has them on disk.
    ///
    /// # Errors
    /// [`Error::Invalid`] when the engine cannot be built (the folder does not exist) or its
    /// thread cannot start.
    pub fn new(session: &Session) -> Result<ScriptEngine> {
        let root = session.dir().to_path_buf();
        let output = OutputBuffer::default();
        let mut cfg = ScriptConfig::new(&root);
        cfg.output = Output::Buffer(output.clone());
        let cancel = cfg.cancel.clone();
        let mut console = script::Console::new(&cfg)?;
        // The token is cleared here when an input is sent, not on the worker (see submit).
        console.set_clears_cancel(false);
        let mut preload = Vec::new();
        let (db, saved) = session.database_file();
        if saved && db.is_file() {
            let rel = db.strip_prefix(&root).unwrap_or(db);
            preload.push(format!("let db = load_db({});", literal(rel)));
        }
        if let Some((Some(r), _)) = session.reference() {
            let rel = r.strip_prefix(&root).unwrap_or(r);
            preload.push(format!("let reference = load_reference({});", literal(rel)));
        }
        let (tx, inputs) = channel::<String>();
        let (answers, rx) = channel::<Answer>();
        let running = preload.len();
        for p in preload {
            // Sent before the thread starts: the first answers are the preloads'.
            let _ = tx.send(p);
        }
        std::thread::Builder::new()
            .name("console".into())
            .stack_size(script::STACK_BYTES)
            .spawn(move || {
                for line in inputs {
                    let a = match console.eval(&line) {
                        Ok(script::Reply::Incomplete) => Answer::More,
                        Ok(script::Reply::Value(v)) => Answer::Value(v),
                        Err(e) => Answer::Failed(e.to_string()),
                    };
                    if answers.send(a).is_err() {
                        break;
                    }
                }
            })
            .map_err(|e| {
                Error::invalid(
                    "the script console",
                    format!("its thread did not start: {e}"),
                    "free some memory and open the workstation again",
                )
            })?;
        Ok(ScriptEngine {
            tx: Some(tx),
            rx,
            output,
            cancel,
            running,
            open: false,
        })
    }

    fn printed(&self, out: &mut Vec<Reply>) {
        out.extend(self.output.take().into_iter().map(Reply::Text));
    }
}

impl Console for ScriptEngine {
    fn name(&self) -> &str {
        "rhai"
    }

    fn greeting(&self) -> String {
        "Rhai console (the engine of `populace repl`): `help` lists the functions, `help NAME` shows \
         one; `:CMD` runs a workstation command (`:help` lists them); Esc stops a running input"
            .into()
    }

    fn is_complete(&self, _: &str) -> bool {
        // The engine knows: it answers `More` for an open input and keeps the lines.
        true
    }

    fn is_open(&self) -> bool {
        self.open
    }

    fn submit(&mut self, source: &str, session: &Session) -> Vec<Reply> {
        if !self.open
            && let Some(cmd) = source.trim_start().strip_prefix(':')
        {
            return Commands.submit(cmd, session);
        }
        // Cleared when nothing runs, before the input is sent: an Esc from now on stops it,
        // even one pressed before the worker starts it. While an input runs the token is
        // left alone, so an Esc for it stops what was queued behind it too.
        if self.running == 0 {
            self.cancel.reset();
        }
        match &self.tx {
            Some(tx) if tx.send(source.to_string()).is_ok() => {
                self.running += 1;
                Vec::new()
            }
            _ => vec![Reply::Error(
                "the script console has stopped; `:CMD` workstation commands still work".into(),
            )],
        }
    }

    fn poll(&mut self) -> Vec<Reply> {
        let mut out = Vec::new();
        self.printed(&mut out);
        while let Ok(a) = self.rx.try_recv() {
            self.running = self.running.saturating_sub(1);
            // Prints made before the answer come before it.
            self.printed(&mut out);
            match a {
                Answer::More => self.open = true,
                Answer::Value(v) => {
                    self.open = false;
                    out.extend(v.map(Reply::Text));
                }
                Answer::Failed(e) => {
                    self.open = false;
                    out.push(Reply::Error(e));
                }
            }
        }
        out
    }

    fn busy(&self) -> bool {
        self.running > 0
    }

    fn cancel_token(&self) -> Option<&Cancel> {
        Some(&self.cancel)
    }
}

impl Drop for ScriptEngine {
    fn drop(&mut self) {
        // A running input stops at its next operation; the closed channel ends the thread.
        self.cancel.cancel();
        self.tx = None;
    }
}
