//! `populace measure MODEL`.

use super::{Outcome, out};
use populace::io;
use populace::measure;
use serde_json::json;
use std::path::Path;

/// Prints the standard measurements of a model (from its own landmarks and contours).
pub fn run(file: &Path, as_json: bool) -> Outcome {
    let model = io::load(file)?;
    let m = measure::measure_model(&model, &measure::standard()).map_err(|e| e.in_file(file))?;
    if as_json {
        let obj: serde_json::Map<String, serde_json::Value> = m
            .definitions
            .iter()
            .zip(&m.values)
            .map(|(d, v)| (d.name.clone(), json!({ "value": if v.is_nan() { serde_json::Value::Null } else { json!(v) }, "unit": d.unit })))
            .collect();
        out(&(serde_json::to_string_pretty(&obj)? + "\n"))
    } else {
        out(&format!("{}\n{m}", file.display()))
    }
}
