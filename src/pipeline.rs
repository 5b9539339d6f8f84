//! The pipeline's stages as library calls on values, shared by the command line, scripts and
//! the workstation: normalize many examples, analyze normalized models into a database, make
//! a synthesizer and mappings from a database, place a batch's members.

use crate::batch::Member;
use crate::error::{Error, Result};
use crate::fit::{FitConfig, Normalized};
use crate::geom::Real;
use crate::io::db::Database;
use crate::job::Job;
use crate::mapping::artistic::Method;
use crate::mapping::constrained::SolveConfig;
use crate::mapping::store::{self, Mappings, Placement};
use crate::model::Model;
use crate::pca::{DataMatrix, Pca, PcaConfig, QualityConfig, Rule, quality};
use crate::synth::Synthesizer;
use rayon::prelude::*;
use std::collections::BTreeMap;

/// Normalizes every example with `reference`, in parallel; one result per example, in order.
/// An example without landmarks gets automatic ones ([`crate::landmarks::auto::Fallback`]).
/// Progress counts finished examples; cancellation stops the ones not yet started.
pub fn normalize_all(
    reference: &Model,
    examples: &[Model],
    cfg: &FitConfig,
    job: &Job,
) -> Vec<Result<Normalized>> {
    let done = std::sync::atomic::AtomicUsize::new(0);
    let fallback = crate::landmarks::auto::Fallback::new(reference);
    examples
        .par_iter()
        .map(|e| {
            job.check()?;
            let r = fallback.normalize(e, cfg, &Job::with_cancel(job.cancel_token().clone()));
            let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            job.progress(n, examples.len(), format!("normalized {}", e.name));
            r
        })
        .collect()
}

/// How to analyze.
#[derive(Debug, Clone, PartialEq)]
pub struct AnalyzeConfig {
    /// Selection rule and cap.
    pub pca: PcaConfig,
    /// Measure the quality curves for k = 1..K (`Some(K)`), or only at the kept k (`None`).
    pub curves: Option<usize>,
    /// Sampled models per k for the specificity.
    pub draws: usize,
    /// Seed of the specificity's sampling.
    pub seed: u64,
}

impl Default for AnalyzeConfig {
    fn default() -> Self {
        AnalyzeConfig {
            pca: PcaConfig::default(),
            curves: None,
            draws: 1000,
            seed: 0,
        }
    }
}

/// PCA over a data matrix (columns = models named `names`) into a database with `reference`,
/// its quality and the examples' `annotations` (kept for the artistic mapping).
///
/// # Errors
/// As [`Pca::fit_matrix`] and [`Database::new`]; [`Error::Cancelled`].
pub fn analyze_matrix(
    names: Vec<String>,
    data: &DataMatrix,
    annotations: serde_json::Map<String, serde_json::Value>,
    reference: Model,
    cfg: &AnalyzeConfig,
    job: &Job,
) -> Result<Database> {
    let (model, q) = match cfg.curves {
        Some(kmax) => {
            // Every component first, so the curves can run past the selection, then select.
            let all = PcaConfig {
                rule: Rule::Energy { threshold: 1.0 },
                max_components: None,
                alternatives: true,
            };
            let full = Pca::fit_matrix(data, &all, job)?;
            let model = full.reselect(&cfg.pca.rule, cfg.pca.max_components, true)?;
            let kmax = kmax.clamp(1, full.eigenvalues().len()).max(model.kept());
            let mut qc = QualityConfig::curves(kmax);
            (qc.draws, qc.seed) = (cfg.draws, cfg.seed);
            let q = quality::evaluate(data, &full, &qc, job)?;
            (model, q)
        }
        None => {
            let model = Pca::fit_matrix(
                data,
                &PcaConfig {
                    alternatives: true,
                    ..cfg.pca.clone()
                },
                job,
            )?;
            let mut qc = QualityConfig::at(model.kept());
            (qc.draws, qc.seed) = (cfg.draws, cfg.seed);
            let q = quality::evaluate(data, &model, &qc, job)?;
            (model, q)
        }
    };
    let mut db = Database::new(model, names, reference, Some(q))?;
    if !annotations.is_empty() {
        db.extensions
            .insert("annotations".into(), serde_json::Value::Object(annotations));
    }
    Ok(db)
}

