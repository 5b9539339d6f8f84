//! Subcommands, argument parsing and exit codes.
//!
//! Exit codes: 0 success (also when stdout is closed early, as by `| head`), 1 a script or
//! internal error, 2 bad input (the message names the file and the place), 130 cancelled.

mod analyze;
mod bench;
mod inspect;
mod measure;
mod models;
mod normalize;
mod open;
mod render;
mod samples;

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

/// Mass-produce rigged humanoid characters from a handful of example models.
#[derive(Parser, Debug)]
#[command(name = "populace", version, about, long_about = None)]
pub struct Cli {
    /// The subcommand; none opens the workstation on the current folder.
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Counts, bounds, validation, skeleton tree, clips and landmarks of a model file.
    Inspect {
        /// An OBJ, GLB or glTF file.
        file: PathBuf,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Convert a model between formats (chosen by extension: .obj, .glb, .x3d).
    Convert {
        /// Input model.
        input: PathBuf,
        /// Output model.
        output: PathBuf,
    },
    /// Pose a rigged model by one of its clips and write the deformed mesh.
    Pose {
        /// A rigged GLB.
        reference: PathBuf,
        /// Clip name.
        #[arg(long, default_value = "walk")]
        clip: String,
        /// Time in seconds.
        #[arg(long, default_value_t = 0.0)]
        time: f64,
        /// Output model (.obj, .glb, .x3d).
        output: PathBuf,
    },
    /// Render a model to a PNG (a view, or a turntable of N frames).
    Render(render::RenderArgs),
    /// Render many models to one labelled contact-sheet PNG.
    Sheet(render::SheetArgs),
    /// Measure a model: stature, lengths, girths, volume, mass, BMI (cm, L, kg).
    Measure {
        /// An OBJ or GLB with its landmarks sidecar.
        file: PathBuf,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Fit the reference to every example and bring each back to the rest pose.
    Normalize(normalize::NormalizeArgs),
    /// Write the built-in samples: a rigged reference humanoid and posed example bodies.
    Samples {
        /// Output folder (created if missing).
        #[arg(long)]
        out: PathBuf,
        /// Number of examples.
        #[arg(long, default_value_t = 12)]
        count: usize,
        /// Random seed (the same seed gives byte-identical files).
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
    /// PCA over normalized models into a database file (components, reference, quality).
    Analyze(analyze::AnalyzeArgs),
    /// Time the hot paths (run with --release; figures go to BENCHMARKS.md).
    Bench(bench::BenchArgs),
    /// The terminal workstation on a project folder or a database (also `populace` alone).
    Open(open::OpenArgs),
}

/// What a subcommand returns: text for stdout, or an error with its exit code.
pub type Outcome = anyhow::Result<()>;

/// Runs the command line.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let Some(command) = cli.command else {
        return finish(open::run(&open::OpenArgs::default()));
    };
    let result = match command {
        Command::Open(args) => open::run(&args),
        Command::Inspect { file, json } => inspect::run(&file, json),
        Command::Convert { input, output } => models::convert(&input, &output),
        Command::Pose {
            reference,
            clip,
            time,
            output,
        } => models::pose(&reference, &clip, time, &output),
        Command::Render(args) => render::render(&args),
        Command::Sheet(args) => render::sheet(&args),
        Command::Samples { out, count, seed } => samples::run(&out, count, seed),
        Command::Analyze(args) => analyze::run(&args),
        Command::Bench(args) => bench::run(&args),
        Command::Normalize(args) => normalize::run(&args),
        Command::Measure { file, json } => measure::run(&file, json),
    };
    finish(result)
}

/// Prints an error and maps it to an exit code.
fn finish(result: Outcome) -> ExitCode {
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            if let Some(io) = e.downcast_ref::<std::io::Error>()
                && io.kind() == std::io::ErrorKind::BrokenPipe
            {
                return ExitCode::SUCCESS;
            }
            let code = e
                .downcast_ref::<populace::Error>()
                .map_or(1, populace::Error::exit_code);
            eprintln!("error: {e}");
            ExitCode::from(code as u8)
        }
    }
}

/// Writes text to stdout, reporting a closed pipe as an error the caller maps to success.
pub fn out(text: &str) -> Outcome {
    use std::io::Write;
    let mut o = std::io::stdout().lock();
    o.write_all(text.as_bytes())?;
    o.flush()?;
    Ok(())
}
