//! Automatic landmarks: detecting on a 13k-vertex and a 1.2k-vertex MakeHuman example (one
//! core), the analysis alone, learning a convention (from the reference, and from 23
//! annotated examples), the transfer by a rough fit, the carry by vertex index onto an
//! example of the reference's topology, and all 24 examples on all cores.

use super::{Stats, measure};
use populace::io;
use populace::job::Job;
use populace::landmarks::auto::{self, AutoConfig, body::Body, convention::Convention};
use rayon::prelude::*;
use std::path::Path;

/// The cases of `populace bench landmarks`.
pub fn run(data: &Path, repeats: usize) -> anyhow::Result<Vec<Stats>> {
    let full = io::load(data.join("examples/body_000.obj"))?;
    let low = io::load(data.join("examples-low/body_000.obj"))?;
    let reference = io::load(data.join("reference.glb"))?;
    let reference_low = io::load(data.join("reference-low.glb"))?;
    let examples: Vec<populace::Model> = (0..24)
        .map(|i| io::load(data.join(format!("examples/body_{i:03}.obj"))))
        .collect::<Result<_, _>>()?;
    let cfg = AutoConfig::default();
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build()?;
    let mut out = Vec::new();
    let mut st = measure(
        "landmarks: detect, 13k-vertex example, 1 thread",
        repeats,
        || one.install(|| auto::detect(&full.mesh, &cfg).expect("detects")),
    );
    st.extra = serde_json::json!({ "vertices": full.mesh.vertex_count() });
    out.push(st);
    out.push(measure(
        "landmarks: analysis only, 13k, 1 thread",
        repeats,
        || one.install(|| Body::analyze(&full.mesh).expect("analyzes")),
    ));
    let mut st = measure(
        "landmarks: detect, 1.2k-vertex example, 1 thread",
        repeats,
        || one.install(|| auto::detect(&low.mesh, &cfg).expect("detects")),
    );
    st.extra = serde_json::json!({ "vertices": low.mesh.vertex_count() });
    out.push(st);
    out.push(measure(
        "landmarks: learn convention, 13k reference",
        repeats,
        || one.install(|| Convention::from_model(&reference).expect("learns")),
    ));
    let low_cfg = AutoConfig::from_reference(&reference_low)?;
    out.push(measure(
        "landmarks: transfer (1.2k ref onto 13k), 1 thread",
        repeats.min(5),
        || {
            one.install(|| {
                auto::transfer(&reference_low, &full.mesh, &low_cfg, &Job::silent())
                    .expect("transfers")
            })
        },
    ));
    out.push(measure(
        "landmarks: by vertex index (13k ref onto a 13k example of its topology), 1 thread",
        repeats,
        || one.install(|| auto::by_index(&reference, &full.mesh).expect("same topology")),
    ));
    let mut st = measure(
        "landmarks: detect all 24 examples, all threads",
        repeats.min(5),
        || {
            examples
                .par_iter()
                .map(|e| auto::detect(&e.mesh, &cfg).expect("detects").low.len())
                .sum::<usize>()
        },
    );
    st.extra = serde_json::json!({ "threads": rayon::current_num_threads() });
    out.push(st);
    let teachers: Vec<&populace::Model> = examples[1..].iter().collect();
    let mut st = measure(
        "landmarks: learn convention from 23 annotated examples, all threads",
        repeats.min(5),
        || Convention::from_models(&teachers).expect("learns"),
    );
    st.extra = serde_json::json!({ "threads": rayon::current_num_threads() });
    out.push(st);
    Ok(out)
}
