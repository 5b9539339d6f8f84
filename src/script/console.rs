//! The interactive console shared by `populace repl` and the workstation: a persistent scope,
//! functions that stay defined, history, multi-line input, help, cancellation.

use super::error::ScriptError;
use super::registry::{FnDoc, help_text};
use super::types::{ScriptDb, ScriptModel};
use super::{Output, OutputBuffer, ScriptConfig};
use crate::job::Cancel;
use rhai::{AST, Dynamic, Engine, ParseErrorType, Scope};
use std::sync::Arc;

/// What one input gave.
#[derive(Debug, Clone, PartialEq)]
pub enum Reply {
    /// The input is not finished (an open brace, bracket or call): send the next line.
    Incomplete,
    /// It ran; the value of its last expression as text, `None` for `()`.
    Value(Option<String>),
}

/// An engine with a persistent scope.
pub struct Console {
    engine: Engine,
    docs: Arc<Vec<FnDoc>>,
    scope: Scope<'static>,
    functions: AST,
    pending: String,
    history: Vec<String>,
    output: Option<OutputBuffer>,
    cancel: Cancel,
    clears_cancel: bool,
}

impl Console {
    /// A console with an engine built from `cfg` (`args` is an empty array).
    ///
    /// # Errors
    /// As [`super::engine`].
    pub fn new(cfg: &ScriptConfig) -> crate::Result<Console> {
        let (engine, docs) = super::engine_with_docs(cfg)?;
        let mut scope = Scope::new();
        scope.push("args", rhai::Array::new());
        Ok(Console {
            engine,
            docs,
            scope,
            functions: AST::empty(),
            pending: String::new(),
            history: Vec::new(),
            output: match &cfg.output {
                Output::Buffer(b) => Some(b.clone()),
                Output::Stream(_) => None,
            },
            cancel: cfg.cancel.clone(),
            clears_cancel: true,
        })
    }

    /// Whether [`Console::eval`] clears the cancel token before it runs an input (the
    /// default, right for `populace repl`, where inputs are typed one after another). A
    /// console evaluated on a worker thread turns it off and clears the token itself when it
    /// sends an input: cleared on the worker, a cancel given between the send and the start
    /// of the evaluation would be lost.
    pub fn set_clears_cancel(&mut self, on: bool) {
        self.clears_cancel = on;
    }

    /// Evaluates one line. Lines accumulate while the input is incomplete; a blank line
    /// while incomplete is kept too (it may be inside a function body). The cancel token is
    /// cleared first (unless [`Console::set_clears_cancel`] turned that off), so a cancel
    /// meant for the previous input does not stop this one.
    ///
    /// # Errors
    /// [`ScriptError`] for a parse error (the pending input is dropped) or a run error (the
    /// scope keeps what ran before the error).
    // One error per failed input, never in a loop: its plain fields are the console's contract.
    #[allow(clippy::result_large_err)]
    pub fn eval(&mut self, line: &str) -> Result<Reply, ScriptError> {
        if self.pending.is_empty() {
            if let Some(text) = self.help_command(line.trim()) {
                self.history.push(line.trim().to_string());
                return Ok(Reply::Value(Some(text)));
            }
            if line.trim().is_empty() {
                return Ok(Reply::Value(None));
            }
        }
        if !self.pending.is_empty() {
            self.pending.push('\n');
        }
        self.pending.push_str(line);
        let src = self.pending.clone();
        let name = format!("input {}", self.history.len() + 1);
        let ast = match self.engine.compile_with_scope(&self.scope, &src) {
            Ok(a) => a,
            Err(e) if is_incomplete(e.err_type(), e.position(), &src) => {
                return Ok(Reply::Incomplete);
            }
            Err(e) => {
                self.pending.clear();
                self.history.push(src.clone());
                return Err(ScriptError::from_parse(&e, &name, &src));
            }
        };
        self.pending.clear();
        self.history.push(src.clone());
        if self.clears_cancel {
            self.cancel.reset();
        }
        let mut merged = self.functions.merge(&ast);
        let r = self
            .engine
            .eval_ast_with_scope::<Dynamic>(&mut self.scope, &merged);
        merged.clear_statements();
        self.functions = merged;
        match r {
            Ok(v) => Ok(Reply::Value((!v.is_unit()).then(|| show(&v)))),
            Err(e) => Err(ScriptError::from_eval(&e, &name, &src)),
        }
    }

    /// True while a multi-line input is open.
    pub fn is_pending(&self) -> bool {
        !self.pending.is_empty()
    }

    /// Drops an open multi-line input.
    pub fn discard_pending(&mut self) {
        self.pending.clear();
    }

    /// Every input evaluated so far (multi-line inputs as one entry), oldest first.
    pub fn history(&self) -> &[String] {
        &self.history
    }

    /// The help text: all functions (`None`) or one.
    pub fn help(&self, name: Option<&str>) -> String {
        help_text(&self.docs, name)
    }

    /// The documentation of the registered functions.
    pub fn docs(&self) -> &[FnDoc] {
        &self.docs
    }

    /// The cancel token: set it from another thread to stop the running input.
    pub fn cancel_token(&self) -> Cancel {
        self.cancel.clone()
    }

    /// The print buffer (`None` when the config streams prints elsewhere).
    pub fn output(&self) -> Option<&OutputBuffer> {
        self.output.as_ref()
    }

    /// The names of the variables in scope, for completion.
    pub fn variables(&self) -> Vec<String> {
        self.scope.iter().map(|(n, _, _)| n.to_string()).collect()
    }

    /// `help`, `help name`, `help(name)` without quotes: the REPL's shortcuts.
    fn help_command(&self, line: &str) -> Option<String> {
        let line = line.trim_end_matches(';').trim();
        if line == "help" || line == "help()" {
            return Some(self.help(None));
        }
        let rest = line.strip_prefix("help")?;
        let name = rest
            .trim()
            .trim_start_matches('(')
            .trim_end_matches(')')
            .trim()
            .trim_matches('"');
        let ok = !name.is_empty()
            && name
                .chars()
                .all(|c| c.is_alphanumeric() || c == '_' || c == '.');
        (ok && (rest.starts_with(' ') || rest.starts_with('('))).then(|| self.help(Some(name)))
    }
}

/// True when a parse error only says the input ended too early.
pub fn is_incomplete(e: &ParseErrorType, pos: rhai::Position, src: &str) -> bool {
    let at_end = || {
        let lines = src.lines().count().max(1);
        match pos.line() {
            None => true,
            Some(l) if l > lines => true,
            Some(l) if l == lines => {
                let last = src.lines().last().unwrap_or("").trim_end();
                pos.position().is_none_or(|c| c > last.chars().count())
            }
            _ => false,
        }
    };
    match e {
        ParseErrorType::UnexpectedEOF => true,
        ParseErrorType::MissingToken(..)
        | ParseErrorType::MissingSymbol(..)
        | ParseErrorType::ExprExpected(..) => at_end(),
        ParseErrorType::BadInput(rhai::LexError::UnterminatedString) => {
            src.matches('`').count() % 2 == 1
        }
        _ => false,
    }
}

/// A value as the console shows it.
pub fn show(v: &Dynamic) -> String {
    if let Some(m) = v.read_lock::<ScriptModel>() {
        return m.to_string();
    }
    if let Some(d) = v.read_lock::<ScriptDb>() {
        return d.to_string();
    }
    if v.is_array() || v.is_map() {
        return format!("{v:?}");
    }
    v.to_string()
}
