//! Script errors as users read them: `file:line:col: message`, the source line and a caret.

use rhai::{EvalAltResult, ParseError, Position};
use std::fmt;

/// What kind of failure stopped a script.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrorKind {
    /// The script does not parse.
    Parse,
    /// An error while running (a core error, a type mismatch, a thrown value, ...).
    Runtime,
    /// A sandbox limit was hit (operations, call depth, data sizes).
    Limit,
    /// The cancel token stopped it.
    Cancelled,
}

/// A compile or run error of a script, with where it happened.
#[derive(Debug, Clone, PartialEq)]
pub struct ScriptError {
    /// What kind of failure.
    pub kind: ErrorKind,
    /// The message (for core errors: the core's message with its "what to do").
    pub message: String,
    /// The script's name (its path, or `input 3` in the REPL).
    pub source_name: String,
    /// 1-based line, when known.
    pub line: Option<usize>,
    /// 1-based column, when known.
    pub column: Option<usize>,
    /// The text of that line.
    pub source_line: Option<String>,
    /// The script functions the error happened in, innermost last (`f` at line 3).
    pub calls: Vec<(String, Option<usize>)>,
}

impl ScriptError {
    fn at(kind: ErrorKind, message: String, name: &str, source: &str, pos: Position) -> Self {
        let line = pos.line();
        ScriptError {
            kind,
            message,
            source_name: name.to_string(),
            line,
            column: pos.position(),
            source_line: line
                .and_then(|l| source.lines().nth(l - 1))
                .map(str::to_string),
            calls: Vec::new(),
        }
    }

    /// A parse error of `source` (named `name`).
    pub fn from_parse(e: &ParseError, name: &str, source: &str) -> Self {
        Self::at(
            ErrorKind::Parse,
            e.err_type().to_string(),
            name,
            source,
            e.position(),
        )
    }

    /// A run error of `source` (named `name`): unwraps the calls it happened in down to the
    /// innermost error and its position.
    pub fn from_eval(e: &EvalAltResult, name: &str, source: &str) -> Self {
        let mut calls = Vec::new();
        let mut cur = e;
        loop {
            match cur {
                EvalAltResult::ErrorInFunctionCall(f, _, inner, pos) => {
                    calls.push((f.clone(), pos.line()));
                    cur = inner;
                }
                EvalAltResult::ErrorInModule(m, inner, pos) => {
                    calls.push((format!("module {m}"), pos.line()));
                    cur = inner;
                }
                _ => break,
            }
        }
        let (kind, message) = match cur {
            EvalAltResult::ErrorTerminated(..) => (ErrorKind::Cancelled, "cancelled".to_string()),
            EvalAltResult::ErrorRuntime(v, _) => (ErrorKind::Runtime, v.to_string()),
            EvalAltResult::ErrorTooManyOperations(_) => (
                ErrorKind::Limit,
                "too many operations: the script ran past its operation limit (an endless loop?); raise it with --max-operations N".to_string(),
            ),
            EvalAltResult::ErrorStackOverflow(_) => (
                ErrorKind::Limit,
                "call stack overflow: functions nested too deeply (endless recursion?); raise the limit with --max-call-depth N".to_string(),
            ),
            EvalAltResult::ErrorDataTooLarge(what, _) => (
                ErrorKind::Limit,
                format!("{what} exceeds the sandbox's limit; raise it with --max-string-size, --max-array-size or --max-map-size"),
            ),
            EvalAltResult::ErrorModuleNotFound(m, _) => (
                ErrorKind::Runtime,
                format!("import {m:?} refused: modules are not read from disk unless the script runs with --allow-import"),
            ),
            other => {
                let text = other.to_string();
                let suffix = format!(" ({})", other.position());
                let text = match text.strip_suffix(&suffix) {
                    Some(t) if !other.position().is_none() => t.to_string(),
                    _ => text,
                };
                (ErrorKind::Runtime, text)
            }
        };
        let mut s = Self::at(kind, message, name, source, cur.position());
        s.calls = calls;
        s
    }
}

impl fmt::Display for ScriptError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (self.line, self.column) {
            (Some(l), Some(c)) => write!(f, "{}:{l}:{c}: ", self.source_name)?,
            (Some(l), None) => write!(f, "{}:{l}: ", self.source_name)?,
            _ => write!(f, "{}: ", self.source_name)?,
        }
        write!(f, "{}", self.message)?;
        if let (Some(l), Some(text)) = (self.line, &self.source_line) {
            let w = l.to_string().len();
            write!(f, "\n {l} | {text}")?;
            if let Some(c) = self.column {
                // Keep tabs so the caret lines up under the same character.
                let pad: String = text
                    .chars()
                    .take(c.saturating_sub(1))
                    .map(|ch| if ch == '\t' { '\t' } else { ' ' })
                    .collect();
                write!(f, "\n {:w$} | {pad}^", "")?;
            }
        }
        for (name, line) in self.calls.iter().rev() {
            match line {
                Some(l) => write!(f, "\n  in {name}, called at line {l}")?,
                None => write!(f, "\n  in {name}")?,
            }
        }
        Ok(())
    }
}

impl std::error::Error for ScriptError {}
