//! Rhai scripting: the whole pipeline as script functions, one engine for `populace run`,
//! `populace repl` and the workstation's console.
//!
//! # The contract (what the CLI and the TUI call)
//!
//! - [`engine`]`(&ScriptConfig) -> rhai::Engine`: a sandboxed engine with every populace
//!   function registered (the list, with signatures, is [`docs`] and `docs/scripting.md`).
//! - [`Console`]: what a REPL or a console panel drives, from any thread (it is `Send`):
//!   `Console::new(&ScriptConfig)`, `eval(line) -> Result<Reply, ScriptError>` (a persistent
//!   scope: variables and functions defined earlier stay usable; [`Reply::Incomplete`] while a
//!   multi-line input is still open), `history()`, `help(Some("load"))`, `cancel_token()`
//!   (set it from another thread, e.g. on Esc or Ctrl-C: the running script stops at its next
//!   operation and long core calls stop at their next check), `output()` (the print buffer,
//!   drained with [`OutputBuffer::take`] while a script runs or after).
//! - [`run_script`]: compile and run a whole file (what `populace run` does).
//! - [`ScriptConfig`]: the working directory the file functions are confined to, extra
//!   allowed paths, whether `import` may read modules, the [`Limits`], the cancel token, where
//!   `print` goes ([`Output`]) and where long calls report progress (the `run` progress line,
//!   the TUI's job panel).
//!
//! Run engines on a thread with at least [`STACK_BYTES`] of stack: deep script recursion is
//! stopped by [`Limits::call_depth`], but each level needs native stack.
//!
//! # The sandbox
//! Operations, call depth, expression depth and string, array and map sizes are limited
//! ([`Limits`], defaults [`MAX_OPERATIONS`] ...); flags raise them, nothing removes them (0 is
//! refused, since Rhai reads 0 as "unlimited"). `import` is refused unless
//! [`ScriptConfig::allow_import`]. Every path a script gives is resolved against
//! [`ScriptConfig::root`] and refused outside it and [`ScriptConfig::allow_paths`] (symbolic
//! links are followed before the check). `print` and `debug` never reach the process's
//! stdout directly: they go to [`ScriptConfig::output`].
//!
//! Rhai lives only here: no other module registers script functions or depends on `rhai`.

mod api_io;
mod api_landmarks;
mod api_map;
mod api_model;
mod api_pipeline;
mod api_render;
mod console;
mod context;
mod convert;
mod error;
mod registry;
mod sandbox;
mod types;

pub use console::{Console, Reply};
pub use error::{ErrorKind, ScriptError};
pub use registry::{FnDoc, help_text, reference_markdown};
pub use sandbox::Jail;
pub use types::{ScriptDb, ScriptModel};

use crate::error::{Error, Result};
use crate::job::{Cancel, Progress};
use rhai::{Dynamic, Engine, Scope};
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

/// Default most operations a script may run (a `loop {}` stops after this many).
pub const MAX_OPERATIONS: u64 = 20_000_000;
/// Default deepest call nesting (script functions calling each other or themselves).
pub const MAX_CALL_DEPTH: usize = 64;
/// Default deepest expression nesting at top level (inside functions: half of it).
pub const MAX_EXPR_DEPTH: usize = 64;
/// Default longest string, in bytes.
pub const MAX_STRING_SIZE: usize = 16 << 20;
/// Default most elements in arrays (counted over nested arrays too).
pub const MAX_ARRAY_SIZE: usize = 1_000_000;
/// Default most entries in object maps.
pub const MAX_MAP_SIZE: usize = 100_000;
/// Native stack an engine's thread should have (the CLI runs scripts on such a thread).
pub const STACK_BYTES: usize = 64 << 20;
/// Operations between two checks of the cancel token.
const CANCEL_EVERY: u64 = 1024;

