//! `populace demo`: the whole pipeline on the built-in samples, in one folder.

use super::{Outcome, out, progress};
use clap::Args;
use populace::fit::FitConfig;
use populace::io;
use populace::mapping::ga::{self, GaConfig};
use populace::mapping::store::{self, GaRecord, Mappings};
use populace::pca::{PcaConfig, Rule};
use populace::pipeline::{self, AnalyzeConfig};
use populace::render::{self, plot, sheet};
use populace::samples::{self, SampleOptions};
use populace::synth::{self, DrawConfig};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `populace demo`.
#[derive(Args, Debug)]
pub struct DemoArgs {
    /// Output folder.
    #[arg(long, default_value = "populace-demo")]
    out: PathBuf,
    /// Bodies in the demo batch.
    #[arg(long, default_value_t = 12)]
    count: usize,
}

fn write(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    io::write_atomic(path, bytes)?;
    Ok(())
}

/// Runs `populace demo`: samples -> normalize -> analyze -> map -> a batch -> contact sheet.
pub fn run(args: &DemoArgs) -> Outcome {
    let t0 = Instant::now();
    let out_dir = &args.out;
    for d in ["samples", "normalized", "bodies"] {
        std::fs::create_dir_all(out_dir.join(d))
            .map_err(|e| populace::Error::io(out_dir.join(d), e))?;
    }
    let mut report = String::from("# populace demo\n\n");
    let mut log = |step: &str, text: String| {
        let _ = writeln!(report, "## {step}\n\n{text}\n");
    };

    // 1. The built-in samples: a rigged reference and posed examples.
    let (bar, job) = progress(1, "samples");
    let set = samples::generate(&SampleOptions::default(), &job)?;
    bar.finish_and_clear();
    for (name, bytes) in set.files()? {
        write(&out_dir.join("samples").join(&name), &bytes)?;
    }
    let reference = io::load(out_dir.join("samples/reference.glb"))?;
    let examples: Vec<populace::Model> = (0..set.examples.len())
        .map(|i| io::load(out_dir.join(format!("samples/example_{i:03}.obj"))))
        .collect::<Result<_, _>>()?;
    log(
        "Samples",
        format!(
            "A rigged reference ({} vertices, {} bones, walk clip) and {} posed examples of other topologies in `samples/`.",
            reference.mesh.vertex_count(),
            reference
                .rig
                .as_ref()
                .map_or(0, |r| r.skeleton.bone_count()),
            examples.len()
        ),
    );

    // 2. Normalize every example with the reference.
    let (bar, job) = progress(examples.len() as u64, "normalize");
    let results = pipeline::normalize_all(&reference, &examples, &FitConfig::default(), &job);
    bar.finish_and_clear();
    let mut normalized = Vec::new();
    let mut table = String::from(
        "| example | landmark RMS (mm) | surface mean (mm) | folds | time (s) |\n| --- | --- | --- | --- | --- |\n",
    );
    let mut reports = Vec::new();
    for r in results {
        let n = r?;
        let m = n.model(&reference)?;
        io::save(&m, out_dir.join(format!("normalized/{}.glb", n.name)))?;
        let _ = writeln!(
            table,
            "| {} | {:.2} | {:.2} | {} | {:.2} |",
            n.name,
            n.report.landmark_rms_mm,
            n.report.to_example.mean_mm,
            n.report.flips,
            n.report.seconds[2]
        );
        reports.push(n.report.clone());
        normalized.push(m);
    }
    write(
        &out_dir.join("normalized/report.json"),
        serde_json::to_string_pretty(&reports)?.as_bytes(),
    )?;
    log("Normalize", table);

    // 3. Analyze.
    let (bar, job) = progress(4, "analyze");
    let cfg = AnalyzeConfig {
        pca: PcaConfig {
            rule: Rule::Energy { threshold: 0.999 },
            ..Default::default()
        },
        curves: Some(normalized.len() - 1),
        ..Default::default()
    };
    let mut db = pipeline::analyze(&normalized, &reference, &cfg, &job)?;
    bar.finish_and_clear();
    let p = db.pca();
    let spec = plot::PlotSpec::new(
        "Eigenvalues and cumulative energy",
        "component",
        "share of variance",
    );
    render::save_png(&plot::plot_selection(p, &spec)?, out_dir.join("energy.png"))?;
    if let Some(q) = db.quality() {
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
        render::save_png(&img, out_dir.join("quality.png"))?;
    }
    log(
        "Analyze",
        format!(
            "{} of {} components kept ({:.2}% of the variance). Plots: `energy.png`, `quality.png`.",
            p.kept(),
            p.eigenvalues().len(),
            p.energy()[p.kept() - 1] * 100.0
        ),
    );

    // 4. Map: the constrained and artistic mappings, and the thesis's GA for stature.
    let mut maps = Mappings::learn(&db)?;
    let space = store::space(&db, maps.measurements.clone())?;
    let y0 = store::example_coords(&db)[0].clone();
    let (bar, job) = progress(30, "GA stature");
    let gar = ga::run(
        &space,
        &y0,
        "stature",
        &GaConfig {
            iterations: 30,
            population: 300,
            crossovers: 30,
            randoms: 30,
            ..Default::default()
        },
        &job,
    )?;
    bar.finish_and_clear();
    let spec = plot::PlotSpec::new(
        "GA mapping of stature (thesis eq. 3.19)",
        "generation",
        "best fitness",
    );
    render::save_png(
        &plot::plot_series(&spec, &[("best fitness", gar.best_fitness.clone())])?,
        out_dir.join("ga-stature.png"),
    )?;
    maps.ga.insert("stature".into(), GaRecord::from(&gar));
    maps.store(&mut db);
    let db_path = out_dir.join("db.safetensors");
    db.save(&db_path)?;
    log(
        "Map",
        format!(
            "Measurements {}; annotations {}. GA for stature: crosstalk up to {:.1} cm (`ga-stature.png`).",
            maps.measurements
                .iter()
                .map(|d| d.name.as_str())
                .collect::<Vec<_>>()
                .join(", "),
            maps.artistic
                .as_ref()
                .map_or("none".into(), |a| a.names.join(", ")),
            gar.crosstalk_cm()
        ),
    );

    // 5. A batch of random bodies, rigged and animated, and their contact sheet.
    let synth = pipeline::synthesizer(&db)?;
    let ys = synth::draw(synth.space().sigma(), args.count, &DrawConfig::default())?;
    let mut bodies = Vec::new();
    for (i, y) in ys.iter().enumerate() {
        let b = synth.synthesize(y, &format!("body_{i:04}"))?;
        io::save(&b, out_dir.join(format!("bodies/{}.glb", b.name)))?;
        bodies.push(b);
    }
    let items: Vec<sheet::SheetItem> = bodies.iter().map(sheet::SheetItem::model).collect();
    render::save_png(
        &sheet::contact_sheet(&items, &sheet::SheetOptions::default())?,
        out_dir.join("sheet.png"),
    )?;
    let walk = bodies
        .first()
        .and_then(|b| b.animated_mesh("walk", 0.25).ok());
    if let (Some(b), Some(_)) = (bodies.first(), walk) {
        let frames: Vec<populace::Model> = [0.0, 0.25, 0.5, 0.75]
            .iter()
            .filter_map(|t| {
                b.animated_mesh("walk", *t)
                    .ok()
                    .map(|m| populace::Model::new(format!("walk {t} s"), m))
            })
            .collect();
        let items: Vec<sheet::SheetItem> = frames.iter().map(sheet::SheetItem::model).collect();
        let opts = sheet::SheetOptions {
            width: 1600,
            height: 600,
            view: render::camera::View::Side,
            ..Default::default()
        };
        render::save_png(
            &sheet::contact_sheet(&items, &opts)?,
            out_dir.join("walk.png"),
        )?;
    }
    log(
        "Batch",
        format!(
            "{} rigged bodies with the reference's walk clip in `bodies/`; contact sheet `sheet.png`; the first body walking in `walk.png`.",
            bodies.len()
        ),
    );
    write(&out_dir.join("report.md"), report.as_bytes())?;
    out(&format!(
        "populace demo: {} in {:.1} s\n  samples/        the reference and {} examples\n  normalized/     {} normalized models + report.json\n  db.safetensors  the database ({} components, with mappings)\n  energy.png quality.png ga-stature.png   plots\n  bodies/         {} rigged, animated bodies (GLB)\n  sheet.png walk.png   contact sheet and a walk cycle\n  report.md       what happened\nopen the workstation on it: populace open {}\n",
        out_dir.display(),
        t0.elapsed().as_secs_f64(),
        examples.len(),
        normalized.len(),
        db.pca().kept(),
        bodies.len(),
        out_dir.display()
    ))
}
