//! `populace` with no arguments, and `populace open DIR|DB`: the terminal workstation.

use super::{Outcome, out};
use clap::Args;
use std::path::PathBuf;

/// Arguments of `populace open`.
#[derive(Args, Debug, Default)]
pub struct OpenArgs {
    /// A project folder (reference.glb, examples, normalized/, populace.safetensors) or a
    /// database file. Default: the current folder.
    path: Option<PathBuf>,
    /// The rigged reference, when the folder has no reference.glb.
    #[arg(long)]
    reference: Option<PathBuf>,
    /// Instead of opening the workstation: replay N slider moves on the preview and print
    /// the frame times (needs a database; no terminal needed).
    #[arg(long, value_name = "N")]
    bench_frames: Option<usize>,
    /// Terminal size of --bench-frames, COLSxROWS.
    #[arg(long, default_value = "160x48", value_parser = parse_size)]
    size: (u16, u16),
    /// Image protocol of --bench-frames (kitty, sixel or iterm2, with 10x20-pixel cells);
    /// default half-block cells. The workstation itself asks the terminal (POPULACE_GRAPHICS).
    #[arg(long, requires = "bench_frames", value_parser = ["kitty", "sixel", "iterm2"])]
    graphics: Option<String>,
}

fn parse_size(s: &str) -> Result<(u16, u16), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("{s:?}: give COLSxROWS, e.g. 160x48"))?;
    let p = |v: &str| {
        v.parse::<u16>()
            .ok()
            .filter(|n| (10..=1000).contains(n))
            .ok_or_else(|| format!("{v:?}: a size from 10 to 1000 cells"))
    };
    Ok((p(w)?, p(h)?))
}

/// Runs the workstation (or its frame benchmark).
#[cfg(feature = "tui")]
pub fn run(args: &OpenArgs) -> Outcome {
    use populace::job::Job;
    use populace::session::Session;
    use populace::tui;
    let path = args.path.clone().unwrap_or_else(|| PathBuf::from("."));
    if let Some(n) = args.bench_frames {
        let s = Session::open(&path, args.reference.as_deref(), &Job::silent())?;
        let graphics = match args.graphics.as_deref().map(tui::graphics::Choice::parse) {
            Some(Ok(tui::graphics::Choice::Force(p))) => {
                Some(tui::graphics::Graphics::assumed(p, (10, 20)))
            }
            _ => None,
        };
        let report = tui::bench::bench_frames(s, n, args.size, tui::Theme::from_env(), graphics)?;
        return out(&report.to_string());
    }
    // Refuse before loading anything: a redirected stdout gets the pointer at once.
    tui::require_terminal()?;
    let s = Session::open(&path, args.reference.as_deref(), &Job::silent())?;
    tui::run(s)?;
    Ok(())
}

/// Without the `tui` feature there is no workstation.
#[cfg(not(feature = "tui"))]
pub fn run(_: &OpenArgs) -> Outcome {
    Err(populace::Error::invalid(
        "populace open",
        "this build has no terminal workstation (built without the `tui` feature)",
        "rebuild with default features, or use the subcommands (`populace --help`)",
    )
    .into())
}
