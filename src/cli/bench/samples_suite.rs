//! The built-in samples: generating the committed set (reference + 12 examples).

use super::{Stats, measure};
use populace::job::Job;
use populace::samples::{self, SampleOptions};

/// Generates the default set (with and without serializing its files), on all threads and
/// on one, and the reference alone.
pub fn run(repeats: usize) -> anyhow::Result<Vec<Stats>> {
    let opts = SampleOptions::default();
    let repeats = repeats.clamp(1, 10);
    let mut out = Vec::new();
    let set = samples::generate(&opts, &Job::silent())?;
    let files = set.files()?;
    let bytes: usize = files.iter().map(|(_, b)| b.len()).sum();
    let vertices: usize = set
        .examples
        .iter()
        .map(|e| e.model.mesh.vertex_count())
        .sum::<usize>()
        + set.reference.model.mesh.vertex_count();
    let mut st = measure(
        "samples: reference + 12 examples, to file bytes",
        repeats,
        || {
            samples::generate(&opts, &Job::silent())
                .and_then(|s| s.files())
                .expect("samples generate")
        },
    );
    st.extra = serde_json::json!({
        "threads": rayon::current_num_threads(),
        "files": files.len(),
        "bytes": bytes,
        "vertices": vertices,
    });
    out.push(st);
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build()?;
    out.push(measure(
        "samples: reference + 12 examples, 1 thread",
        repeats,
        || one.install(|| samples::generate(&opts, &Job::silent()).expect("samples generate")),
    ));
    let only = SampleOptions { count: 0, ..opts };
    out.push(measure(
        "samples: reference alone (net, simplify, rig)",
        repeats,
        || samples::generate(&only, &Job::silent()).expect("reference generates"),
    ));
    Ok(out)
}
