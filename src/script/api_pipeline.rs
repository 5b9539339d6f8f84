//! Normalize, analyze, database properties, the expansion check, script progress.

use super::context::Ctx;
use super::convert::{self, Opts, ScriptResult, core, invalid};
use super::registry::Api;
use super::types::{ScriptDb, ScriptModel};
use crate::fit::FitConfig;
use crate::model::Model;
use crate::pca::{PcaConfig, Rule};
use crate::pipeline::{self, AnalyzeConfig};
use rhai::{Array, Dynamic, Map};
use std::sync::Arc;

/// The models of a script array: `Model` values or paths to load.
pub(super) fn models_of(c: &Ctx, items: &Array, what: &str) -> ScriptResult<Vec<ScriptModel>> {
    items
        .iter()
        .enumerate()
        .map(|(i, v)| {
            if let Some(m) = v.clone().try_cast::<ScriptModel>() {
                Ok(m)
            } else if let Ok(p) = v.clone().into_string() {
                Ok(ScriptModel::new(c.load(&c.path(&p)?)?))
            } else {
                Err(invalid(
                    format!("{what} element {i}"),
                    format!("is {} ({v}), not a Model or a path", v.type_name()),
                    "pass an array of models (from load) or of file paths",
                ))
            }
        })
        .collect()
}

fn normalize(c: &Ctx, reference: ScriptModel, examples: Array, opts: Map) -> ScriptResult<Map> {
    let mut o = Opts::new(&opts, "normalize");
    let skip = o.bool("skip_failures")?.unwrap_or(false);
    let mut cfg = FitConfig::default();
    if let Some(name) = o.string("legs")? {
        use crate::fit::pose_solve::LegStretch;
        cfg.refine.solve.stretch_legs = LegStretch::from_name(&name).ok_or_else(|| {
            let names: Vec<String> = LegStretch::NAMES
                .iter()
                .map(|(n, _)| format!("{n:?}"))
                .collect();
            invalid(
                "normalize option legs",
                format!("is {name:?}"),
                format!("use one of {}", names.join(", ")),
            )
        })?;
    }
    o.finish()?;
    let reference_m = reference.model.clone();
    core(reference_m.require_rig().map(|_| ()))?;
    core(reference_m.require_landmarks().map(|_| ()))?;
    let examples = models_of(c, &examples, "normalize examples")?;
    let owned: Vec<Model> = examples.iter().map(|m| (*m.model).clone()).collect();
    let results = pipeline::normalize_all(&reference_m, &owned, &cfg, &c.job());
    let (mut models, mut reports, mut failures) = (Array::new(), Array::new(), Array::new());
    let mut text = String::new();
    for (ex, r) in owned.iter().zip(results) {
        match r.and_then(|n| Ok((n.model(&reference_m)?, n.report))) {
            Ok((m, rep)) => {
                text.push_str(&format!("{rep}\n"));
                reports.push(convert::to_script(&rep));
                models.push(Dynamic::from(ScriptModel {
                    model: Arc::new(m),
                    reference: Some(reference_m.clone()),
                }));
            }
            Err(crate::Error::Cancelled) => {
                return Err(convert::core_error(crate::Error::Cancelled));
            }
            Err(e) if !skip => return Err(convert::core_error(e)),
            Err(e) => {
                let mut f = Map::new();
                f.insert("name".into(), Dynamic::from(ex.name.clone()));
                f.insert("error".into(), Dynamic::from(e.to_string()));
                failures.push(Dynamic::from_map(f));
            }
        }
    }
    let mut out = Map::new();
    out.insert("models".into(), Dynamic::from_array(models));
    out.insert("reports".into(), Dynamic::from_array(reports));
    out.insert("failures".into(), Dynamic::from_array(failures));
    out.insert("report".into(), Dynamic::from(text));
    Ok(out)
}

