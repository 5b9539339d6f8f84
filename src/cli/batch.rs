//! `populace batch`: many rigged bodies, in parallel, resumable and shardable.

use super::{Outcome, out, progress};
use clap::Args;
use populace::batch::{Member, Range, Shard, Spec};
use populace::io::{self, db::Database};
use populace::mapping::artistic::Method;
use populace::mapping::store::Mappings;
use populace::pipeline;
use populace::render::{self, sheet};
use rayon::prelude::*;
use serde_json::json;
use std::path::{Path, PathBuf};

/// Arguments of `populace batch`.
#[derive(Args, Debug)]
pub struct BatchArgs {
    /// The database.
    #[arg(long)]
    db: PathBuf,
    /// Output folder (created if missing).
    #[arg(long)]
    out: PathBuf,
    /// Random draws: how many bodies (when no --param or --spec is given). 100: enough to see a
    /// database's spread (the contact sheet shows the first 48).
    #[arg(long, default_value_t = 100)]
    count: usize,
    /// Seed of the random draws (fixed: a re-run or another shard draws the same bodies).
    #[arg(long, default_value_t = 7)]
    seed: u64,
    /// Truncation of the random draws, in standard deviations per component. 2.5 keeps draws
    /// where the examples are: 92% (low reference) and 96% (full) of the 24 MakeHuman bodies have
    /// every coordinate within it.
    #[arg(long, default_value_t = 2.5)]
    truncate: f64,
    /// Smallest distance between two random bodies, in standard deviations (0: any, so that the
    /// draws are distributed as the population is).
    #[arg(long, default_value_t = 0.0)]
    min_distance: f64,
    /// A grid axis `name=start..end:step` (repeatable): a measurement in cm or an annotation.
    #[arg(long = "param")]
    params: Vec<String>,
    /// A measurement held at the starting body's value while each member's parameters are
    /// reached (repeatable; added to a spec's own `pins`).
    #[arg(long = "pin")]
    pins: Vec<String>,
    /// A JSON batch spec ({"kind": "random" | "grid" | "list", ...}) instead of the flags.
    #[arg(long, conflicts_with = "params")]
    spec: Option<PathBuf>,
    /// Make only shard I of N (`--shard 3/16`, e.g. `$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT`).
    #[arg(long)]
    shard: Option<String>,
    /// Output format of the bodies.
    #[arg(long, default_value = "glb", value_parser = ["glb", "obj", "x3d"])]
    format: String,
    /// A textured model's external images in a GLB: copied beside it, embedded in it, or
    /// referenced by the URI they came with (embedded images always stay embedded).
    #[arg(long, value_enum, default_value = "copy")]
    images: super::models::ImagesArg,
    /// Map annotations with the RBF network instead of the database's best mapping (the
    /// one with the smallest leave-one-out error `populace map` reports).
    #[arg(long)]
    rbf: bool,
    /// Skip the contact sheet.
    #[arg(long)]
    no_sheet: bool,
    /// Most bodies the batch may make (a guard against a mistaken step or count).
    #[arg(long, default_value_t = populace::batch::MAX_MEMBERS)]
    max_bodies: usize,
}

/// Most bodies drawn on the contact sheet.
const SHEET_MAX: usize = 48;

/// True when `path` holds a complete output (outputs are written atomically, so a file that
/// exists is whole unless something else wrote it; a GLB's declared length is checked too).
pub(super) fn complete(path: &Path) -> bool {
    let Ok(meta) = std::fs::metadata(path) else {
        return false;
    };
    if meta.len() == 0 {
        return false;
    }
    if path.extension().is_some_and(|e| e == "glb") {
        let Ok(b) = std::fs::read(path) else {
            return false;
        };
        return b.len() >= 12
            && &b[..4] == b"glTF"
            && u32::from_le_bytes([b[8], b[9], b[10], b[11]]) as usize == b.len();
    }
    true
}

