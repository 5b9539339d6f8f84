//! `populace run SCRIPT.rhai [-- args]`: run a script in the sandbox, with a progress line.

use super::{Outcome, out};
use anyhow::Context;
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use populace::job::Cancel;
use populace::script::{self, ErrorKind, Limits, Output, ScriptConfig};
use std::io::Write;
use std::path::PathBuf;
use std::sync::Arc;

/// Sandbox flags shared by `run` and `repl`: limits can be raised, never removed.
#[derive(Args, Debug, Clone)]
pub struct SandboxArgs {
    /// Let `import "name"` read `name.rhai` modules (inside the allowed folders).
    #[arg(long)]
    allow_import: bool,
    /// Also allow file functions to use this folder (repeatable).
    #[arg(long, value_name = "DIR")]
    allow_path: Vec<PathBuf>,
    /// Most operations a script may run.
    #[arg(long, default_value_t = script::MAX_OPERATIONS, value_parser = clap::value_parser!(u64).range(1..))]
    max_operations: u64,
    /// Deepest call nesting.
    #[arg(long, default_value_t = script::MAX_CALL_DEPTH, value_parser = positive)]
    max_call_depth: usize,
    /// Longest string, in bytes.
    #[arg(long, default_value_t = script::MAX_STRING_SIZE, value_parser = positive)]
    max_string_size: usize,
    /// Most array elements.
    #[arg(long, default_value_t = script::MAX_ARRAY_SIZE, value_parser = positive)]
    max_array_size: usize,
    /// Most map entries.
    #[arg(long, default_value_t = script::MAX_MAP_SIZE, value_parser = positive)]
    max_map_size: usize,
}

fn positive(s: &str) -> Result<usize, String> {
    match s.parse::<usize>() {
        Ok(0) => Err("0 would remove the limit; give a positive number to raise it".into()),
        Ok(n) => Ok(n),
        Err(_) => Err(format!("{s:?} is not a whole number")),
    }
}

impl SandboxArgs {
    /// The script configuration for the current directory.
    pub fn config(&self, cancel: Cancel) -> anyhow::Result<ScriptConfig> {
        let root = std::env::current_dir().context("reading the working directory")?;
        let mut cfg = ScriptConfig::new(root);
        cfg.allow_import = self.allow_import;
        cfg.allow_paths = self.allow_path.clone();
        cfg.cancel = cancel;
        cfg.limits = Limits {
            operations: self.max_operations,
            call_depth: self.max_call_depth,
            expr_depth: script::MAX_EXPR_DEPTH,
            string_size: self.max_string_size,
            array_size: self.max_array_size,
            map_size: self.max_map_size,
        };
        Ok(cfg)
    }
}

/// Arguments of `populace run`.
#[derive(Args, Debug)]
pub struct RunArgs {
    /// The script.
    #[arg(required_unless_present = "api_docs")]
    script: Option<PathBuf>,
    /// Arguments for the script (after `--`), in its `args` array.
    #[arg(last = true)]
    args: Vec<String>,
    /// Print the script API reference (docs/scripting.md) and exit.
    #[arg(long)]
    api_docs: bool,
    #[command(flatten)]
    sandbox: SandboxArgs,
}

/// Sets `cancel` on Ctrl-C (once per process; later calls keep the first handler's token).
pub fn cancel_on_ctrl_c() -> Cancel {
    use std::sync::OnceLock;
    static TOKEN: OnceLock<Cancel> = OnceLock::new();
    TOKEN
        .get_or_init(|| {
            let c = Cancel::new();
            let h = c.clone();
            // The first Ctrl-C asks the script to stop; a second one, while it still has not,
            // ends the process. Without a handler Ctrl-C ends it at once, the right fallback.
            let _ = ctrlc::set_handler(move || {
                if h.is_cancelled() {
                    std::process::exit(130);
                }
                h.cancel();
            });
            c
        })
        .clone()
}

/// A progress bar on stderr (drawn only on a terminal) fed by the script's reports.
fn progress_bar() -> ProgressBar {
    let bar = ProgressBar::new(0);
    bar.set_style(
        ProgressStyle::with_template("{msg:32} [{bar:30}] {pos}/{len} {elapsed}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar
}

/// `populace run`.
pub fn run(a: &RunArgs) -> Outcome {
    if a.api_docs {
        return out(&script::reference_markdown(&script::docs()?));
    }
    let path = a.script.as_ref().context("no script given")?;
    let bytes = populace::io::read_bounded(path, 16 << 20)?;
    let source = String::from_utf8(bytes).map_err(|_| {
        populace::Error::format(
            path,
            populace::Location::File,
            "is not UTF-8 text",
            "save the script as UTF-8",
        )
    })?;
    let cancel = cancel_on_ctrl_c();
    let mut cfg = a.sandbox.config(cancel)?;
    let bar = progress_bar();
    let b = bar.clone();
    cfg.output = Output::Stream(Arc::new(move |line: &str| {
        b.suspend(|| {
            let mut o = std::io::stdout().lock();
            // A closed stdout (`| head`) must not stop the script's file output.
            let _ = writeln!(o, "{line}");
            let _ = o.flush();
        });
    }));
    let b = bar.clone();
    cfg.progress = Some(Arc::new(move |p: &populace::job::Progress| {
        b.set_length(p.total as u64);
        b.set_position(p.done as u64);
        b.set_message(p.message.clone());
    }));
    let engine = script::engine(&cfg)?;
    let name = path.display().to_string();
    let args = a.args.clone();
    // The error comes back once, from the script thread: its size does not matter.
    #[allow(clippy::result_large_err)]
    let result = std::thread::Builder::new()
        .name("script".into())
        .stack_size(script::STACK_BYTES)
        .spawn(move || script::run_script(&engine, &name, &source, &args))
        .context("starting the script thread")?
        .join()
        .map_err(|_| {
            anyhow::anyhow!("the script thread panicked (a bug: please report it with the script)")
        })?;
    bar.finish_and_clear();
    match result {
        Ok(()) => Ok(()),
        Err(e) if e.kind == ErrorKind::Cancelled => {
            Err(anyhow::Error::new(populace::Error::Cancelled).context(e.to_string()))
        }
        Err(e) => Err(anyhow::Error::new(ScriptFailed(e))),
    }
}

/// A script error: exit code 1 (not 2: the input files were fine, the script failed).
#[derive(Debug)]
pub struct ScriptFailed(pub script::ScriptError);

impl std::fmt::Display for ScriptFailed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.0.fmt(f)
    }
}

impl std::error::Error for ScriptFailed {}