fn analyze(c: &Ctx, models: Array, opts: Map) -> ScriptResult<ScriptDb> {
    let mut o = Opts::new(&opts, "analyze");
    let energy = o.f64("energy")?;
    let standardized = o.bool("standardized")?.unwrap_or(false);
    let min_std = o.f64("min_std_mm")?;
    let count = o.usize("components")?;
    let max_components = o.usize("max_components")?;
    let curves = o.usize("curves")?;
    let draws = o.usize("draws")?;
    let seed = o.usize("seed")?;
    let reference = match o.value("reference") {
        None => None,
        Some(v) => Some(v.clone().try_cast::<ScriptModel>().ok_or_else(|| {
            invalid(
                "analyze option \"reference\"",
                "is not a Model",
                "pass the reference model, e.g. load_reference(\"reference.glb\")",
            )
        })?),
    };
    o.finish()?;
    let rule = match (count, min_std) {
        (Some(count), _) => Rule::Count { count },
        (None, Some(mm)) => Rule::MinStd { mm },
        (None, None) if standardized => Rule::Standardized {
            threshold: energy.unwrap_or(0.99),
        },
        (None, None) => match energy {
            Some(threshold) => Rule::Energy { threshold },
            None => crate::pca::PcaConfig::default().rule,
        },
    };
    core(rule.check())?;
    let models = models_of(c, &models, "analyze models")?;
    let reference = match reference
        .map(|r| r.model)
        .or_else(|| models.first().and_then(|m| m.reference.clone()))
    {
        Some(r) => r,
        None => {
            return Err(invalid(
                "analyze",
                "the models were not normalized by this script, so their reference is unknown",
                "pass it: analyze(models, #{reference: load_reference(\"reference.glb\")})",
            ));
        }
    };
    let defaults = AnalyzeConfig::default();
    let cfg = AnalyzeConfig {
        pca: PcaConfig {
            rule,
            max_components,
            alternatives: true,
        },
        curves,
        draws: draws.unwrap_or(defaults.draws),
        seed: seed.map_or(defaults.seed, |s| s as u64),
    };
    let owned: Vec<Model> = models.iter().map(|m| (*m.model).clone()).collect();
    let db = core(pipeline::analyze(&owned, &reference, &cfg, &c.job()))?;
    Ok(ScriptDb::new(db))
}

fn expansion(db: &ScriptDb, m: &ScriptModel, fallback: Option<f64>) -> ScriptResult<Map> {
    let d = db.db();
    let t = match (d.growth_threshold_mm(), fallback) {
        (_, Some(t)) => t,
        (Some(t), None) => t,
        (None, None) => {
            return Err(invalid(
                "expansion",
                "this database has no measured quality to take the growth threshold from",
                "give the threshold in mm: db.expansion(model, 5.0)",
            ));
        }
    };
    let regions = d
        .reference()
        .rig
        .as_ref()
        .map(crate::pca::expand::Regions::from_rig);
    let e = core(
        d.pca()
            .expansion(&m.model.mesh.positions, regions.as_ref(), t),
    )?;
    let mut map = convert::to_script(&e).cast::<Map>();
    map.remove("per_vertex_mm");
    Ok(map)
}