/// Removes the temporary files (`.NAME.tmpPID_N`, see [`io::write_atomic`]) that a killed run
/// left for the outputs named in `own`. Only this run's own members: shards sharing a folder
/// never touch each other's files.
fn remove_stale_temps(out: &Path, own: &std::collections::HashSet<String>) {
    let Ok(dir) = std::fs::read_dir(out) else {
        return;
    };
    for e in dir.flatten() {
        let name = e.file_name();
        let Some(rest) = name.to_str().and_then(|n| n.strip_prefix('.')) else {
            continue;
        };
        let Some((file, pid)) = rest.rsplit_once(".tmp") else {
            continue;
        };
        if !pid.is_empty()
            && pid.bytes().all(|b| b.is_ascii_digit() || b == b'_')
            && own.contains(file)
        {
            // A file that cannot be removed is only clutter; the outputs are unaffected.
            let _ = std::fs::remove_file(e.path());
        }
    }
}

/// Refuses a parameter the database has no mapping for, before anything is made (as
/// `synthesize --param` does), naming the spec file when there is one.
fn known_names(all: &[Member], maps: &Mappings, spec: Option<&Path>) -> Outcome {
    let known = maps.parameter_names();
    if let Some(name) = all
        .iter()
        .flat_map(|m| m.params.keys())
        .find(|n| !known.contains(n))
    {
        let context = spec.map_or_else(
            || format!("--param {name}"),
            |p| format!("{}: parameter {name:?}", p.display()),
        );
        anyhow::bail!(populace::Error::invalid(
            context,
            "is neither a measurement nor an annotation of this database",
            format!("use one of: {}", known.join(", ")),
        ));
    }
    Ok(())
}

