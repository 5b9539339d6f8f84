//! `populace map`: learn the intuitive-parameter mappings of a database (and run the thesis's GA).

use super::{Outcome, out, progress};
use clap::Args;
use populace::io::db::Database;
use populace::mapping::artistic::Method;
use populace::mapping::ga::{self, GaConfig};
use populace::mapping::store::{self, GaRecord, Mappings};
use populace::render::{self, plot};
use std::fmt::Write as _;
use std::path::PathBuf;

/// Arguments of `populace map`.
#[derive(Args, Debug)]
pub struct MapArgs {
    /// The database (updated in place, atomically).
    #[arg(long)]
    db: PathBuf,
    /// Also run the thesis's GA for these measurements (repeatable), writing a convergence
    /// plot DB.ga-NAME.png beside the database.
    #[arg(long)]
    ga: Vec<String>,
    /// GA generations. 100: the thesis's GA settled after about 60 (its Figure 4.11).
    #[arg(long, default_value_t = 100)]
    iterations: usize,
    /// GA population. 1000: the thesis's (its Table 4.5).
    #[arg(long, default_value_t = 1000)]
    population: usize,
    /// GA seed (fixed, so that a re-run gives the same mapping).
    #[arg(long, default_value_t = 7)]
    seed: u64,
    /// The example whose coordinates the GA weighs (default: the first).
    #[arg(long)]
    example: Option<String>,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

/// How the output names an annotation mapping.
fn method_name(m: Method) -> &'static str {
    match m {
        Method::Linear => "linear",
        Method::Rbf => "RBF",
        Method::Polynomial => "polynomial",
    }
}

/// Runs `populace map`.
pub fn run(args: &MapArgs) -> Outcome {
    let mut db = Database::load(&args.db)?;
    let mut maps = Mappings::learn(&db)?;
    let space = store::space(&db, maps.measurements.clone())?;
    let ys = store::example_coords(&db);
    let ex = match &args.example {
        Some(n) => db.names().iter().position(|x| x == n).ok_or_else(|| {
            populace::Error::invalid(
                format!("--example {n}"),
                "no such example in the database",
                format!("examples: {}", db.names().join(", ")),
            )
        })?,
        None => 0,
    };
    let mut text = String::new();
    let _ = writeln!(
        text,
        "{}: {} components, {} examples",
        args.db.display(),
        space.dim(),
        ys.len()
    );
    let _ = writeln!(
        text,
        "  measurements  (regression of each on the examples' coordinates, leave-one-out RMS)"
    );
    for (d, e) in maps
        .measurements
        .iter()
        .zip(&maps.constrained.regression.loo_rms)
    {
        let _ = writeln!(text, "    {:<15} +-{:.2} {}", d.name, e, d.unit);
    }
    match &maps.artistic {
        Some(a) => {
            let errors: Vec<String> = a
                .errors()
                .iter()
                .map(|(m, e)| format!("{} {e:.1} mm", method_name(*m)))
                .collect();
            let _ = writeln!(
                text,
                "  annotations   {} (leave-one-out per-vertex RMS: {}; default {})",
                a.names.join(", "),
                errors.join(", "),
                method_name(a.best())
            );
        }
        None => {
            let _ = writeln!(
                text,
                "  annotations   none (the examples' sidecars carried no shared annotations)"
            );
        }
    }
    let mut ga_json = serde_json::Map::new();
    for name in &args.ga {
        let cfg = GaConfig {
            iterations: args.iterations,
            population: args.population,
            seed: args.seed,
            ..Default::default()
        };
        let (bar, job) = progress(args.iterations as u64, &format!("GA {name}"));
        let r = ga::run(&space, &ys[ex], name, &cfg, &job)?;
        bar.finish_and_clear();
        let png = args.db.with_file_name(format!(
            "{}.ga-{name}.png",
            populace::io::model_name(&args.db)
        ));
        let spec = plot::PlotSpec::new(
            format!("GA mapping of {name} (thesis eq. 3.19)"),
            "generation",
            "best fitness",
        );
        render::save_png(
            &plot::plot_series(&spec, &[("best fitness", r.best_fitness.clone())])?,
            &png,
        )?;
        let reached = r
            .measurements
            .iter()
            .find(|m| m.0 == *name)
            .map_or(f64::NAN, |m| m.2);
        let per_gen = r.seconds.iter().sum::<f64>() / r.seconds.len().max(1) as f64;
        let _ = writeln!(
            text,
            "  GA {name:<12} {:.1} -> target {:.1}, reached {:.1}; best fitness {:.2} -> {:.2}; crosstalk up to {:.1} cm; {:.0} ms per generation; plot {}",
            r.start,
            r.target,
            reached,
            r.best_fitness.first().copied().unwrap_or(f64::NAN),
            r.best_fitness.last().copied().unwrap_or(f64::NAN),
            r.crosstalk_cm(),
            per_gen * 1e3,
            png.display()
        );
        ga_json.insert(name.clone(), serde_json::to_value(&r)?);
        maps.ga.insert(name.clone(), GaRecord::from(&r));
    }
    maps.store(&mut db);
    db.save(&args.db)?;
    let _ = writeln!(text, "stored the mappings in {}", args.db.display());
    if args.json {
        let v = serde_json::json!({ "mappings": serde_json::to_value(&maps)?, "ga": ga_json });
        out(&(serde_json::to_string_pretty(&v)? + "\n"))
    } else {
        out(&text)
    }
}
