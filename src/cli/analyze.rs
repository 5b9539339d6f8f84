//! `populace analyze`: PCA over normalized models into a database file.

use super::{Outcome, out, progress};
use clap::Args;
use populace::error::{Error, Location};
use populace::io::{self, db::Database};
use populace::pca::{DataMatrix, PcaConfig, PcaModel, Quality, Rule, expand};
use serde_json::json;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Arguments of `populace analyze`.
#[derive(Args, Debug)]
pub struct AnalyzeArgs {
    /// Normalized models in the reference's topology (OBJ or GLB), at least 2.
    #[arg(required = true)]
    models: Vec<PathBuf>,
    /// The database to write (a .safetensors file numpy can read).
    #[arg(long)]
    out: PathBuf,
    /// The rigged reference (GLB) the models were normalized to: its skeleton, skin, clips and
    /// landmarks go into the database.
    #[arg(long)]
    reference: PathBuf,
    /// The thesis's m-method instead: keep the fewest components holding this fraction of the
    /// variance (0.99 in the thesis; on real bodies it keeps one, overall size).
    #[arg(long, conflicts_with = "min_std_mm")]
    energy: Option<f64>,
    /// Apply the energy rule to the standardized data (every coordinate scaled to unit
    /// variance), so that overall size does not decide alone (--energy, else 0.99).
    #[arg(long, conflicts_with = "min_std_mm")]
    standardized: bool,
    /// Keep every component whose per-vertex RMS standard deviation is at least this many
    /// millimetres: the default, at 1 mm (a component that moves the body by less is one nobody
    /// sees; it keeps 7 on the 24 MakeHuman bodies normalized onto `reference-low.glb`, 10 onto
    /// `reference.glb`).
    #[arg(long)]
    min_std_mm: Option<f64>,
    /// Keep at most this many components.
    #[arg(long)]
    max_components: Option<usize>,
    /// Also measure compactness, generalization and specificity for k = 1..K, print them and
    /// write them beside the database as NAME.quality.json and NAME.quality.csv.
    #[arg(long)]
    report: bool,
    /// K of the report curves (default: every component, at most 50).
    #[arg(long)]
    report_max_k: Option<usize>,
    /// Sampled models per k for the specificity.
    #[arg(long, default_value_t = 1000)]
    draws: usize,
    /// Seed of the specificity's sampling.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Print the summary as JSON.
    #[arg(long)]
    json: bool,
}

/// Loads the models, checking each against the reference's vertex count and the first
/// model's triangles.
fn load_models(
    paths: &[PathBuf],
    reference: &populace::Model,
    ref_path: &Path,
) -> anyhow::Result<(
    Vec<String>,
    DataMatrix,
    serde_json::Map<String, serde_json::Value>,
)> {
    if paths.len() < 2 {
        return Err(Error::invalid(
            "populace analyze",
            format!("{} model given; a PCA needs at least 2", paths.len()),
            "list two or more normalized models",
        )
        .into());
    }
    let v = reference.mesh.vertex_count();
    let (bar, _) = progress(paths.len() as u64, "loading models");
    let mut names = Vec::with_capacity(paths.len());
    let mut flat = Vec::with_capacity(paths.len() * 3 * v);
    let mut first: Option<(PathBuf, Vec<[u32; 3]>)> = None;
    let mut annotations = serde_json::Map::new();
    for (i, p) in paths.iter().enumerate() {
        bar.set_position(i as u64);
        let m = io::load(p)?;
        if m.mesh.vertex_count() != v {
            return Err(Error::format(
                p,
                Location::File,
                format!(
                    "has {} vertices but the reference {} has {v}",
                    m.mesh.vertex_count(),
                    ref_path.display()
                ),
                "analyze models normalized to this reference (same vertex count and order)",
            )
            .into());
        }
        match &first {
            None if m.mesh.triangles != reference.mesh.triangles => {
                return Err(Error::format(
                    p,
                    Location::File,
                    format!(
                        "its {} triangles differ from those of the reference {} ({} triangles)",
                        m.mesh.triangles.len(),
                        ref_path.display(),
                        reference.mesh.triangles.len()
                    ),
                    "analyze models normalized to this reference (its topology, unchanged)",
                )
                .into());
            }
            None => first = Some((p.clone(), m.mesh.triangles.clone())),
            Some((fp, tris)) if *tris != m.mesh.triangles => {
                return Err(Error::format(
                    p,
                    Location::File,
                    format!(
                        "its {} triangles differ from those of the first model {} ({} triangles): another topology",
                        m.mesh.triangles.len(),
                        fp.display(),
                        tris.len()
                    ),
                    "analyze models that all share the reference's topology",
                )
                .into());
            }
            Some(_) => {}
        }
        flat.extend(m.mesh.positions.iter().flat_map(|q| [q.x, q.y, q.z]));
        names.push(io::model_name(p));
        if let Some(lm) = m.landmarks.as_ref().filter(|l| !l.annotations.is_empty()) {
            annotations.insert(io::model_name(p), serde_json::json!(lm.annotations));
        }
    }
    bar.finish_and_clear();
    let data = DataMatrix::from_column_major(3 * v, paths.len(), flat)?;
    Ok((names, data, annotations))
}