/// The sandbox's limits. Every field must be at least 1.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limits {
    /// Most operations per evaluation.
    pub operations: u64,
    /// Deepest call nesting.
    pub call_depth: usize,
    /// Deepest expression nesting.
    pub expr_depth: usize,
    /// Longest string (bytes).
    pub string_size: usize,
    /// Most array elements.
    pub array_size: usize,
    /// Most map entries.
    pub map_size: usize,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            operations: MAX_OPERATIONS,
            call_depth: MAX_CALL_DEPTH,
            expr_depth: MAX_EXPR_DEPTH,
            string_size: MAX_STRING_SIZE,
            array_size: MAX_ARRAY_SIZE,
            map_size: MAX_MAP_SIZE,
        }
    }
}

impl Limits {
    /// Checks that no limit is 0 (Rhai would read it as "no limit").
    ///
    /// # Errors
    /// [`Error::Invalid`] naming the limit.
    pub fn check(&self) -> Result<()> {
        let all = [
            ("operations", self.operations as usize),
            ("call depth", self.call_depth),
            ("expression depth", self.expr_depth),
            ("string size", self.string_size),
            ("array size", self.array_size),
            ("map size", self.map_size),
        ];
        match all.iter().find(|(_, v)| *v == 0) {
            Some((name, _)) => Err(Error::invalid(
                format!("script limit {name}"),
                "is 0; a limit can be raised but not removed",
                "give a positive number",
            )),
            None => Ok(()),
        }
    }
}

/// Where `print` and `debug` lines go.
#[derive(Clone)]
pub enum Output {
    /// Into a buffer the caller drains (the REPL, the TUI console).
    Buffer(OutputBuffer),
    /// To a function, line by line as they come (`populace run` writes them to stdout).
    Stream(Arc<dyn Fn(&str) + Send + Sync>),
}

impl Output {
    fn emit(&self, line: &str) {
        match self {
            Output::Buffer(b) => b.push(line),
            Output::Stream(f) => f(line),
        }
    }
}

/// A shared buffer of printed lines.
#[derive(Debug, Clone, Default)]
pub struct OutputBuffer(Arc<Mutex<Vec<String>>>);

impl OutputBuffer {
    /// Appends a line.
    pub fn push(&self, line: &str) {
        if let Ok(mut v) = self.0.lock() {
            v.push(line.to_string());
        }
    }

    /// Takes every line printed since the last call.
    pub fn take(&self) -> Vec<String> {
        self.0
            .lock()
            .map(|mut v| std::mem::take(&mut *v))
            .unwrap_or_default()
    }
}

/// Where long calls (normalize, analyze, map_ga, batch_export) and `progress(i, n)` report.
pub type ProgressSink = Arc<dyn Fn(&Progress) + Send + Sync>;

/// How to build an engine.
#[derive(Clone)]
pub struct ScriptConfig {
    /// The working directory: relative paths start here, and file functions stay inside it.
    pub root: PathBuf,
    /// Other folders (or files) file functions may use.
    pub allow_paths: Vec<PathBuf>,
    /// Let `import "name"` read `name.rhai` modules (from inside the allowed paths only).
    pub allow_import: bool,
    /// The limits.
    pub limits: Limits,
    /// Set to stop a running script.
    pub cancel: Cancel,
    /// Where `print` and `debug` go.
    pub output: Output,
    /// Where progress goes (`None`: nowhere).
    pub progress: Option<ProgressSink>,
}

impl ScriptConfig {
    /// Defaults confined to `root`: default limits, no import, a fresh cancel token, print
    /// into a fresh buffer, no progress sink.
    pub fn new(root: impl Into<PathBuf>) -> Self {
        ScriptConfig {
            root: root.into(),
            allow_paths: Vec::new(),
            allow_import: false,
            limits: Limits::default(),
            cancel: Cancel::new(),
            output: Output::Buffer(OutputBuffer::default()),
            progress: None,
        }
    }
}

/// A sandboxed engine with the whole populace API registered.
///
/// # Errors
/// [`Error::Invalid`] for a zero limit or a root or allowed path that does not exist.
pub fn engine(cfg: &ScriptConfig) -> Result<Engine> {
    Ok(engine_with_docs(cfg)?.0)
}

