//! `populace repl`: the script console in a terminal, with line editing and history.

use super::Outcome;
use super::run::{SandboxArgs, cancel_on_ctrl_c};
use anyhow::Context;
use clap::Args;
use populace::script::{self, Console, Output, Reply};
use rustyline::error::ReadlineError;
use std::io::Write;
use std::path::PathBuf;
use std::sync::Arc;

/// Arguments of `populace repl`.
#[derive(Args, Debug)]
pub struct ReplArgs {
    /// History file (default: ~/.populace_history).
    #[arg(long)]
    history: Option<PathBuf>,
    /// Keep no history file.
    #[arg(long)]
    no_history: bool,
    #[command(flatten)]
    sandbox: SandboxArgs,
}

fn history_path(a: &ReplArgs) -> Option<PathBuf> {
    if a.no_history {
        return None;
    }
    a.history
        .clone()
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".populace_history")))
}

/// `populace repl`.
pub fn run(a: &ReplArgs) -> Outcome {
    let mut cfg = a.sandbox.config(cancel_on_ctrl_c())?;
    cfg.output = Output::Stream(Arc::new(|line: &str| {
        let mut o = std::io::stdout().lock();
        let _ = writeln!(o, "{line}");
        let _ = o.flush();
    }));
    let history = history_path(a);
    std::thread::Builder::new()
        .name("repl".into())
        .stack_size(script::STACK_BYTES)
        .spawn(move || session(&cfg, history))
        .context("starting the console thread")?
        .join()
        .map_err(|_| anyhow::anyhow!("the console thread panicked (a bug: please report it)"))?
}

fn session(cfg: &script::ScriptConfig, history: Option<PathBuf>) -> Outcome {
    let mut console = Console::new(cfg)?;
    let mut rl = rustyline::DefaultEditor::new().context("starting line editing")?;
    if let Some(h) = &history {
        // A missing history file is the first session, not an error.
        let _ = rl.load_history(h);
    }
    println!(
        "populace script console: help lists the functions, help NAME shows one; Ctrl-C stops a running line, Ctrl-D quits."
    );
    loop {
        let prompt = if console.is_pending() {
            "     ...> "
        } else {
            "populace> "
        };
        match rl.readline(prompt) {
            Ok(line) => {
                match console.eval(&line) {
                    Ok(Reply::Incomplete) => continue,
                    Ok(Reply::Value(v)) => {
                        if let Some(v) = v {
                            println!("{v}");
                        }
                    }
                    Err(e) => eprintln!("error: {e}"),
                }
                if let Some(last) = console.history().last() {
                    let _ = rl.add_history_entry(last.as_str());
                }
            }
            Err(ReadlineError::Interrupted) => {
                if console.is_pending() {
                    console.discard_pending();
                }
                println!("(Ctrl-D quits)");
            }
            Err(ReadlineError::Eof) => break,
            Err(e) => return Err(e.into()),
        }
    }
    if let Some(h) = &history {
        rl.save_history(h)
            .with_context(|| format!("writing the history to {}", h.display()))?;
    }
    Ok(())
}
