//! The normalizer: one example on one core, all 24 MakeHuman examples on all cores.

use super::{Stats, measure};
use populace::fit::{self, FitConfig};
use populace::io;
use populace::job::Job;
use rayon::prelude::*;
use std::path::Path;

/// `reference-low.glb` (1,229 vertices) onto `examples/body_000.obj` (13,380 vertices) on one
/// thread, then onto all 24 examples in parallel; the same for `reference.glb` onto one low example.
pub fn run(data: &Path, repeats: usize) -> anyhow::Result<Vec<Stats>> {
    let low = io::load(data.join("reference-low.glb"))?;
    let full = io::load(data.join("reference.glb"))?;
    let examples: Vec<populace::Model> = (0..24)
        .map(|i| io::load(data.join(format!("examples/body_{i:03}.obj"))))
        .collect::<Result<_, _>>()?;
    let low_ex = io::load(data.join("examples-low/body_000.obj"))?;
    let cfg = FitConfig::default();
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build()?;
    let mut out = Vec::new();
    let mut st = measure(
        "normalize 1 example (1.2k ref, 13k example), 1 thread",
        repeats,
        || one.install(|| fit::normalize(&low, &examples[0], &cfg, &Job::silent()).expect("fits")),
    );
    let r = fit::normalize(&low, &examples[0], &cfg, &Job::silent())?.report;
    st.extra = serde_json::json!({ "skeleton_s": r.seconds[0], "mesh_s": r.seconds[1] });
    out.push(st);
    out.push(measure(
        "normalize all 24 examples, all threads",
        repeats.min(5),
        || {
            examples
                .par_iter()
                .map(|e| {
                    fit::normalize(&low, e, &cfg, &Job::silent())
                        .expect("fits")
                        .report
                        .flips
                })
                .sum::<usize>()
        },
    ));
    out.push(measure(
        "normalize 1 low example with the 13k reference",
        repeats.min(3),
        || fit::normalize(&full, &low_ex, &cfg, &Job::silent()).expect("fits"),
    ));
    Ok(out)
}
