//! `populace samples`: write the built-in reference and example population.

use super::{Outcome, out};
use indicatif::{ProgressBar, ProgressStyle};
use populace::io;
use populace::job::{Cancel, Job};
use populace::samples::{self, SampleOptions};
use std::path::Path;

/// `populace samples --out DIR [--count N] [--seed S]`.
pub fn run(dir: &Path, count: usize, seed: u64) -> Outcome {
    if dir.exists() && !dir.is_dir() {
        return Err(populace::Error::invalid(
            dir.display().to_string(),
            "exists and is not a folder",
            "give a folder path for --out",
        )
        .into());
    }
    std::fs::create_dir_all(dir).map_err(|e| populace::Error::io(dir, e))?;
    let bar = ProgressBar::new((count + 1) as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let b2 = bar.clone();
    let job = Job::new(Cancel::new(), move |p| {
        b2.set_position(p.done as u64);
        b2.set_message(p.message.clone());
    });
    let set = samples::generate(&SampleOptions { count, seed }, &job);
    bar.finish_and_clear();
    let set = set?;
    let files = set.files()?;
    let mut bytes = 0;
    for (name, data) in &files {
        io::write_atomic(&dir.join(name), data)?;
        bytes += data.len();
    }
    let r = &set.reference.model;
    out(&format!(
        "wrote {} files ({:.1} MB) to {}: reference.glb ({} vertices, {} bones, walk) and {} examples\n",
        files.len(),
        bytes as f64 / 1e6,
        dir.display(),
        r.mesh.vertex_count(),
        r.rig.as_ref().map_or(0, |g| g.skeleton.bone_count()),
        set.examples.len()
    ))
}