fn rule_of(args: &AnalyzeArgs) -> Rule {
    match (args.min_std_mm, args.energy) {
        (Some(mm), _) => Rule::MinStd { mm },
        (None, e) if args.standardized => Rule::Standardized {
            threshold: e.unwrap_or(0.99),
        },
        (None, Some(threshold)) => Rule::Energy { threshold },
        (None, None) => populace::pca::PcaConfig::default().rule,
    }
}

/// `populace analyze`.
pub fn run(args: &AnalyzeArgs) -> Outcome {
    let rule = rule_of(args);
    rule.check()?;
    let reference = io::load(&args.reference)?;
    reference
        .require_rig()
        .map_err(|e| e.in_file(&args.reference))?;
    let (names, data, annotations) = load_models(&args.models, &reference, &args.reference)?;
    let (bar, job) = progress(4, "PCA");
    let cfg = populace::pipeline::AnalyzeConfig {
        pca: PcaConfig {
            rule,
            max_components: args.max_components,
            alternatives: true,
        },
        curves: args.report.then(|| args.report_max_k.unwrap_or(50)),
        draws: args.draws,
        seed: args.seed,
    };
    let db = populace::pipeline::analyze_matrix(names, &data, annotations, reference, &cfg, &job)?;
    bar.finish_and_clear();
    db.save(&args.out)?;
    let mut text = summary(&db, args);
    let (leaks, landmarked) = pose_leaks_of(&db, &args.models);
    for l in leaks.iter().take(MAX_LEAKS_SHOWN) {
        // A bone no landmark holds was posed from the surface alone: on bodies whose fingers
        // are not posed, the refit's finger angles follow the body's size (docs/analyze.md).
        let advice = if landmarked.contains(&l.bone) {
            "check that bone's landmarks, or add examples posed otherwise"
        } else {
            "no landmark holds that bone, so the fit posed it from the surface alone; if the examples do not pose it, the fit's angle follows the body's shape (docs/analyze.md)"
        };
        let _ = writeln!(
            text,
            "  warning      component {} follows {}'s fitted pose (r = {:+.2}): pose is leaking into shape; {advice}",
            l.component + 1,
            l.bone,
            l.r
        );
    }
    if leaks.len() > MAX_LEAKS_SHOWN {
        let _ = writeln!(
            text,
            "  warning      {} more component-bone pairs correlate (see --json)",
            leaks.len() - MAX_LEAKS_SHOWN
        );
    }
    if args.report {
        let q = db.quality().expect("quality was measured");
        let (jp, cp) = report_paths(&args.out);
        io::write_atomic(
            &jp,
            serde_json::to_string_pretty(&report_json(&db, q))?.as_bytes(),
        )?;
        io::write_atomic(&cp, csv(q).as_bytes())?;
        let (ep, qp) = plot_paths(&args.out);
        write_plots(&db, q, &ep, &qp)?;
        text.push_str(&curve_table(q));
        let _ = writeln!(
            text,
            "wrote {}, {}, {} and {}",
            jp.display(),
            cp.display(),
            ep.display(),
            qp.display()
        );
    }
    if args.json {
        let mut j = summary_json(&db, args);
        j["pose_leaks"] = serde_json::to_value(&leaks)?;
        out(&(serde_json::to_string_pretty(&j)? + "\n"))
    } else {
        out(&text)
    }
}

