//! `populace normalize`: fit the reference to every example, in parallel.

use super::{Outcome, out};
use anyhow::Context;
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use populace::fit::{self, FitConfig, pose_solve::LegStretch};
use populace::io;
use populace::job::Job;
use populace::landmarks::auto::Fallback;
use rayon::prelude::*;
use serde_json::json;
use std::path::{Path, PathBuf};

/// Arguments of `populace normalize`.
#[derive(Args, Debug)]
pub struct NormalizeArgs {
    /// The rigged reference (GLB with skin and landmarks sidecar).
    #[arg(long)]
    reference: PathBuf,
    /// Output folder (created if missing).
    #[arg(long)]
    out: PathBuf,
    /// Example models (OBJ or GLB, with NAME.landmarks.json beside it; without one, the
    /// landmarks are detected automatically and the report says so).
    #[arg(required = true)]
    examples: Vec<PathBuf>,
    /// Also write each normalized model as OBJ.
    #[arg(long)]
    obj: bool,
    /// How the pose is refitted to the fitted surface before unposing: every bone at once by
    /// Gauss-Newton, the midline (pelvis, spine, neck, head) held near the landmarks' pose
    /// (`joint`; one body's six poses 1.3 mm apart on the MakeHuman pose series), or bone by
    /// bone with Powell's method, as the thesis fits the skeleton (`powell`; 2.7 mm).
    #[arg(long, value_enum, default_value = "joint")]
    pose_refit: PoseRefit,
    /// The legs' lengths in that refit: each leg stretched to the fitted surface by one factor
    /// (`stretch`, the default with `--pose-refit joint`), each thigh and calf by its own
    /// (`stretch-each`), or kept as the skeleton fit from the landmarks made them (`kept`, and
    /// always with `--pose-refit powell`). Kept, a leg shorter than the reference's bends
    /// further to meet it, and a body of short legs normalizes differently from each knee bend
    /// (the wide set's made pose series, landmarks in the reference's convention: 3.4 mm apart,
    /// stretched 2.5). Wants the examples' knee landmarks in the reference's convention.
    #[arg(long, value_parser = legs_of)]
    legs: Option<LegStretch>,
    /// Also write NAME.fitted.obj: the fitted reference in the example's own frame and pose,
    /// to overlay on the example (in Blender, or `populace render`) and check the fit.
    #[arg(long)]
    fitted: bool,
    /// A textured model's external images in a GLB: copied beside it, embedded in it, or
    /// referenced by the URI they came with (embedded images always stay embedded).
    #[arg(long, value_enum, default_value = "copy")]
    images: super::models::ImagesArg,
    /// Print the reports as JSON instead of text.
    #[arg(long)]
    json: bool,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Normalize only shard I of N of the examples, in the order given (`--shard 3/16`; SLURM:
    /// `--shard $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT`); its report is
    /// `report-I-of-N.json`. Shards may share the output folder.
    #[arg(long)]
    shard: Option<String>,
    /// Normalize again even the examples whose output is complete (by default a re-run keeps
    /// them, so a killed job just runs again).
    #[arg(long)]
    redo: bool,
}

/// Runs `populace normalize`. Exit code 2 when any example failed (the others are written).
pub fn run(args: &NormalizeArgs) -> Outcome {
    if let Some(l) = args
        .legs
        .filter(|l| *l != LegStretch::Kept && args.pose_refit == PoseRefit::Powell)
    {
        let legs = l.name();
        return Err(populace::Error::invalid(
            format!("--legs {legs}"),
            "the legs are stretched by the joint pose refit, not by Powell's",
            format!("drop --pose-refit powell, or --legs {legs}"),
        )
        .into());
    }
    if let Some(t) = args.threads {
        rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build_global()
            .ok();
    }
    let shard = args
        .shard
        .as_deref()
        .map(populace::batch::Shard::parse)
        .transpose()?;
    let examples: Vec<&PathBuf> = args
        .examples
        .iter()
        .enumerate()
        .filter(|(i, _)| shard.is_none_or(|s| s.owns(*i)))
        .map(|(_, p)| p)
        .collect();
    let reference = io::load(&args.reference)?;
    reference
        .require_rig()
        .map_err(|e| e.in_file(&args.reference))?;
    reference
        .require_landmarks()
        .map_err(|e| e.in_file(&args.reference))?;
    std::fs::create_dir_all(&args.out).map_err(|e| populace::Error::io(&args.out, e))?;
    let bar = ProgressBar::new(examples.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("{prefix} [{bar:30}] {pos}/{len} {msg} (eta {eta})")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar.set_prefix("normalize");
    let mut cfg = FitConfig::default();
    cfg.refine.joint = args.pose_refit == PoseRefit::Joint;
    // Powell's refit never reads the legs' setting (FitSettings records `kept` for it).
    if let Some(l) = args.legs {
        cfg.refine.solve.stretch_legs = l;
    }
    let fallback = Fallback::new(&reference);
    let settings = fit::report::FitSettings::of(&cfg);
    let already = std::sync::atomic::AtomicUsize::new(0);
    // Complete outputs made with other settings are made again, so one folder never mixes
    // bodies normalized two ways (a resumed farm job with a changed command line).
    let resettled = std::sync::atomic::AtomicUsize::new(0);
    let results: Vec<(PathBuf, anyhow::Result<fit::report::FitReport>)> = examples
        .par_iter()
        .map(|path| {
            let r = match kept(path, args) {
                Some(k) if k.settings == settings => {
                    already.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    Ok(k)
                }
                Some(_) => {
                    resettled.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    one(&fallback, &reference, path, args, &cfg)
                }
                None => one(&fallback, &reference, path, args, &cfg),
            };
            bar.inc(1);
            bar.set_message(io::model_name(path));
            ((*path).clone(), r)
        })
        .collect();
    bar.finish_and_clear();
    let mut reports = Vec::new();
    let mut failures = Vec::new();
    for (path, r) in results {
        match r {
            Ok(rep) => reports.push(rep),
            Err(e) => failures
                .push(json!({ "example": path.display().to_string(), "error": format!("{e:#}") })),
        }
    }
    let report = json!({
        "reference": args.reference.display().to_string(),
        "shard": shard.map(|s| json!({ "index": s.index, "count": s.count })),
        "examples": reports,
        "failures": failures,
    });
    let report_path = args.out.join(match shard {
        Some(s) => format!("report-{}-of-{}.json", s.index, s.count),
        None => "report.json".to_string(),
    });
    io::write_atomic(
        &report_path,
        serde_json::to_string_pretty(&report)?.as_bytes(),
    )?;
    let mut text = String::new();
    if args.json {
        text = serde_json::to_string_pretty(&report)? + "\n";
    } else {
        for r in &reports {
            text.push_str(&format!("{r}\n"));
        }
        for f in &failures {
            text.push_str(&format!(
                "FAILED {}: {}\n",
                f["example"].as_str().unwrap_or("?"),
                f["error"].as_str().unwrap_or("?")
            ));
        }
        let already = already.into_inner();
        let mut kept_note = if already > 0 {
            format!(", {already} already complete (--redo fits them again)")
        } else {
            String::new()
        };
        let resettled = resettled.into_inner();
        if resettled > 0 {
            kept_note.push_str(&format!(
                ", {resettled} complete but made with other settings, normalized again ({settings})"
            ));
        }
        text.push_str(&format!(
            "normalized {} of {} examples into {}{kept_note} (report: {})\n",
            reports.len(),
            examples.len(),
            args.out.display(),
            report_path.display()
        ));
        let check: Vec<&str> = reports
            .iter()
            .filter(|r| !r.concerns().is_empty())
            .map(|r| r.name.as_str())
            .collect();
        if !check.is_empty() {
            text.push_str(&format!(
                "check before analyze: {} (their `check` lines say why)\n",
                check.join(", ")
            ));
        }
    }
    out(&text)?;
    if !failures.is_empty() {
        return Err(populace::Error::invalid(
            "normalize",
            format!(
                "{} of {} examples failed (see above and report.json)",
                failures.len(),
                examples.len()
            ),
            "fix or remove the failed examples; the others were written",
        )
        .into());
    }
    Ok(())
}

/// The report of an example a previous run normalized completely (its GLB whole, its report
/// written after it), unless `--redo`.
fn kept(path: &Path, args: &NormalizeArgs) -> Option<fit::report::FitReport> {
    if args.redo {
        return None;
    }
    let name = io::model_name(path);
    let glb = args.out.join(format!("{name}.glb"));
    let rep = args.out.join(format!("{name}.report.json"));
    let extra_ok = (!args.obj || args.out.join(format!("{name}.obj")).is_file())
        && (!args.fitted || args.out.join(format!("{name}.fitted.obj")).is_file());
    if !super::batch::complete(&glb) || !extra_ok {
        return None;
    }
    serde_json::from_slice(&std::fs::read(rep).ok()?).ok()
}

fn one(
    fallback: &Fallback,
    reference: &populace::Model,
    path: &Path,
    args: &NormalizeArgs,
    cfg: &FitConfig,
) -> anyhow::Result<fit::report::FitReport> {
    let example = io::load(path)?;
    let n = fallback
        .normalize(&example, cfg, &Job::silent())
        .with_context(|| format!("normalizing {}", path.display()))?;
    let model = n.model(reference)?;
    let images = args.images.policy();
    io::save_with(&model, args.out.join(format!("{}.glb", n.name)), images)?;
    if args.obj {
        let mut m = model.clone();
        m.landmarks = None;
        io::save_with(&m, args.out.join(format!("{}.obj", n.name)), images)?;
    }
    if args.fitted {
        let m = populace::Model::new(
            format!("{}.fitted", n.name),
            reference.mesh.with_positions(n.fitted.clone())?,
        );
        io::save(&m, args.out.join(format!("{}.fitted.obj", n.name)))?;
    }
    // Written last: its presence says every output of this example is complete.
    io::write_atomic(
        &args.out.join(format!("{}.report.json", n.name)),
        serde_json::to_string_pretty(&n.report)?.as_bytes(),
    )?;
    Ok(n.report)
}

/// `normalize --legs NAME`, by [`LegStretch::NAMES`] (shared with the script's option).
fn legs_of(name: &str) -> Result<LegStretch, String> {
    LegStretch::from_name(name).ok_or_else(|| {
        let names: Vec<&str> = LegStretch::NAMES.iter().map(|(n, _)| *n).collect();
        format!("{name:?} is not one of {}", names.join(", "))
    })
}

/// `normalize --pose-refit`.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum PoseRefit {
    /// Every bone at once (Gauss-Newton), the midline held near the landmarks' pose.
    Joint,
    /// Bone by bone (Powell's method).
    Powell,
}
