//! Subcommands, argument parsing and exit codes.
//!
//! Exit codes: 0 success (also when stdout is closed early, as by `| head`), 1 a script or
//! internal error, 2 bad input (the message names the file and the place), 130 cancelled.

mod analyze;
mod batch;
mod bench;
mod demo;
mod inspect;
mod landmarks;
mod map;
mod measure;
mod models;
mod normalize;
mod open;
mod render;
mod repl;
mod rig;
mod run;
mod samples;
mod synthesize;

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
        /// An OBJ, GLB or glTF file, or a database (.db, .safetensors).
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
        /// A textured model's external images in a GLB: copied beside it, embedded in it, or
        /// referenced by the URI they came with (embedded images always stay embedded).
        #[arg(long, value_enum, default_value = "copy")]
        images: models::ImagesArg,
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
        /// A textured model's external images in a GLB: copied beside it, embedded in it, or
        /// referenced by the URI they came with (embedded images always stay embedded).
        #[arg(long, value_enum, default_value = "copy")]
        images: models::ImagesArg,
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
    /// Place landmarks and contours on an example automatically and write its sidecar.
    Landmarks(landmarks::LandmarksArgs),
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
    /// Learn the intuitive-parameter mappings of a database (and run the thesis's GA).
    Map(map::MapArgs),
    /// Make one rigged body from parameters or coordinates, or export the shape space.
    Synthesize(synthesize::SynthArgs),
    /// Rig a body made from the reference's mesh (same vertices, same order) like the reference.
    Rig(rig::RigArgs),
    /// Make many rigged bodies: random draws, grids over parameters, or a JSON spec; shardable.
    Batch(batch::BatchArgs),
    /// Run the whole pipeline on the built-in samples into populace-demo/.
    Demo(demo::DemoArgs),
    /// Time the hot paths (run with --release; figures go to BENCHMARKS.md).
    Bench(bench::BenchArgs),
    /// The terminal workstation on a project folder or a database (also `populace` alone).
    Open(open::OpenArgs),
    /// Run a Rhai script in the sandbox (`populace run SCRIPT.rhai -- ARGS`; see docs/scripting.md).
    Run(run::RunArgs),
    /// The interactive script console: persistent scope, history, multi-line input, help.
    Repl(repl::ReplArgs),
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
        Command::Convert {
            input,
            output,
            images,
        } => models::convert(&input, &output, images),
        Command::Pose {
            reference,
            clip,
            time,
            images,
            output,
        } => models::pose(&reference, &clip, time, &output, images),
        Command::Render(args) => render::render(&args),
        Command::Sheet(args) => render::sheet(&args),
        Command::Samples { out, count, seed } => samples::run(&out, count, seed),
        Command::Analyze(args) => analyze::run(&args),
        Command::Bench(args) => bench::run(&args),
        Command::Demo(args) => demo::run(&args),
        Command::Batch(args) => batch::run(&args),
        Command::Map(args) => map::run(&args),
        Command::Synthesize(args) => synthesize::run(&args),
        Command::Rig(args) => rig::run(&args),
        Command::Normalize(args) => normalize::run(&args),
        Command::Landmarks(args) => landmarks::run(&args),
        Command::Measure { file, json } => measure::run(&file, json),
        Command::Run(args) => run::run(&args),
        Command::Repl(args) => repl::run(&args),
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

/// A progress bar on stderr (drawn only on a terminal) with an ETA, and a job feeding it.
pub fn progress(total: u64, what: &str) -> (indicatif::ProgressBar, populace::job::Job) {
    let bar = indicatif::ProgressBar::new(total);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{msg:40} [{bar:30}] {pos}/{len} {elapsed} (eta {eta})",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    bar.set_message(what.to_string());
    let b = bar.clone();
    let job = populace::job::Job::new(populace::job::Cancel::new(), move |p| {
        b.set_length(p.total as u64);
        b.set_position(p.done as u64);
        b.set_message(p.message.clone());
    });
    (bar, job)
}

/// Writes text to stdout, reporting a closed pipe as an error the caller maps to success.
pub fn out(text: &str) -> Outcome {
    use std::io::Write;
    let mut o = std::io::stdout().lock();
    o.write_all(text.as_bytes())?;
    o.flush()?;
    Ok(())
}
