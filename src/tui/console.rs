//! The console: an input line (multi-line when the engine says the input is incomplete or a
//! line ends in `\`), a history, and a scrollable output pane, over an engine behind the
//! [`Console`] trait.
//!
//! [`Commands`] is the engine of the session's own command language (`help` lists it): each
//! line becomes a [`Command`] that the workstation applies, so typed commands update the
//! panels exactly like keys. An engine that evaluates on a worker thread (the Rhai engine of
//! `populace repl`) returns nothing from `submit` and hands its replies to `poll`.

use crate::command::Command;
use crate::job::Cancel;
use crate::session::Session;
use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers};

/// Most output lines kept.
pub const MAX_OUTPUT: usize = 5_000;
/// Most history entries kept.
pub const MAX_HISTORY: usize = 500;

/// What an engine answers.
#[derive(Debug)]
pub enum Reply {
    /// Output text.
    Text(String),
    /// An error, shown as one.
    Error(String),
    /// A command for the session (applied by the workstation like a key's).
    Command(Command),
}

/// A console engine.
pub trait Console: Send {
    /// The prompt's name.
    fn name(&self) -> &str;
    /// The first line of the output pane.
    fn greeting(&self) -> String {
        "populace console: type `help` for the commands; Enter runs, a line ending in \\ continues"
            .into()
    }
    /// False while `source` needs more lines (an open block, say).
    fn is_complete(&self, source: &str) -> bool;
    /// True while the engine itself holds an unfinished multi-line input (it keeps the lines
    /// and answers once the input closes).
    fn is_open(&self) -> bool {
        false
    }
    /// Evaluates `source`; replies that are ready now.
    fn submit(&mut self, source: &str, session: &Session) -> Vec<Reply>;
    /// Replies that arrived since the last call (from a worker thread).
    fn poll(&mut self) -> Vec<Reply> {
        Vec::new()
    }
    /// True while an evaluation runs.
    fn busy(&self) -> bool {
        false
    }
    /// The engine's cancel token, when its evaluations can be stopped.
    fn cancel_token(&self) -> Option<&Cancel> {
        None
    }
}

/// The session's command language as a console engine.
#[derive(Debug, Clone, Copy, Default)]
pub struct Commands;

impl Console for Commands {
    fn name(&self) -> &str {
        "cmd"
    }

    fn is_complete(&self, _: &str) -> bool {
        true
    }

    fn submit(&mut self, source: &str, session: &Session) -> Vec<Reply> {
        source
            .lines()
            .map(str::trim)
            .filter(|l| !l.is_empty() && !l.starts_with('#'))
            .map(|l| match Command::parse(l, session) {
                Ok(c) => Reply::Command(c),
                Err(e) => Reply::Error(e.to_string()),
            })
            .collect()
    }
}

/// One output line.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Line {
    /// Text.
    pub text: String,
    /// An error line.
    pub error: bool,
    /// An echoed input line.
    pub input: bool,
}

/// The console's state.
pub struct ConsoleState {
    engine: Box<dyn Console>,
    /// Lines typed so far for the current input (more than one when continued).
    pub pending: Vec<String>,
    /// The line being edited.
    pub input: String,
    /// Cursor position in `input` (chars).
    pub cursor: usize,
    /// Earlier inputs, oldest first.
    pub history: Vec<String>,
    history_pos: Option<usize>,
    /// Output lines, oldest first.
    pub output: Vec<Line>,
    /// Lines scrolled up from the bottom.
    pub scroll: usize,
}

impl ConsoleState {
    /// A console over `engine`.
    pub fn new(engine: Box<dyn Console>) -> ConsoleState {
        let mut c = ConsoleState {
            engine,
            pending: Vec::new(),
            input: String::new(),
            cursor: 0,
            history: Vec::new(),
            history_pos: None,
            output: Vec::new(),
            scroll: 0,
        };
        let hello = c.engine.greeting();
        c.push_output(&hello, false);
        c
    }

    /// The prompt.
    pub fn prompt(&self) -> String {
        if self.pending.is_empty() && !self.engine.is_open() {
            format!("{}> ", self.engine.name())
        } else {
            format!("{}. ", " ".repeat(self.engine.name().len()))
        }
    }

    /// The prompt of an input's first line.
    pub fn prompt_first(&self) -> String {
        format!("{}> ", self.engine.name())
    }

    /// Appends output (split into lines).
    pub fn push_output(&mut self, text: &str, error: bool) {
        for l in text.lines() {
            self.output.push(Line {
                text: l.to_string(),
                error,
                input: false,
            });
        }
        if self.output.len() > MAX_OUTPUT {
            let d = self.output.len() - MAX_OUTPUT;
            self.output.drain(..d);
        }
        self.scroll = 0;
    }

    /// Scrolls the output by `lines` (positive = back in time).
    pub fn scroll(&mut self, lines: i64) {
        let max = self.output.len().saturating_sub(1) as i64;
        self.scroll = (self.scroll as i64 + lines).clamp(0, max) as usize;
    }

    /// Pasted text goes into the input (newlines continue it).
    pub fn paste(&mut self, s: &str) {
        for ch in s.chars() {
            if ch == '\n' || ch == '\r' {
                self.pending.push(std::mem::take(&mut self.input));
                self.cursor = 0;
            } else {
                self.insert(ch);
            }
        }
    }

    fn insert(&mut self, ch: char) {
        let at = self.byte(self.cursor);
        self.input.insert(at, ch);
        self.cursor += 1;
    }