/// Most pose-leak warnings printed (all are in `--json`).
const MAX_LEAKS_SHOWN: usize = 5;

/// The fitted pose angles of each analyzed example, from the reports `populace normalize`
/// wrote beside the models (`NAME.report.json` and `report*.json`), and the components that
/// follow them ([`populace::pca::leak::pose_leaks`]), with the bones a landmark holds on some
/// example.
fn pose_leaks_of(
    db: &Database,
    models: &[PathBuf],
) -> (
    Vec<populace::pca::leak::PoseLeak>,
    std::collections::BTreeSet<String>,
) {
    use populace::fit::report::FitReport;
    use std::collections::BTreeMap;
    /// A run's report: its examples' reports (`NAME.report.json` is one of them alone).
    #[derive(serde::Deserialize)]
    struct Run {
        examples: Vec<FitReport>,
    }
    let mut by_name: BTreeMap<String, BTreeMap<String, f64>> = BTreeMap::new();
    let mut landmarked = std::collections::BTreeSet::new();
    let mut dirs: Vec<PathBuf> = models
        .iter()
        .map(|m| match m.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        })
        .collect();
    dirs.sort();
    dirs.dedup();
    for entry in dirs
        .iter()
        .filter_map(|d| std::fs::read_dir(d).ok())
        .flatten()
    {
        let Ok(e) = entry else { continue };
        let name = e.file_name().to_string_lossy().into_owned();
        if !name.ends_with(".json") || !name.contains("report") {
            continue;
        }
        let Ok(bytes) = std::fs::read(e.path()) else {
            continue;
        };
        let reports = match serde_json::from_slice::<Run>(&bytes) {
            Ok(run) => run.examples,
            Err(_) => serde_json::from_slice::<FitReport>(&bytes)
                .into_iter()
                .collect(),
        };
        for r in reports.into_iter().filter(|r| !r.pose.is_empty()) {
            landmarked.extend(
                r.pose
                    .iter()
                    .filter(|b| b.landmark_mm.is_some())
                    .map(|b| b.bone.clone()),
            );
            by_name.insert(r.name.clone(), r.pose_angles());
        }
    }
    let angles: Vec<Option<BTreeMap<String, f64>>> =
        db.names().iter().map(|n| by_name.get(n).cloned()).collect();
    (
        populace::pca::leak::pose_leaks(db.pca(), &angles),
        landmarked,
    )
}

/// `DB.energy.png` and `DB.quality.png` beside the database.
fn plot_paths(db: &Path) -> (PathBuf, PathBuf) {
    let stem = io::model_name(db);
    (
        db.with_file_name(format!("{stem}.energy.png")),
        db.with_file_name(format!("{stem}.quality.png")),
    )
}

/// The eigenvalue bars with the cumulative energy and the threshold, and the compactness,
/// generalization and specificity curves.
fn write_plots(db: &Database, q: &Quality, energy: &Path, curves: &Path) -> anyhow::Result<()> {
    use populace::render::{self, plot};
    let spec = plot::PlotSpec::new(
        "Eigenvalues and cumulative energy",
        "component",
        "share of variance",
    );
    render::save_png(&plot::plot_selection(db.pca(), &spec)?, energy)?;
    let xs: Vec<f64> = q.k.iter().map(|&k| k as f64).collect();
    let spec = plot::PlotSpec::new("Model quality", "components k", "mm");
    let img = plot::plot_curves(
        &spec,
        &xs,
        &[
            ("generalization G(k)", q.generalization_mm.clone()),
            ("specificity S(k)", q.specificity_mm.clone()),
        ],
    )?;
    render::save_png(&img, curves)?;
    Ok(())
}