/// PCA over normalized models (all in `reference`'s topology) into a database.
///
/// # Errors
/// [`Error::Invalid`] for fewer than 2 models or a model of another topology (naming it);
/// otherwise as [`analyze_matrix`].
pub fn analyze(
    models: &[Model],
    reference: &Model,
    cfg: &AnalyzeConfig,
    job: &Job,
) -> Result<Database> {
    if models.len() < 2 {
        return Err(Error::invalid(
            "analyze",
            format!("{} model given; a PCA needs at least 2", models.len()),
            "give two or more normalized models",
        ));
    }
    for m in models {
        if m.mesh.vertex_count() != reference.mesh.vertex_count()
            || m.mesh.triangles != reference.mesh.triangles
        {
            return Err(Error::invalid(
                format!("analyze {}", m.name),
                format!(
                    "has {} vertices and {} triangles; the reference has {} and {}",
                    m.mesh.vertex_count(),
                    m.mesh.triangle_count(),
                    reference.mesh.vertex_count(),
                    reference.mesh.triangle_count()
                ),
                "analyze models normalized to this reference",
            ));
        }
    }
    let positions: Vec<&[crate::geom::Vec3]> =
        models.iter().map(|m| m.mesh.positions.as_slice()).collect();
    let data = DataMatrix::from_models(&positions)?;
    let annotations = annotations(models);
    analyze_matrix(
        models.iter().map(|m| m.name.clone()).collect(),
        &data,
        annotations,
        reference.clone(),
        cfg,
        job,
    )
}

/// The examples' annotations (`weight`, `muscle`, ...) by model name, as the database stores
/// them; models without annotations are left out.
pub fn annotations(models: &[Model]) -> serde_json::Map<String, serde_json::Value> {
    models
        .iter()
        .filter_map(|m| {
            m.landmarks
                .as_ref()
                .filter(|l| !l.annotations.is_empty())
                .map(|l| (m.name.clone(), serde_json::json!(l.annotations)))
        })
        .collect()
}

/// The synthesizer of a database: its kept components, measured with the standard set, on its
/// reference.
///
/// # Errors
/// As [`store::space`] and [`Synthesizer::new`].
pub fn synthesizer(db: &Database) -> Result<Synthesizer> {
    let space = store::space(db, crate::measure::standard())?;
    Synthesizer::new(space, db.reference().clone())
}

/// Where each batch member goes: random draws for a random spec, mapped parameters otherwise.
///
/// # Errors
/// As [`crate::synth::draw`]; a member's own mapping error is in its slot.
pub fn place_members(
    synth: &Synthesizer,
    maps: &Mappings,
    spec: &crate::batch::Spec,
    members: &[Member],
    method: Method,
) -> Result<Vec<Result<Placement>>> {
    if let crate::batch::Spec::Random {
        count,
        seed,
        truncate,
        min_distance,
    } = spec
    {
        let ys = crate::synth::draw(
            synth.space().sigma(),
            *count,
            &crate::synth::DrawConfig {
                truncate: *truncate,
                min_distance: *min_distance,
                seed: *seed,
            },
        )?;
        return Ok(members
            .iter()
            .map(|m| {
                Ok(Placement {
                    y: ys[m.index].clone(),
                    solution: None,
                    clamped_annotations: Vec::new(),
                    why: None,
                })
            })
            .collect());
    }
    Ok(members
        .par_iter()
        .map(|m| {
            maps.coords(
                synth.space(),
                &m.params,
                spec.pins(),
                method,
                &SolveConfig::default(),
            )
        })
        .collect())
}

/// Measured values of a model as name -> value (NaN dropped), for manifests and reports.
pub fn measurement_map(synth: &Synthesizer, y: &[Real]) -> BTreeMap<String, Real> {
    synth
        .space()
        .measure(y)
        .to_map()
        .into_iter()
        .filter(|(_, v)| v.is_finite())
        .collect()
}