/// [`engine`] and the documentation of every function it registered, in registration order.
///
/// # Errors
/// As [`engine`].
pub fn engine_with_docs(cfg: &ScriptConfig) -> Result<(Engine, Arc<Vec<FnDoc>>)> {
    cfg.limits.check()?;
    let jail = Jail::new(&cfg.root, &cfg.allow_paths)?;
    let mut e = Engine::new();
    let l = &cfg.limits;
    e.set_max_operations(l.operations)
        .set_max_call_levels(l.call_depth)
        .set_max_expr_depths(l.expr_depth, (l.expr_depth / 2).max(1))
        .set_max_string_size(l.string_size)
        .set_max_array_size(l.array_size)
        .set_max_map_size(l.map_size);
    if cfg.allow_import {
        e.set_module_resolver(sandbox::resolver(&jail));
    } else {
        e.set_module_resolver(rhai::module_resolvers::DummyModuleResolver::new());
    }
    let out = cfg.output.clone();
    e.on_print(move |s| out.emit(s));
    let out = cfg.output.clone();
    e.on_debug(move |s, _, pos| {
        let at = if pos.is_none() {
            String::new()
        } else {
            format!(" (line {})", pos.line().unwrap_or(0))
        };
        out.emit(&format!("[debug{at}] {s}"));
    });
    let cancel = cfg.cancel.clone();
    e.on_progress(move |ops| {
        (ops % CANCEL_EVERY == 0 && cancel.is_cancelled()).then(|| Dynamic::from("cancelled"))
    });
    let ctx = Arc::new(context::Ctx {
        jail,
        cancel: cfg.cancel.clone(),
        progress: cfg.progress.clone(),
    });
    let mut api = registry::Api::new(&mut e);
    types::register(&mut api);
    api_model::register(&mut api, &ctx);
    api_io::register(&mut api, &ctx);
    api_pipeline::register(&mut api, &ctx);
    api_landmarks::register(&mut api, &ctx);
    api_map::register(&mut api, &ctx);
    api_render::register(&mut api, &ctx);
    api.section("Help");
    api.record(
        "help",
        "help() -> string",
        "Every function's signature, by section.",
    );
    api.record("help", "help(name: string) -> string", "The signatures and help of the functions called `name` (`help(\"solve\")`, `help(\"Model.bounds\")`).");
    let docs = api.finish();
    let d = docs.clone();
    e.register_fn("help", move || help_text(&d, None));
    let d = docs.clone();
    e.register_fn("help", move |n: &str| help_text(&d, Some(n)));
    Ok((e, docs))
}

/// The documentation of every registered function (from an engine built for the current
/// directory).
///
/// # Errors
/// As [`engine`].
pub fn docs() -> Result<Arc<Vec<FnDoc>>> {
    Ok(engine_with_docs(&ScriptConfig::new("."))?.1)
}

/// Compiles and runs a whole script named `name` (for error messages), with `args` in the
/// variable `args` (an array of strings).
///
/// # Errors
/// [`ScriptError`] with the file, line, column and source line of a compile or run error;
/// [`ErrorKind::Cancelled`] when the cancel token stopped it.
// One error per failed script: its plain fields are what callers read.
#[allow(clippy::result_large_err)]
pub fn run_script(
    engine: &Engine,
    name: &str,
    source: &str,
    args: &[String],
) -> std::result::Result<(), ScriptError> {
    let mut ast = engine
        .compile(source)
        .map_err(|e| ScriptError::from_parse(&e, name, source))?;
    ast.set_source(name);
    let mut scope = Scope::new();
    let argv: rhai::Array = args.iter().map(|a| Dynamic::from(a.clone())).collect();
    scope.push("args", argv);
    engine
        .run_ast_with_scope(&mut scope, &ast)
        .map_err(|e| ScriptError::from_eval(&e, name, source))
}

#[cfg(test)]
mod tests;