/// Runs `populace batch`.
pub fn run(args: &BatchArgs) -> Outcome {
    let mut spec = match (&args.spec, args.params.is_empty()) {
        (Some(p), _) => {
            Spec::from_json(&std::fs::read_to_string(p).map_err(|e| populace::Error::io(p, e))?)
                .map_err(|e| e.in_file(p))?
        }
        (None, false) => Spec::Grid {
            ranges: args
                .params
                .iter()
                .map(|s| Range::parse(s))
                .collect::<Result<_, _>>()?,
            pins: Vec::new(),
        },
        (None, true) => Spec::Random {
            count: args.count,
            seed: args.seed,
            truncate: args.truncate,
            min_distance: args.min_distance,
        },
    };
    match &mut spec {
        Spec::Grid { pins, .. } | Spec::List { pins, .. } => pins.extend(args.pins.iter().cloned()),
        Spec::Random { .. } if !args.pins.is_empty() => {
            anyhow::bail!(populace::Error::invalid(
                "--pin",
                "random draws have no parameters to reach, so nothing to hold",
                "pin with --param grids or a grid or list spec",
            ));
        }
        Spec::Random { .. } => {}
    }
    let shard = args.shard.as_deref().map(Shard::parse).transpose()?;
    if args.spec.is_none() && args.params.is_empty() && args.count == 0 {
        anyhow::bail!(populace::Error::invalid(
            "--count 0",
            "the batch is empty",
            "give --count 1 or more",
        ));
    }
    // Checked before the database is read: an unusable spec fails at once.
    let all = spec
        .members(args.max_bodies)
        .map_err(|e| match &args.spec {
            Some(p) => e.in_file(p),
            None => e,
        })?;
    let db = Database::load(&args.db)?;
    let synth = pipeline::synthesizer(&db)?;
    let maps = Mappings::of(&db)?;
    known_names(&all, &maps, args.spec.as_deref())?;
    std::fs::create_dir_all(&args.out).map_err(|e| populace::Error::io(&args.out, e))?;
    let members: Vec<Member> = all
        .into_iter()
        .filter(|m| shard.is_none_or(|s| s.owns(m.index)))
        .collect();
    let suffix = shard.map_or(String::new(), |s| format!("-{}-of-{}", s.index, s.count));
    let mut own: std::collections::HashSet<String> = members
        .iter()
        .flat_map(|m| {
            [
                format!("{}.{}", m.name, args.format),
                format!("{}.landmarks.json", m.name),
            ]
        })
        .collect();
    own.insert(format!("manifest{suffix}.json"));
    remove_stale_temps(&args.out, &own);
    let method = if args.rbf {
        Method::Rbf
    } else {
        maps.artistic.as_ref().map_or(Method::Linear, |a| a.best())
    };
    let placed = pipeline::place_members(&synth, &maps, &spec, &members, method)?;
    let (bar, _) = progress(members.len() as u64, "batch");
    let done = std::sync::atomic::AtomicUsize::new(0);
    let results: Vec<serde_json::Value> = members
        .par_iter()
        .zip(placed.par_iter())
        .map(|(m, p)| {
            let file = format!("{}.{}", m.name, args.format);
            let path = args.out.join(&file);
            let entry = match p {
                Err(e) => json!({ "name": m.name, "params": m.params, "status": "failed", "error": e.to_string() }),
                Ok(p) => {
                    let status = if complete(&path) {
                        Ok("kept")
                    } else {
                        synth.synthesize(&p.y, &m.name).and_then(|body| io::save_with(&body, &path, args.images.policy())).map(|_| "made")
                    };
                    match status {
                        Ok(s) => json!({
                            "name": m.name, "file": file, "params": m.params, "y": p.y, "status": s,
                            "measurements": pipeline::measurement_map(&synth, &p.y),
                            "reached": p.solution.as_ref().map(|s| s.converged),
                            "why": p.why,
                        }),
                        Err(e) => json!({ "name": m.name, "params": m.params, "status": "failed", "error": e.to_string() }),
                    }
                }
            };
            let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            bar.set_position(n as u64);
            entry
        })
        .collect();
    bar.finish_and_clear();
    let count = |s: &str| results.iter().filter(|r| r["status"] == s).count();
    let manifest = json!({
        "database": args.db.display().to_string(),
        "spec": spec,
        "shard": shard.map(|s| json!({ "index": s.index, "count": s.count })),
        "format": args.format,
        "members": results,
    });
    let manifest_path = args.out.join(format!("manifest{suffix}.json"));
    io::write_atomic(
        &manifest_path,
        serde_json::to_string_pretty(&manifest)?.as_bytes(),
    )?;
    let mut text = format!(
        "{} bodies in {}: {} made, {} already complete, {} failed; manifest {}\n",
        members.len(),
        args.out.display(),
        count("made"),
        count("kept"),
        count("failed"),
        manifest_path.display()
    );
    if !args.no_sheet && !members.is_empty() {
        let sheet_path = args.out.join(format!("sheet{suffix}.png"));
        let bodies: Vec<populace::Model> = members
            .iter()
            .zip(&placed)
            .filter_map(|(m, p)| p.as_ref().ok().map(|p| (m, p)))
            .take(SHEET_MAX)
            .filter_map(|(m, p)| synth.synthesize(&p.y, &m.name).ok())
            .collect();
        let items: Vec<sheet::SheetItem> = bodies.iter().map(sheet::SheetItem::model).collect();
        if !items.is_empty() {
            render::save_png(
                &sheet::contact_sheet(&items, &sheet::SheetOptions::default())?,
                &sheet_path,
            )?;
            text.push_str(&format!(
                "contact sheet {} ({} bodies)\n",
                sheet_path.display(),
                items.len()
            ));
        }
    }
    out(&text)?;
    let failed = count("failed");
    if failed > 0 {
        return Err(populace::Error::invalid(
            "batch",
            format!("{failed} bodies failed (see the manifest)"),
            "check the failed members' parameters",
        )
        .into());
    }
    Ok(())
}
