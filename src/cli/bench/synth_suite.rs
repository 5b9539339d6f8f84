//! Synthesis and mapping: one body, a thousand GLBs, one slider move, one GA generation.

use super::{Stats, measure};
use populace::io::{self, db::Database};
use populace::job::Job;
use populace::mapping::constrained::{self, Request, SolveConfig};
use populace::mapping::ga::{self, GaConfig};
use populace::mapping::store::{self, Mappings};
use populace::pipeline;
use populace::rig::Pose;
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::path::Path;

/// The synthesis cases on the database `db`.
pub fn run_synth(db: &Path, repeats: usize) -> anyhow::Result<Vec<Stats>> {
    let db = Database::load(db)?;
    let synth = pipeline::synthesizer(&db)?;
    let k = synth.space().dim();
    let v = synth.reference().mesh.vertex_count();
    let ys = populace::synth::draw(synth.space().sigma(), 1000, &Default::default())?;
    let mut out = Vec::new();
    out.push(measure(
        &format!("x = mean + A^T y ({v} vertices, {k} components)"),
        repeats * 20,
        || synth.space().synthesize(&ys[0]),
    ));
    out.push(measure(
        "synthesize + joint regression + rig (one body)",
        repeats * 20,
        || synth.synthesize(&ys[1], "b").expect("synthesizes"),
    ));
    let body = synth.synthesize(&ys[2], "b")?;
    let rig = body.rig.as_ref().expect("rigged");
    let walk = body
        .clip("walk")
        .map(|c| c.sample(&rig.skeleton, 0.25))
        .unwrap_or_else(|| Pose::rest(&rig.skeleton));
    out.push(measure(
        "synthesize + joint regression + rig + skin the walk (one body)",
        repeats * 20,
        || {
            let b = synth.synthesize(&ys[3], "b").expect("synthesizes");
            b.rig
                .as_ref()
                .expect("rigged")
                .deform(&b.mesh.positions, &walk)
        },
    ));
    out.push(measure("encode one rigged GLB", repeats * 5, || {
        io::glb::to_bytes(&body).expect("encodes")
    }));
    let dir = tempfile_dir()?;
    let mut st = measure(
        "1,000 rigged GLBs written (all threads, atomic writes)",
        1,
        || {
            ys.par_iter().enumerate().for_each(|(i, y)| {
                let b = synth
                    .synthesize(y, &format!("body_{i:04}"))
                    .expect("synthesizes");
                io::write_atomic(
                    &dir.join(format!("body_{i:04}.glb")),
                    &io::glb::to_bytes(&b).expect("encodes"),
                )
                .expect("writes");
            })
        },
    );
    let bytes: u64 = std::fs::read_dir(&dir)?
        .filter_map(|e| e.ok()?.metadata().ok())
        .map(|m| m.len())
        .sum();
    st.extra = serde_json::json!({ "megabytes": bytes as f64 / 1e6 });
    out.push(st);
    let _ = std::fs::remove_dir_all(&dir);
    Ok(out)
}

fn tempfile_dir() -> anyhow::Result<std::path::PathBuf> {
    let d = std::env::temp_dir().join(format!("populace-bench-{}", std::process::id()));
    std::fs::create_dir_all(&d)?;
    Ok(d)
}

/// The mapping cases on the database `db`.
pub fn run_map(db: &Path, repeats: usize) -> anyhow::Result<Vec<Stats>> {
    let db = Database::load(db)?;
    let maps = Mappings::of(&db)?;
    let space = store::space(&db, maps.measurements.clone())?;
    let ys = store::example_coords(&db);
    let v = db.pca().vertex_count();
    let mut out = Vec::new();
    let y = ys[0].clone();
    out.push(measure(
        &format!("measure every measurement ({v} vertices)"),
        repeats * 10,
        || space.measure(&y),
    ));
    // Where a GA generation's time goes: its measurements of one body, each alone, and the
    // synthesis of the vertices they read.
    let defs = space.measurer().definitions();
    let only = |names: &[&str]| -> Vec<bool> {
        defs.iter()
            .map(|d| names.contains(&d.name.as_str()))
            .collect()
    };
    let ga_set = only(&ga::THESIS_PARAMETERS);
    let mut st = measure(
        &format!(
            "GA's measurements of one body ({})",
            ga::THESIS_PARAMETERS.join(", ")
        ),
        repeats * 20,
        || space.measure_values(&y, &ga_set),
    );
    if let Some((_, n)) = space.synthesize_support(&y, &ga_set) {
        st.extra = serde_json::json!({ "support_vertices": n });
        out.push(st);
        out.push(measure(
            &format!("  synthesis of the {n} vertices they read"),
            repeats * 20,
            || space.synthesize_support(&y, &ga_set),
        ));
    } else {
        out.push(st);
    }
    for name in ga::THESIS_PARAMETERS {
        let which = only(&[name]);
        out.push(measure(
            &format!("  {name} alone (synthesis and measurement)"),
            repeats * 20,
            || space.measure_values(&y, &which),
        ));
    }
    let now = space.measure(&y).get("stature").unwrap_or(170.0);
    for (name, delta) in [("stature", 2.0), ("waist", 3.0)] {
        let now_m = space.measure(&y).get(name).unwrap_or(now);
        let targets = BTreeMap::from([(name.to_string(), now_m + delta)]);
        let req = Request {
            pinned: constrained::default_pins(&space, &targets),
            targets,
        };
        let mut st = measure(
            &format!("constrained solve: {name} {delta:+} cm, others of its kind pinned"),
            repeats,
            || {
                maps.constrained
                    .solve(&space, &y, &req, &SolveConfig::default())
                    .expect("solves")
            },
        );
        let s = maps
            .constrained
            .solve(&space, &y, &req, &SolveConfig::default())?;
        st.extra = serde_json::json!({ "steps": s.steps, "miss_cm": s.target_error(), "drift_cm": s.pinned_drift() });
        out.push(st);
    }
    let cfg = GaConfig {
        iterations: 5,
        ..Default::default()
    };
    let r = ga::run(&space, &y, "stature", &cfg, &Job::silent())?;
    let mut s: Vec<f64> = r.seconds.clone();
    s.sort_by(f64::total_cmp);
    out.push(Stats {
        case: "GA generation, population 1000 (thesis Table 4.5)".into(),
        median_s: s[s.len() / 2],
        min_s: s[0],
        max_s: s[s.len() - 1],
        runs: s.len(),
        extra: serde_json::json!({
            "threads": rayon::current_num_threads(),
            "scored_per_generation": r.scored.iter().sum::<usize>() / r.scored.len().max(1),
        }),
    });
    Ok(out)
}
