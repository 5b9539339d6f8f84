//! `populace landmarks EXAMPLE [--reference REF [--transfer]] [--learn-from MODEL...]
//! [--by-shape] --out SIDECAR`: automatic landmarks and contours.

use super::{Outcome, out};
use clap::Args;
use populace::io;
use populace::job::Job;
use populace::landmarks::auto::{self, AutoConfig, Detection};
use populace::model::Model;
use serde_json::json;
use std::fmt::Write as _;
use std::path::PathBuf;

/// Arguments of `populace landmarks`.
#[derive(Args, Debug)]
pub struct LandmarksArgs {
    /// The example (OBJ or GLB): a humanoid in a rough A- or T-pose, +Y up, any turn about +Y,
    /// any scale and topology. A sidecar beside it is ignored except for its annotations.
    example: PathBuf,
    /// A model with landmarks whose convention to follow (default: the built-in MakeHuman
    /// convention).
    #[arg(long)]
    reference: Option<PathBuf>,
    /// Annotated models (each with its landmarks sidecar: bodies placed or corrected by hand)
    /// whose conventions are learned and merged with the reference's: a few such bodies place
    /// contours nearer to how they were annotated than one reference does (BENCHMARKS.md,
    /// `## Automatic landmarks`).
    #[arg(long, num_args = 1.., value_name = "MODEL")]
    learn_from: Vec<PathBuf>,
    /// Carry the reference's own landmarks and contours over by a rough skeleton fit to the
    /// detected ones (needs a rigged reference).
    #[arg(long, requires = "reference")]
    transfer: bool,
    /// Place the landmarks from the example's shape even when it has the topology of the
    /// reference or of an annotated model (by default such an example gets that model's
    /// landmarks and contours by vertex index, exactly: the reference's first).
    #[arg(long)]
    by_shape: bool,
    /// Where to write the landmarks sidecar (for example EXAMPLE.landmarks.json).
    #[arg(long)]
    out: PathBuf,
    /// Points per contour ring (12 to 40) where contours are cut from the shape. 24: a ring of
    /// 24 points around a round limb is 0.3% shorter than the limb (2 mm on a 60 cm thigh),
    /// and the fit's coplanarity term stays cheap.
    #[arg(long, default_value_t = 24)]
    contour_points: usize,
    /// Print the result as JSON instead of text.
    #[arg(long)]
    json: bool,
}

/// Runs `populace landmarks`.
pub fn run(args: &LandmarksArgs) -> Outcome {
    let example = io::load(&args.example)?;
    let reference = match &args.reference {
        Some(r) => {
            let reference = io::load(r)?;
            reference.require_landmarks().map_err(|e| e.in_file(r))?;
            if args.transfer {
                reference.require_rig().map_err(|e| e.in_file(r))?;
            }
            Some(reference)
        }
        None => None,
    };
    let annotated = args
        .learn_from
        .iter()
        .map(|p| {
            let m = io::load(p)?;
            m.require_landmarks().map_err(|e| e.in_file(p))?;
            Ok(m)
        })
        .collect::<populace::error::Result<Vec<_>>>()?;
    let learn: Vec<&Model> = reference.iter().chain(&annotated).collect();
    let same = learn
        .iter()
        .filter(|_| !args.by_shape)
        .find_map(|m| Some((m.name.clone(), auto::by_index(m, &example.mesh)?)));
    let carried_from = same.as_ref().map(|(name, _)| name.clone());
    let mut d = match same {
        Some((_, d)) => d,
        None => {
            let mut cfg = AutoConfig::from_models(&learn)?;
            cfg.contour_points = args.contour_points;
            match (&reference, args.transfer) {
                (Some(r), true) => auto::transfer(r, &example.mesh, &cfg, &Job::silent()),
                _ => auto::detect(&example.mesh, &cfg),
            }
            .map_err(|e| e.in_file(&args.example))?
        }
    };
    if let Some(old) = &example.landmarks {
        d.landmarks.annotations = old.annotations.clone();
    }
    // A textured model's sidecar names the file's vertices (the first copy of a split one).
    io::sidecar::write(&args.out, &io::file_landmarks(&example, &d.landmarks))?;
    if args.json {
        out(&(serde_json::to_string_pretty(&report_json(args, &d))? + "\n"))
    } else {
        out(&report_text(args, &d, carried_from.as_deref()))
    }
}

fn report_json(args: &LandmarksArgs, d: &Detection) -> serde_json::Value {
    json!({
        "example": args.example.display().to_string(),
        "out": args.out.display().to_string(),
        "method": d.method,
        "yaw_deg": d.yaw_degrees(),
        "height_m": d.height,
        "landmarks": d.landmarks.landmarks.len(),
        "contours": d.landmarks.contours.len(),
        "confidence": d.confidence,
        "contour_confidence": d.contour_confidence,
        "low_confidence": d.low,
    })
}

fn report_text(args: &LandmarksArgs, d: &Detection, carried_from: Option<&str>) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{}: {} landmarks, {} contours ({}), turned {:.1} deg, height {:.3} m",
        args.example.display(),
        d.landmarks.landmarks.len(),
        d.landmarks.contours.len(),
        d.method,
        d.yaw_degrees(),
        d.height
    );
    if let Some(m) = carried_from {
        let _ = writeln!(
            s,
            "  it has the topology of {m}: its landmarks and contours were carried by vertex index (--by-shape places them from the shape instead)"
        );
    }
    for (name, c) in &d.confidence {
        let flag = if d.low.contains(name) { "  LOW" } else { "" };
        let _ = writeln!(s, "  {name:<12} {c:.2}{flag}");
    }
    if d.low.is_empty() {
        let _ = writeln!(s, "  no landmark or contour below the confidence threshold");
    } else {
        let _ = writeln!(
            s,
            "  low confidence (check these by hand): {}",
            d.low.join(", ")
        );
    }
    let _ = writeln!(s, "wrote {}", args.out.display());
    s
}
