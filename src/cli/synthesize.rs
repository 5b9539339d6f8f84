//! `populace synthesize`: one body from intuitive parameters or coordinates.

use super::{Outcome, out};
use clap::Args;
use populace::batch::Range;
use populace::io::{self, db::Database};
use populace::mapping::artistic::Method;
use populace::mapping::constrained::SolveConfig;
use populace::mapping::store::Mappings;
use populace::pipeline;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::PathBuf;

/// Arguments of `populace synthesize`.
#[derive(Args, Debug)]
pub struct SynthArgs {
    /// The database.
    #[arg(long)]
    db: PathBuf,
    /// A parameter `name=value` (repeatable): a measurement in cm/kg (`stature=182`) or an
    /// annotation (`muscle=0.7`).
    #[arg(long = "param")]
    params: Vec<String>,
    /// A measurement to hold at the starting body's value while the parameters are reached
    /// (repeatable: `--pin waist --pin hips`). Unpinned measurements follow the data: the
    /// least unusual body that meets the request.
    #[arg(long = "pin")]
    pins: Vec<String>,
    /// The plausibility bound, in standard deviations (as of one dimension: 3 holds 99.73% of
    /// a Gaussian population), on the body's Mahalanobis distance from the mean. 5 admits every
    /// example with a margin: the 24 MakeHuman bodies lie at up to 4.4 (low and full reference).
    #[arg(long, default_value_t = SolveConfig::default().bound)]
    bound: f64,
    /// Coordinates instead of parameters, comma-separated (missing ones are 0).
    #[arg(long, value_delimiter = ',', conflicts_with = "params")]
    y: Vec<f64>,
    /// Map annotations with the RBF network instead of the database's best mapping (the
    /// one with the smallest leave-one-out error `populace map` reports).
    #[arg(long)]
    rbf: bool,
    /// Write the whole shape space instead: the mean body with one morph target per
    /// component (scaled by its standard deviation), rigged and animated.
    #[arg(long, conflicts_with_all = ["params", "y"])]
    shape_space: bool,
    /// A textured model's external images in a GLB: copied beside it, embedded in it, or
    /// referenced by the URI they came with (embedded images always stay embedded).
    #[arg(long, value_enum, default_value = "copy")]
    images: super::models::ImagesArg,
    /// Output model (.glb rigged with every clip of the reference, .obj, .x3d).
    output: PathBuf,
}

/// Runs `populace synthesize`.
pub fn run(args: &SynthArgs) -> Outcome {
    io::format_of(&args.output)?;
    let db = Database::load(&args.db)?;
    let synth = pipeline::synthesizer(&db)?;
    let name = io::model_name(&args.output);
    if args.shape_space {
        let m = synth.shape_space_model(&name)?;
        io::save_with(&m, &args.output, args.images.policy())?;
        return out(&format!(
            "wrote {} (mean body + {} morph targets, one sigma each)\n",
            args.output.display(),
            m.morphs.len()
        ));
    }
    let mut text = String::new();
    let y = if args.params.is_empty() {
        args.y.clone()
    } else {
        let mut params = BTreeMap::new();
        for p in &args.params {
            let r = Range::parse(p)?;
            params.insert(r.name, r.start);
        }
        let maps = Mappings::of(&db)?;
        let method = if args.rbf {
            Method::Rbf
        } else {
            maps.artistic.as_ref().map_or(Method::Linear, |a| a.best())
        };
        let cfg = SolveConfig {
            bound: args.bound,
            ..SolveConfig::default()
        };
        let placed = maps.coords(synth.space(), &params, &args.pins, method, &cfg)?;
        if let Some(s) = &placed.solution {
            for (n, t, got) in &s.targets {
                let _ = writeln!(text, "  {n:<15} target {t:.1}, reached {got:.2}");
            }
            for (n, was, got) in &s.pinned {
                let _ = writeln!(text, "  {n:<15} pinned at {was:.1}, holds {got:.2}");
            }
        }
        if let Some(why) = &placed.why {
            let _ = writeln!(text, "  note: {why}");
        }
        if !placed.clamped_annotations.is_empty() {
            let _ = writeln!(
                text,
                "  note: clamped to the examples' range: {}",
                placed.clamped_annotations.join(", ")
            );
        }
        placed.y
    };
    let m = synth.synthesize(&y, &name)?;
    io::save_with(&m, &args.output, args.images.policy())?;
    let meas = pipeline::measurement_map(&synth, &y);
    let _ = writeln!(
        text,
        "wrote {} ({} vertices, {} bones, {} clips)",
        args.output.display(),
        m.mesh.vertex_count(),
        m.rig.as_ref().map_or(0, |r| r.skeleton.bone_count()),
        m.clips.len()
    );
    for (k, v) in meas {
        let _ = writeln!(text, "  {k:<15} {v:.1}");
    }
    out(&text)
}
