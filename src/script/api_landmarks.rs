//! Automatic landmarks from scripts: `detect_landmarks`, with the convention of the built-in
//! MakeHuman reference, of a given reference, or learned from annotated models.

use super::api_pipeline::models_of;
use super::context::Ctx;
use super::convert::{self, Opts, ScriptResult, core, invalid};
use super::registry::Api;
use super::types::ScriptModel;
use crate::landmarks::auto::{self, AutoConfig};
use crate::model::Model;
use rhai::{Array, Dynamic, Map};
use std::sync::Arc;

/// How the options say to place landmarks.
struct Settings {
    /// The detector's settings (the convention learned once).
    cfg: AutoConfig,
    /// For `transfer`, the rigged reference.
    rigged: Option<Arc<Model>>,
    /// The models (the reference first) whose landmarks a model of their topology gets by
    /// vertex index; empty with `by_shape`.
    carry: Vec<Arc<Model>>,
}

/// The settings of `opts`.
fn settings(c: &Ctx, opts: &Map) -> ScriptResult<Settings> {
    let mut o = Opts::new(opts, "detect_landmarks");
    let reference = match o.value("reference") {
        None => None,
        Some(v) => Some(v.clone().try_cast::<ScriptModel>().ok_or_else(|| {
            invalid(
                "detect_landmarks option \"reference\"",
                format!("is {} ({v}), not a Model", v.type_name()),
                "pass a model with landmarks: load(\"reference.glb\")",
            )
        })?),
    };
    let learn_from = match o.value("learn_from") {
        None => Vec::new(),
        Some(v) => {
            let a = v.clone().try_cast::<Array>().ok_or_else(|| {
                invalid(
                    "detect_landmarks option \"learn_from\"",
                    format!("is {} ({v}), not an array", v.type_name()),
                    "pass an array of annotated models or paths",
                )
            })?;
            models_of(c, &a, "detect_landmarks learn_from")?
        }
    };
    let transfer = o.bool("transfer")?.unwrap_or(false);
    let by_shape = o.bool("by_shape")?.unwrap_or(false);
    let points = o.usize("contour_points")?;
    o.finish()?;
    let teachers: Vec<&Model> = reference
        .iter()
        .chain(&learn_from)
        .map(|m| m.model.as_ref())
        .collect();
    let mut cfg = core(AutoConfig::from_models(&teachers))?;
    let carry = match by_shape {
        true => vec![],
        false => reference
            .iter()
            .chain(&learn_from)
            .map(|m| m.model.clone())
            .collect(),
    };
    if let Some(n) = points {
        cfg.contour_points = n;
    }
    let rigged = match (reference, transfer) {
        (Some(r), true) => {
            core(r.model.require_rig().map(|_| ()))?;
            Some(r.model)
        }
        (None, true) => {
            return Err(invalid(
                "detect_landmarks option \"transfer\"",
                "needs a rigged reference",
                "add reference: load(\"reference.glb\")",
            ));
        }
        (_, false) => None,
    };
    Ok(Settings { cfg, rigged, carry })
}

/// One model's detection as the script's result map.
fn detect_one(c: &Ctx, model: &ScriptModel, set: &Settings) -> crate::Result<Map> {
    let mesh = &model.model.mesh;
    let carried = set.carry.iter().find_map(|t| {
        Some((
            format!("{} (by vertex index)", t.name),
            auto::by_index(t, mesh)?,
        ))
    });
    let (convention, d) = match carried {
        Some(found) => found,
        None => (
            set.cfg.convention.source.clone(),
            match &set.rigged {
                Some(r) => auto::transfer(r, mesh, &set.cfg, &c.job()),
                None => auto::detect(mesh, &set.cfg),
            }
            .map_err(|e| e.in_file(&model.model.name))?,
        ),
    };
    let mut m = (*model.model).clone();
    let mut lm = d.landmarks.clone();
    if let Some(old) = &m.landmarks {
        lm.annotations = old.annotations.clone();
    }
    m.landmarks = Some(lm);
    let mut out = Map::new();
    out.insert(
        "model".into(),
        Dynamic::from(ScriptModel {
            model: Arc::new(m),
            reference: model.reference.clone(),
        }),
    );
    out.insert(
        "low_confidence".into(),
        Dynamic::from_array(d.low.iter().cloned().map(Dynamic::from).collect()),
    );
    out.insert("method".into(), Dynamic::from(d.method.clone()));
    out.insert("convention".into(), Dynamic::from(convention));
    out.insert("yaw_deg".into(), Dynamic::from(d.yaw_degrees()));
    out.insert("height_m".into(), Dynamic::from(d.height));
    out.insert(
        "confidence".into(),
        Dynamic::from_map(convert::number_map(&d.confidence)),
    );
    Ok(out)
}

fn detect(c: &Ctx, model: ScriptModel, opts: Map) -> ScriptResult<Map> {
    let set = settings(c, &opts)?;
    core(detect_one(c, &model, &set))
}

/// Every model of `models` (models or paths), the convention learned once, in parallel.
fn detect_all(c: &Ctx, models: Array, opts: Map) -> ScriptResult<Array> {
    use rayon::prelude::*;
    let set = settings(c, &opts)?;
    let models = models_of(c, &models, "detect_landmarks models")?;
    let job = c.job();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let found: Vec<crate::Result<Map>> = models
        .par_iter()
        .map(|m| {
            job.check()?;
            let r = detect_one(c, m, &set);
            let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            job.progress(n, models.len(), format!("landmarks of {}", m.model.name));
            r
        })
        .collect();
    found
        .into_iter()
        .map(|r| core(r).map(Dynamic::from_map))
        .collect()
}

/// Registers `detect_landmarks`.
pub fn register(api: &mut Api, ctx: &Arc<Ctx>) {
    api.section("Landmarks");
    let c = ctx.clone();
    api.func(
        "detect_landmarks",
        ["model", "options"],
        "Places the standard landmarks and contours on a humanoid (rough A- or T-pose, +Y up, any turn about +Y, scale and topology), as `populace landmarks` does. Returns `#{model, low_confidence, method, convention, yaw_deg, height_m, confidence}`: `model` carries them (and keeps its annotations; `export` writes the sidecar); `low_confidence` lists what to check by hand. Options: `reference` (a model whose convention to follow; default the built-in MakeHuman one), `learn_from` (annotated models or paths whose conventions are learned and merged with the reference's), `transfer` (carry the reference's own landmarks over by a rough skeleton fit; needs a rigged reference), `by_shape` (place them from the shape even for a model of the reference's or an annotated model's topology, which by default gets that model's landmarks by vertex index, method `same topology`), `contour_points` (12 to 40, default 24).",
        move |m: ScriptModel, o: Map| detect(&c, m, o),
    );
    let c = ctx.clone();
    api.func(
        "detect_landmarks",
        ["models", "options"],
        "`detect_landmarks` of every model of an array (models or paths), the convention learned once and the models detected in parallel: an array of the same result maps, in order. The first failure is an error naming the model.",
        move |m: Array, o: Map| detect_all(&c, m, o),
    );
    let c = ctx.clone();
    api.func(
        "detect_landmarks",
        ["model"],
        "`detect_landmarks` with the built-in convention.",
        move |m: ScriptModel| detect(&c, m, Map::new()),
    );
}
