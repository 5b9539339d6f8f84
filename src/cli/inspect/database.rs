//! `populace inspect DB`: what a database holds.

use super::super::{Outcome, out};
use populace::io::db::Database;
use populace::mapping::store::Mappings;
use serde_json::json;
use std::path::Path;

/// Whether `file` names a database (by extension) rather than a model.
pub fn is_database(file: &Path) -> bool {
    matches!(
        file.extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref(),
        Some("db" | "safetensors")
    )
}

/// Prints the database's examples, components, energy and mappings.
pub fn run(file: &Path, as_json: bool) -> Outcome {
    let db = Database::load(file)?;
    let pca = db.pca();
    let maps = Mappings::load(&db)?;
    let energy_at = |k: usize| {
        pca.energy()
            .get(k.saturating_sub(1))
            .copied()
            .unwrap_or(f64::NAN)
    };
    let clips: Vec<&str> = db
        .reference()
        .clips
        .iter()
        .map(|c| c.name.as_str())
        .collect();
    let measurements: Option<Vec<&str>> = maps
        .as_ref()
        .map(|m| m.measurements.iter().map(|d| d.name.as_str()).collect());
    let annotations = maps
        .as_ref()
        .and_then(|m| m.artistic.as_ref())
        .map(|a| a.names.clone());
    let ga: Option<Vec<String>> = maps.as_ref().map(|m| m.ga.keys().cloned().collect());
    if as_json {
        let v = json!({
            "file": file.display().to_string(),
            "examples": db.names(),
            "vertices": pca.vertex_count(),
            "components": pca.kept(),
            "energy_kept": energy_at(pca.kept()),
            "eigenvalues": pca.eigenvalues(),
            "reference": db.reference().name,
            "reference_clips": clips,
            "measurements": measurements,
            "annotations": annotations,
            "ga": ga,
        });
        return out(&(serde_json::to_string_pretty(&v)? + "\n"));
    }
    let mut s = format!(
        "{}: database of {} examples, {} vertices, {} components ({:.2}% of the energy)\n",
        file.display(),
        db.names().len(),
        pca.vertex_count(),
        pca.kept(),
        100.0 * energy_at(pca.kept())
    );
    s += &format!("  examples      {}\n", db.names().join(", "));
    s += &format!(
        "  reference     {} (clips: {})\n",
        db.reference().name,
        clips.join(", ")
    );
    match measurements {
        Some(m) => {
            s += &format!("  measurements  {}\n", m.join(", "));
            if let Some(a) = annotations {
                s += &format!("  annotations   {}\n", a.join(", "));
            }
            if let Some(g) = ga.filter(|g| !g.is_empty()) {
                s += &format!("  GA mappings   {}\n", g.join(", "));
            }
        }
        None => s += "  mappings      none yet (run `populace map --db FILE`)\n",
    }
    out(&s)
}