/// `DB.quality.json` and `DB.quality.csv` beside the database.
fn report_paths(db: &Path) -> (PathBuf, PathBuf) {
    let stem = io::model_name(db);
    (
        db.with_file_name(format!("{stem}.quality.json")),
        db.with_file_name(format!("{stem}.quality.csv")),
    )
}

fn at_k(q: &Quality, k: usize) -> Option<(f64, f64, f64, f64)> {
    let i = q.index_of(k)?;
    Some((
        q.generalization_mm[i],
        q.generalization_sd_mm[i],
        q.specificity_mm[i],
        q.specificity_sd_mm[i],
    ))
}

fn summary(db: &Database, args: &AnalyzeArgs) -> String {
    let p: &PcaModel = db.pca();
    let sel = p.selection();
    let mut s = String::new();
    let _ = writeln!(
        s,
        "analyzed {} models ({} vertices, M = {}) -> {}",
        p.example_count(),
        p.vertex_count(),
        p.dimension(),
        args.out.display()
    );
    let _ = writeln!(
        s,
        "  components   {} of {} kept ({}{}), {:.4}% of the variance",
        p.kept(),
        p.eigenvalues().len(),
        sel.rule,
        sel.cap.map_or(String::new(), |c| format!(", cap {c}")),
        100.0 * sel.energy
    );
    let alts: Vec<String> = sel
        .alternatives
        .iter()
        .map(|c| format!("{}: {}", c.rule, c.kept))
        .collect();
    for chunk in alts.chunks(4) {
        let _ = writeln!(s, "  would keep   {}", chunk.join(", "));
    }
    if let Some((g, gs, sp, ss)) = db.quality().and_then(|q| at_k(q, p.kept())) {
        let _ = writeln!(
            s,
            "  quality k={}  generalization G = {g:.2} mm (sd {gs:.2}), specificity S = {sp:.2} mm (sd {ss:.2})",
            p.kept()
        );
    }
    if let Some(t) = db.growth_threshold_mm() {
        let _ = writeln!(
            s,
            "  growth       a new body whose mean reconstruction error exceeds {t:.2} mm should be added"
        );
    }
    s
}

fn curve_table(q: &Quality) -> String {
    let mut s = String::from("   k  compactness   G (mm)   sd     S (mm)   sd\n");
    for i in 0..q.k.len() {
        let _ = writeln!(
            s,
            "{:>4}  {:>10.6}  {:>8.3} {:>6.3}  {:>8.3} {:>6.3}",
            q.k[i],
            q.compactness[i],
            q.generalization_mm[i],
            q.generalization_sd_mm[i],
            q.specificity_mm[i],
            q.specificity_sd_mm[i]
        );
    }
    s
}

fn csv(q: &Quality) -> String {
    let mut s = String::from(
        "k,compactness,variance_mm2,generalization_mm,generalization_sd_mm,specificity_mm,specificity_sd_mm\n",
    );
    for i in 0..q.k.len() {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{}",
            q.k[i],
            q.compactness[i],
            q.variance_mm2[i],
            q.generalization_mm[i],
            q.generalization_sd_mm[i],
            q.specificity_mm[i],
            q.specificity_sd_mm[i]
        );
    }
    s
}

fn report_json(db: &Database, q: &Quality) -> serde_json::Value {
    json!({
        "examples": db.names(),
        "eigenvalues_m2": db.pca().eigenvalues(),
        "energy": db.pca().energy(),
        "selection": db.pca().selection(),
        "quality": q,
    })
}

fn summary_json(db: &Database, args: &AnalyzeArgs) -> serde_json::Value {
    let p = db.pca();
    let k = p.kept();
    let q = db.quality();
    json!({
        "database": args.out,
        "examples": p.example_count(),
        "vertices": p.vertex_count(),
        "components": k,
        "nonzero_eigenvalues": p.eigenvalues().len(),
        "energy": p.selection().energy,
        "selection": p.selection(),
        "generalization_mm": q.and_then(|q| at_k(q, k)).map(|x| x.0),
        "specificity_mm": q.and_then(|q| at_k(q, k)).map(|x| x.2),
        "growth_threshold_mm": q.and_then(|q| expand::threshold_from_quality(q, k)),
    })
}