/// Registers normalize, analyze and the database properties.
pub fn register(api: &mut Api, ctx: &Arc<Ctx>) {
    api.section("Pipeline");
    let c = ctx.clone();
    api.func(
        "normalize",
        ["reference", "examples", "options"],
        "Fits the rigged reference to every example (models or paths), in parallel, and brings each back to the rest pose. Returns `#{models, reports, failures, report}`. Options: `skip_failures` (default false: the first failure is an error), `legs` (`\"stretch\"`, the default: each leg's length fitted to the surface in the pose refit; `\"stretch-each\"`: thigh and calf each; `\"kept\"`: as the skeleton fit made them; as `populace normalize --legs`).",
        move |r: ScriptModel, ex: Array, o: Map| normalize(&c, r, ex, o),
    );
    let c = ctx.clone();
    api.func(
        "normalize",
        ["reference", "examples"],
        "`normalize` with default options.",
        move |r: ScriptModel, ex: Array| normalize(&c, r, ex, Map::new()),
    );
    let c = ctx.clone();
    api.func(
        "analyze",
        ["models", "options"],
        "PCA over normalized models into a database. Options: `min_std_mm` (the default, 1: every component that moves the surface by at least 1 mm RMS), `energy` (the thesis's rule, e.g. 0.99), `standardized`, `components` (an exact count), `max_components`, `curves` (quality curves up to K), `draws`, `seed`, `reference` (needed when the models were not normalized by this script).",
        move |m: Array, o: Map| analyze(&c, m, o),
    );
    let c = ctx.clone();
    api.func(
        "analyze",
        ["models"],
        "`analyze` keeping every component of at least 1 mm (per-vertex RMS).",
        move |m: Array| analyze(&c, m, Map::new()),
    );
    let c = ctx.clone();
    api.func(
        "progress",
        ["done", "total"],
        "Reports the script's own progress (the `run` progress line, the TUI's job panel); stops here when cancelled.",
        move |done: i64, total: i64| -> ScriptResult<()> {
            let job = c.job();
            job.progress(done.max(0) as usize, total.max(0) as usize, "script");
            core(job.check())
        },
    );
    api.section("Databases");
    api.getter(
        "Db",
        "examples",
        "The examples' names, in analysis order.",
        |d: &mut ScriptDb| -> Array {
            d.db()
                .names()
                .iter()
                .map(|n| Dynamic::from(n.clone()))
                .collect()
        },
    );
    api.getter(
        "Db",
        "vertex_count",
        "Vertices of every body.",
        |d: &mut ScriptDb| d.db().pca().vertex_count() as i64,
    );
    api.getter(
        "Db",
        "components",
        "Components kept (the length of a coordinate vector y).",
        |d: &mut ScriptDb| d.db().pca().kept() as i64,
    );
    api.getter(
        "Db",
        "energy",
        "Share of the variance the kept components hold.",
        |d: &mut ScriptDb| d.db().pca().selection().energy,
    );
    api.getter(
        "Db",
        "eigenvalues",
        "Every non-zero eigenvalue (m²), largest first.",
        |d: &mut ScriptDb| convert::float_array(d.db().pca().eigenvalues()),
    );
    api.getter(
        "Db",
        "sigma",
        "Standard deviation of each kept coordinate.",
        |d: &mut ScriptDb| -> Array {
            let p = d.db().pca();
            convert::float_array(
                &p.eigenvalues()[..p.kept()]
                    .iter()
                    .map(|l| l.max(0.0).sqrt())
                    .collect::<Vec<_>>(),
            )
        },
    );
    api.getter(
        "Db",
        "growth_threshold_mm",
        "Mean error (mm) above which a new body should be added, or () when unknown.",
        |d: &mut ScriptDb| {
            d.db()
                .growth_threshold_mm()
                .map_or(Dynamic::UNIT, Dynamic::from_float)
        },
    );
    api.func(
        "coords",
        ["db", "example: int | string"],
        "The coordinates y of an example, by index or name.",
        |d: &mut ScriptDb, which: Dynamic| -> ScriptResult<Array> {
            let db = d.db();
            let i = example_index(db, &which)?;
            Ok(convert::float_array(db.pca().example_coords(i)))
        },
    );
    api.func(
        "expansion",
        ["db", "model"],
        "How well the database explains a normalized model: `#{mean_mm, rms_mm, max_mm, regions, threshold_mm, should_grow, reason, coords}`, with the database's growth threshold.",
        |d: &mut ScriptDb, m: ScriptModel| expansion(d, &m, None),
    );
    api.func(
        "expansion",
        ["db", "model", "threshold_mm: number"],
        "`expansion` with a threshold in mm.",
        |d: &mut ScriptDb, m: ScriptModel, t: Dynamic| -> ScriptResult<Map> {
            let t = convert::num(&t, "expansion threshold_mm")?;
            expansion(d, &m, Some(t))
        },
    );
}

/// An example index from an int or a name.
pub fn example_index(db: &crate::io::db::Database, which: &Dynamic) -> ScriptResult<usize> {
    let n = db.names().len();
    if let Ok(i) = which.as_int() {
        return usize::try_from(i).ok().filter(|&i| i < n).ok_or_else(|| {
            invalid(
                "example",
                format!("index {i} is out of range"),
                format!("give 0 to {}", n.saturating_sub(1)),
            )
        });
    }
    let name = which.clone().into_string().map_err(|_| {
        invalid(
            "example",
            format!("is {}, not an index or a name", which.type_name()),
            "give an index or a name",
        )
    })?;
    db.names().iter().position(|x| *x == name).ok_or_else(|| {
        invalid(
            format!("example {name:?}"),
            "is not in this database",
            format!("examples: {}", db.names().join(", ")),
        )
    })
}
