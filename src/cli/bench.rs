//! `populace bench SUITE`: timings of the hot paths, in the build being run (use --release).
//!
//! Each case runs a warm-up, then `--repeats` timed runs; the table shows median, min and max,
//! and `--json` prints one JSON object per case (what BENCHMARKS.md quotes).

mod closest_suite;
mod io_suite;
mod iso_suite;
mod landmarks_suite;
mod normalize_suite;
mod pca_suite;
mod render_suite;
mod samples_suite;
mod synth_suite;

use super::{Outcome, out};
use clap::{Args, ValueEnum};
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `populace bench`.
#[derive(Args, Debug)]
pub struct BenchArgs {
    /// What to measure.
    #[arg(value_enum)]
    suite: Suite,
    /// Timed runs per case.
    #[arg(long, default_value_t = 20)]
    repeats: usize,
    /// The MakeHuman data folder.
    #[arg(long, default_value = "../shared/data/makehuman")]
    data: PathBuf,
    /// closest: a mesh to query (e.g. `bench_closest.py --dump DIR`'s `DIR/ico5.obj`).
    #[arg(long)]
    mesh: Option<PathBuf>,
    /// closest: the query points, `x y z` a line (default: the one `MESH-N.xyz` beside --mesh).
    #[arg(long)]
    queries: Option<PathBuf>,
    /// synth, map: the database to use.
    #[arg(long)]
    db: Option<PathBuf>,
    /// One JSON object per case instead of a table.
    #[arg(long)]
    json: bool,
}

#[derive(ValueEnum, Clone, Copy, Debug)]
enum Suite {
    /// Loading the reference GLB, parsing a 13k-vertex OBJ, skinning 13k vertices.
    Io,
    /// Rendering a 13k-vertex body at 320x180 and 1920x1080, a 12-model contact sheet.
    Render,
    /// Normalizing MakeHuman examples (one on one core, all 24 on all cores).
    Normalize,
    /// Generating the built-in samples (reference + 12 examples).
    Samples,
    /// Automatic landmarks on MakeHuman examples (detect, learn, transfer).
    Landmarks,
    /// The analyzer: `pca-speed` then `pca-thesis`.
    Pca,
    /// PCA speed cases (N=100/500/1000) beside numpy and scikit-learn, peak memory.
    PcaSpeed,
    /// The thesis's Tests 1a, 1b, 2: Jacobi and Householder + QL on the covariance.
    PcaThesis,
    /// Closest-point queries: tree build, queries/s on all threads and one (--mesh, --queries).
    Closest,
    /// Synthesis on a database (--db): one body, skinning, 1,000 GLBs written.
    Synth,
    /// Mappings on a database (--db): measuring, a constrained solve, a GA generation.
    Map,
    /// The ISO 20685-1 table (--db): stature +5, waist +8, arm -3 cm on every example body, by
    /// the constrained mapping and by the GA (--repeats generations), with pins.
    MapIso,
}

/// Timing statistics of one case, in seconds.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Stats {
    /// Case name.
    pub case: String,
    /// Median over the timed runs.
    pub median_s: f64,
    /// Fastest run.
    pub min_s: f64,
    /// Slowest run.
    pub max_s: f64,
    /// Timed runs.
    pub runs: usize,
    /// Free-form extra figures (throughput, sizes).
    pub extra: serde_json::Value,
}

/// Times `f` (one warm-up, then `repeats` runs).
pub fn measure<T>(case: &str, repeats: usize, mut f: impl FnMut() -> T) -> Stats {
    std::hint::black_box(f());
    let mut t: Vec<f64> = (0..repeats.max(1))
        .map(|_| {
            let s = Instant::now();
            std::hint::black_box(f());
            s.elapsed().as_secs_f64()
        })
        .collect();
    t.sort_by(f64::total_cmp);
    Stats {
        case: case.to_string(),
        median_s: t[t.len() / 2],
        min_s: t[0],
        max_s: t[t.len() - 1],
        runs: t.len(),
        extra: serde_json::Value::Null,
    }
}

/// Formats seconds with a unit that keeps three significant digits.
pub fn human(s: f64) -> String {
    if s < 1e-3 {
        format!("{:.1} us", s * 1e6)
    } else if s < 1.0 {
        format!("{:.2} ms", s * 1e3)
    } else {
        format!("{s:.2} s")
    }
}

/// Prints the cases as a table or JSON lines.
pub fn report(stats: &[Stats], json: bool) -> Outcome {
    let mut s = String::new();
    if json {
        for st in stats {
            s.push_str(&serde_json::to_string(st)?);
            s.push('\n');
        }
    } else {
        s.push_str(&format!(
            "{:<48} {:>12} {:>12} {:>12}\n",
            "case", "median", "min", "max"
        ));
        for st in stats {
            s.push_str(&format!(
                "{:<48} {:>12} {:>12} {:>12}{}\n",
                st.case,
                human(st.median_s),
                human(st.min_s),
                human(st.max_s),
                if st.extra.is_null() {
                    String::new()
                } else {
                    format!("  {}", st.extra)
                }
            ));
        }
    }
    out(&s)
}

/// Runs `populace bench`.
pub fn run(args: &BenchArgs) -> Outcome {
    if cfg!(debug_assertions) {
        eprintln!("note: this is a debug build; figures are only meaningful with --release");
    }
    let stats = match args.suite {
        Suite::Io => io_suite::run(&args.data, args.repeats)?,
        Suite::Synth | Suite::Map | Suite::MapIso => {
            let db = args.db.as_ref().ok_or_else(|| {
                populace::Error::invalid(
                    "bench synth/map",
                    "no database",
                    "give --db DB (made with populace analyze and populace map)",
                )
            })?;
            if matches!(args.suite, Suite::Synth) {
                synth_suite::run_synth(db, args.repeats)?
            } else if matches!(args.suite, Suite::MapIso) {
                iso_suite::run(db, args.repeats)?
            } else {
                synth_suite::run_map(db, args.repeats)?
            }
        }
        Suite::Render => render_suite::run(&args.data, args.repeats)?,
        Suite::Normalize => normalize_suite::run(&args.data, args.repeats)?,
        Suite::Samples => samples_suite::run(args.repeats)?,
        Suite::Landmarks => landmarks_suite::run(&args.data, args.repeats)?,
        Suite::Pca => {
            let mut s = pca_suite::run_speed(&args.data, args.repeats)?;
            s.extend(pca_suite::run_thesis(args.repeats)?);
            s
        }
        Suite::PcaSpeed => pca_suite::run_speed(&args.data, args.repeats)?,
        Suite::PcaThesis => pca_suite::run_thesis(args.repeats)?,
        Suite::Closest => closest_suite::run(
            &args.data,
            args.mesh.as_deref(),
            args.queries.as_deref(),
            args.repeats,
        )?,
    };
    report(&stats, args.json)
}