    fn byte(&self, chars: usize) -> usize {
        self.input
            .char_indices()
            .nth(chars)
            .map_or(self.input.len(), |(i, _)| i)
    }

    /// Edits the input; returns the complete source when Enter finishes one.
    pub fn key(&mut self, k: &KeyEvent) -> Option<String> {
        let ctrl = k.modifiers.contains(KeyModifiers::CONTROL);
        match k.code {
            KeyCode::Enter => {
                let line = std::mem::take(&mut self.input);
                self.cursor = 0;
                let continued = line.ends_with('\\') || k.modifiers.contains(KeyModifiers::ALT);
                let line = line.strip_suffix('\\').unwrap_or(&line).to_string();
                self.pending.push(line);
                let src = self.pending.join("\n");
                if continued || !self.engine.is_complete(&src) {
                    return None;
                }
                self.pending.clear();
                self.history_pos = None;
                if !src.trim().is_empty() && self.history.last() != Some(&src) {
                    self.history.push(src.clone());
                    if self.history.len() > MAX_HISTORY {
                        self.history.remove(0);
                    }
                }
                for (i, l) in src.lines().enumerate() {
                    let p = if i == 0 { self.prompt() } else { "  . ".into() };
                    self.output.push(Line {
                        text: format!("{p}{l}"),
                        error: false,
                        input: true,
                    });
                }
                self.scroll = 0;
                return Some(src);
            }
            KeyCode::Char('u') if ctrl => {
                self.input.clear();
                self.cursor = 0;
            }
            KeyCode::Char('a') if ctrl => self.cursor = 0,
            KeyCode::Char('e') if ctrl => self.cursor = self.input.chars().count(),
            KeyCode::Char('l') if ctrl => self.output.clear(),
            KeyCode::Char(ch) if !ctrl => self.insert(ch),
            KeyCode::Backspace if self.cursor > 0 => {
                self.cursor -= 1;
                let at = self.byte(self.cursor);
                self.input.remove(at);
            }
            KeyCode::Delete if self.cursor < self.input.chars().count() => {
                let at = self.byte(self.cursor);
                self.input.remove(at);
            }
            KeyCode::Left => self.cursor = self.cursor.saturating_sub(1),
            KeyCode::Right => self.cursor = (self.cursor + 1).min(self.input.chars().count()),
            KeyCode::Home => self.cursor = 0,
            KeyCode::End => self.cursor = self.input.chars().count(),
            KeyCode::Up => self.recall(-1),
            KeyCode::Down => self.recall(1),
            KeyCode::PageUp => self.scroll(10),
            KeyCode::PageDown => self.scroll(-10),
            _ => {}
        }
        None
    }

    fn recall(&mut self, d: i64) {
        if self.history.is_empty() {
            return;
        }
        let n = self.history.len() as i64;
        let pos = match self.history_pos {
            None if d < 0 => n - 1,
            None => return,
            Some(p) => p as i64 + d,
        };
        if pos >= n {
            self.history_pos = None;
            self.input.clear();
        } else {
            let p = pos.max(0) as usize;
            self.history_pos = Some(p);
            // A multi-line entry comes back joined by continuation marks.
            self.input = self.history[p].replace('\n', "\\ ");
        }
        self.cursor = self.input.chars().count();
    }

    /// Evaluates a complete input.
    pub fn submit(&mut self, source: &str, session: &Session) -> Vec<Reply> {
        // A continued command line reads as separate lines.
        let src = source.replace("\\ ", "\n");
        self.engine.submit(&src, session)
    }

    /// Replies from a worker-thread engine.
    pub fn poll(&mut self) -> Vec<Reply> {
        self.engine.poll()
    }

    /// True while the engine evaluates.
    pub fn busy(&self) -> bool {
        self.engine.busy()
    }

    /// Cancels a running evaluation; true if one was asked to stop.
    pub fn cancel(&mut self) -> bool {
        match self.engine.cancel_token() {
            Some(c) if self.engine.busy() => {
                c.cancel();
                true
            }
            _ => false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn key(c: KeyCode) -> KeyEvent {
        KeyEvent::new(c, KeyModifiers::NONE)
    }

    fn typed(c: &mut ConsoleState, s: &str) -> Option<String> {
        for ch in s.chars() {
            c.key(&key(KeyCode::Char(ch)));
        }
        c.key(&key(KeyCode::Enter))
    }

    #[test]
    fn lines_continue_recall_and_parse() {
        let mut c = ConsoleState::new(Box::new(Commands));
        assert_eq!(typed(&mut c, "reset\\"), None);
        assert_eq!(c.prompt(), "   . ");
        assert_eq!(typed(&mut c, "undo").as_deref(), Some("reset\nundo"));
        assert_eq!(c.prompt(), "cmd> ");
        c.key(&key(KeyCode::Up));
        assert_eq!(c.input, "reset\\ undo");
        c.key(&key(KeyCode::Backspace));
        assert_eq!(c.input, "reset\\ und");
        let s = Session::empty("/tmp");
        let r = c.submit("reset\\ undo", &s);
        assert!(matches!(
            r[..],
            [
                Reply::Command(Command::Reset),
                Reply::Command(Command::Undo)
            ]
        ));
        let r = c.submit("jump", &s);
        assert!(matches!(&r[..], [Reply::Error(e)] if e.contains("unknown command")));
        assert!(c.output.iter().any(|l| l.input && l.text == "cmd> reset"));
        c.push_output("a\nb", true);
        c.scroll(100);
        assert_eq!(c.scroll, c.output.len() - 1);
    }
}
