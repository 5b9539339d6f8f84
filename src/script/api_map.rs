//! Mappings and synthesis: solve, the GA, synthesize, random draws, batch export.

use super::api_pipeline::example_index;
use super::context::Ctx;
use super::convert::{self, Opts, ScriptResult, core, invalid};
use super::registry::Api;
use super::types::{ScriptDb, ScriptModel};
use crate::mapping::artistic::Method;
use crate::mapping::constrained::{Request, Solution, SolveConfig};
use crate::mapping::ga::{self, GaConfig};
use crate::mapping::store::{GaRecord, Placement};
use crate::synth::{self, DrawConfig};
use rayon::prelude::*;
use rhai::{Array, Dynamic, Map};
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

/// `(name, a, b)` rows as `#{name: #{a_key: a, b_key: b}}`.
fn rows(r: &[(String, f64, f64)], a: &str, b: &str) -> Dynamic {
    let m: Map = r
        .iter()
        .map(|(n, x, y)| {
            let mut e = Map::new();
            e.insert(a.into(), Dynamic::from_float(*x));
            e.insert(b.into(), Dynamic::from_float(*y));
            (n.as_str().into(), Dynamic::from_map(e))
        })
        .collect();
    Dynamic::from_map(m)
}

fn placement_map(p: &Placement) -> Map {
    let mut m = Map::new();
    m.insert("y".into(), Dynamic::from_array(convert::float_array(&p.y)));
    let clamped: Array = p
        .clamped_annotations
        .iter()
        .map(|s| Dynamic::from(s.clone()))
        .collect();
    m.insert("clamped_annotations".into(), Dynamic::from_array(clamped));
    if let Some(s) = &p.solution {
        solution_into(s, &mut m);
    }
    m.insert(
        "why".into(),
        p.why.clone().map_or(Dynamic::UNIT, Dynamic::from),
    );
    m
}

fn solution_into(s: &Solution, m: &mut Map) {
    m.insert("targets".into(), rows(&s.targets, "target", "reached"));
    m.insert("pinned".into(), rows(&s.pinned, "before", "after"));
    m.insert(
        "measurements".into(),
        rows(&s.measurements, "before", "after"),
    );
    m.insert("converged".into(), Dynamic::from_bool(s.converged));
    m.insert("steps".into(), Dynamic::from_int(s.steps as i64));
    m.insert("target_error".into(), Dynamic::from_float(s.target_error()));
    m.insert("pinned_drift".into(), Dynamic::from_float(s.pinned_drift()));
    m.insert("at_bound".into(), Dynamic::from_bool(s.at_bound));
    m.insert("distance".into(), Dynamic::from_float(s.distance.0));
}

fn solve(c: &Ctx, db: &ScriptDb, params: &Map, opts: &Map) -> ScriptResult<Map> {
    c.check()?;
    let mut o = Opts::new(opts, "solve");
    let from = o.value("from").cloned();
    let method = o.string("method")?;
    let pins: Vec<String> = match o.value("pin") {
        None => Vec::new(),
        Some(v) if v.is_string() => vec![v.clone().into_string().unwrap_or_default()],
        Some(v) => v
            .clone()
            .into_array()
            .map_err(|_| {
                invalid(
                    "solve option \"pin\"",
                    "is neither a name nor an array of names",
                    "write pin: \"waist\" or pin: [\"waist\", \"hips\"]",
                )
            })?
            .into_iter()
            .map(|d| d.into_string().unwrap_or_default())
            .collect(),
    };
    let defaults = SolveConfig::default();
    let cfg = SolveConfig {
        bound: o.f64("bound")?.unwrap_or(defaults.bound),
        max_steps: o.usize("max_steps")?.unwrap_or(defaults.max_steps),
        tolerance_cm: o.f64("tolerance_cm")?.unwrap_or(defaults.tolerance_cm),
    };
    o.finish()?;
    let params = convert::params(params, "parameter")?;
    let synth = db.synth()?;
    let maps = db.maps()?;
    let space = synth.space();
    let method = match method.as_deref() {
        None => maps.artistic.as_ref().map_or(Method::Linear, |a| a.best()),
        Some("linear") => Method::Linear,
        Some("rbf") => Method::Rbf,
        Some("polynomial") => Method::Polynomial,
        Some(other) => {
            return Err(invalid(
                format!("solve method {other:?}"),
                "is unknown",
                "use \"linear\", \"rbf\" or \"polynomial\" (or leave it out: the best by leave-one-out)",
            ));
        }
    };
    let placement = match from {
        None => core(maps.coords(space, &params, &pins, method, &cfg))?,
        Some(y0) => {
            let y0 = y0.into_array().map_err(|_| {
                invalid(
                    "solve option \"from\"",
                    "is not an array",
                    "give coordinates y, e.g. db.coords(0)",
                )
            })?;
            let y0 = convert::floats(&y0, "solve option \"from\"")?;
            let req = Request {
                pinned: pins,
                targets: params,
            };
            let s = core(maps.constrained.solve(space, &y0, &req, &cfg))?;
            Placement {
                y: s.y.clone(),
                solution: Some(s),
                clamped_annotations: Vec::new(),
                why: None,
            }
        }
    };
    Ok(placement_map(&placement))
}

fn y_of(a: &Array, db: &ScriptDb, what: &str) -> ScriptResult<Vec<f64>> {
    let y = convert::floats(a, what)?;
    let k = db.db().pca().kept();
    if y.len() > k {
        return Err(invalid(
            what,
            format!("has {} coordinates; this database keeps {k}", y.len()),
            format!("give at most {k} (missing ones are 0)"),
        ));
    }
    Ok(y)
}

fn synthesize_y(c: &Ctx, db: &ScriptDb, y: &Array, name: &str) -> ScriptResult<ScriptModel> {
    c.check()?;
    let y = y_of(y, db, "synthesize_y coordinates")?;
    Ok(ScriptModel::new(core(db.synth()?.synthesize(&y, name))?))
}

fn synthesize(c: &Ctx, db: &ScriptDb, params: &Map, name: &str) -> ScriptResult<ScriptModel> {
    let p = solve(c, db, params, &Map::new())?;
    let y = p
        .get("y")
        .cloned()
        .map(|v| v.cast::<Array>())
        .unwrap_or_default();
    synthesize_y(c, db, &y, name)
}

fn sample(db: &ScriptDb, n: i64, seed: i64, opts: &Map) -> ScriptResult<Array> {
    let mut o = Opts::new(opts, "sample");
    let d = DrawConfig::default();
    let cfg = DrawConfig {
        truncate: o.f64("truncate")?.unwrap_or(d.truncate),
        min_distance: o.f64("min_distance")?.unwrap_or(d.min_distance),
        seed: seed as u64,
    };
    o.finish()?;
    let n = usize::try_from(n)
        .map_err(|_| invalid("sample", format!("count {n}"), "give a count >= 0"))?;
    let synth = db.synth()?;
    let ys = core(synth::draw(synth.space().sigma(), n, &cfg))?;
    Ok(ys
        .iter()
        .map(|y| Dynamic::from_array(convert::float_array(y)))
        .collect())
}

fn map_ga(c: &Ctx, db: &mut ScriptDb, name: &str, opts: &Map) -> ScriptResult<Map> {
    let mut o = Opts::new(opts, "map_ga");
    let d = GaConfig::default();
    let example = o.value("example").cloned().unwrap_or(Dynamic::from_int(0));
    let others = match o.value("others") {
        None => d.others.clone(),
        Some(v) => v
            .clone()
            .into_array()
            .ok()
            .and_then(|a| {
                a.into_iter()
                    .map(|x| x.into_string().ok())
                    .collect::<Option<Vec<_>>>()
            })
            .ok_or_else(|| {
                invalid(
                    "map_ga option \"others\"",
                    "is not an array of names",
                    "give measurement names, e.g. [\"waist\"]",
                )
            })?,
    };
    let cfg = GaConfig {
        population: o.usize("population")?.unwrap_or(d.population),
        crossovers: o.usize("crossovers")?.unwrap_or(d.crossovers),
        randoms: o.usize("randoms")?.unwrap_or(d.randoms),
        mutation: o.f64("mutation")?.unwrap_or(d.mutation),
        iterations: o.usize("iterations")?.unwrap_or(d.iterations),
        target_factor: o.f64("target_factor")?.unwrap_or(d.target_factor),
        seed: o.usize("seed")?.map_or(d.seed, |s| s as u64),
        others,
    };
    o.finish()?;
    let i = example_index(db.db(), &example)?;
    let y = db.db().pca().example_coords(i).to_vec();
    let synth = db.synth()?;
    let r = core(ga::run(synth.space(), &y, name, &cfg, &c.job()))?;
    let mut maps = (*db.maps()?).clone();
    maps.ga.insert(name.to_string(), GaRecord::from(&r));
    db.set_maps(maps);
    let mut m = convert::to_script(&r).cast::<Map>();
    m.insert(
        "measurements".into(),
        rows(&r.measurements, "example", "best"),
    );
    m.insert("crosstalk_cm".into(), Dynamic::from_float(r.crosstalk_cm()));
    m.insert("example".into(), Dynamic::from(db.db().names()[i].clone()));
    Ok(m)
}

fn batch_export(
    c: &Ctx,
    db: &ScriptDb,
    ys: &Array,
    folder: &str,
    opts: &Map,
) -> ScriptResult<Array> {
    let mut o = Opts::new(opts, "batch_export");
    let format = o.string("format")?.unwrap_or_else(|| "glb".into());
    let prefix = o.string("prefix")?.unwrap_or_else(|| "body".into());
    let images = match o.string("images")? {
        Some(n) => core(crate::io::glb::ImagePolicy::parse(
            &n,
            "batch_export option \"images\"",
        ))?,
        None => crate::io::glb::ImagePolicy::Copy,
    };
    o.finish()?;
    let dir = c.path(folder)?;
    core(std::fs::create_dir_all(&dir).map_err(|e| crate::Error::io(&dir, e)))?;
    let ys: Vec<Vec<f64>> = ys
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let a = v.clone().into_array().map_err(|_| {
                invalid(
                    format!("batch_export element {i}"),
                    "is not an array",
                    "give an array of coordinate arrays (from sample)",
                )
            })?;
            y_of(&a, db, &format!("batch_export element {i}"))
        })
        .collect::<ScriptResult<_>>()?;
    let synth = db.synth()?;
    let w = ys.len().max(1).to_string().len().max(4);
    let job = c.job();
    let done = AtomicUsize::new(0);
    let paths: Vec<std::path::PathBuf> = (0..ys.len())
        .map(|i| dir.join(format!("{prefix}_{i:0w$}.{format}")))
        .collect();
    core(
        paths
            .first()
            .map_or(Ok(()), |p| crate::io::format_of(p).map(|_| ())),
    )?;
    core(
        ys.par_iter()
            .zip(&paths)
            .try_for_each(|(y, p)| -> crate::Result<()> {
                job.check()?;
                let name = crate::io::model_name(p);
                crate::io::save_with(&synth.synthesize(y, &name)?, p, images)?;
                let n = done.fetch_add(1, Ordering::Relaxed) + 1;
                job.progress(n, ys.len(), format!("exported {name}"));
                Ok(())
            }),
    )?;
    let base = c.jail.base().to_path_buf();
    Ok(paths
        .iter()
        .map(|p| Dynamic::from(p.strip_prefix(&base).unwrap_or(p).display().to_string()))
        .collect())
}

/// Registers the mapping and synthesis functions.
pub fn register(api: &mut Api, ctx: &Arc<Ctx>) {
    api.section("Mapping and synthesis");
    let c = ctx.clone();
    api.func(
        "solve",
        ["db", "params"],
        "The constrained mapping: coordinates for measurements in cm (`stature`, `waist`, ...) and annotations (`weight`, `muscle`, ...); the other measurements follow the data (the least unusual body that meets the request). Returns `#{y, targets, pinned, measurements, converged, steps, target_error, pinned_drift, at_bound, distance, clamped_annotations, why}` (`why`: what was missed and what would meet it, when not converged).",
        move |d: &mut ScriptDb, p: Map| solve(&c, d, &p, &Map::new()),
    );
    let c = ctx.clone();
    api.func(
        "solve",
        ["db", "params", "options"],
        "`solve` with options: `pin` (a measurement name or an array of them, held at the starting body's values), `from` (start coordinates, measurements only), `method` (\"linear\", \"rbf\" or \"polynomial\" for annotations; default: the one with the smallest leave-one-out error), `bound` (plausibility bound in standard deviations on the Mahalanobis distance, 3), `max_steps` (60), `tolerance_cm` (0.02).",
        move |d: &mut ScriptDb, p: Map, o: Map| solve(&c, d, &p, &o),
    );
    api.getter(
        "Db",
        "parameters",
        "The names `solve` and `synthesize` take: the measurements, then the examples' annotations (when annotated).",
        |d: &mut ScriptDb| -> Array { d.maps().map(|m| m.parameter_names().into_iter().map(Dynamic::from).collect()).unwrap_or_default() },
    );
    let c = ctx.clone();
    api.func(
        "map_ga",
        ["db", "measurement", "options"],
        "The thesis's genetic algorithm for one measurement, from one example (stored in the database's mappings). Options: `example` (index or name, 0), `population` (1000), `crossovers` (100), `randoms` (100), `mutation` (0.5), `iterations` (100), `target_factor` (1.2), `seed` (7), `others`. Returns `#{parameter, start, target, best_fitness, seconds, weights, coords, measurements, crosstalk_cm, example}`.",
        move |d: &mut ScriptDb, name: &str, o: Map| map_ga(&c, d, name, &o),
    );
    let c = ctx.clone();
    api.func(
        "synthesize",
        ["db", "params"],
        "A rigged body (the reference's skin and clips) for intuitive parameters, as `solve` places them, named \"body\".",
        move |d: ScriptDb, p: Map| synthesize(&c, &d, &p, "body"),
    );
    let c = ctx.clone();
    api.func(
        "synthesize",
        ["db", "params", "name"],
        "`synthesize` with a model name.",
        move |d: ScriptDb, p: Map, n: &str| synthesize(&c, &d, &p, n),
    );
    let c = ctx.clone();
    api.func(
        "synthesize_y",
        ["db", "y"],
        "A rigged body at coordinates y (missing trailing coordinates are 0), named \"body\".",
        move |d: ScriptDb, y: Array| synthesize_y(&c, &d, &y, "body"),
    );
    let c = ctx.clone();
    api.func(
        "synthesize_y",
        ["db", "y", "name"],
        "`synthesize_y` with a model name.",
        move |d: ScriptDb, y: Array, n: &str| synthesize_y(&c, &d, &y, n),
    );
    api.func(
        "sample",
        ["db", "n", "seed"],
        "`n` random coordinate vectors, each y_i ~ N(0, sigma_i²) truncated at 2.5 sigma; the same seed gives the same draws.",
        |d: ScriptDb, n: i64, seed: i64| sample(&d, n, seed, &Map::new()),
    );
    api.func(
        "sample",
        ["db", "n", "seed", "options"],
        "`sample` with options `truncate` (sigma, 2.5) and `min_distance` (whitened distance between draws, 0).",
        |d: ScriptDb, n: i64, seed: i64, o: Map| sample(&d, n, seed, &o),
    );
    api.func(
        "measure_y",
        ["db", "y"],
        "The measurements of the body at coordinates y (cm, kg, L), without building a model.",
        |d: ScriptDb, y: Array| -> ScriptResult<Map> {
            let y = y_of(&y, &d, "measure_y coordinates")?;
            let synth = d.synth()?;
            Ok(convert::number_map(&crate::pipeline::measurement_map(
                &synth, &y,
            )))
        },
    );
    let c = ctx.clone();
    api.func(
        "shape_space",
        ["db"],
        "The whole space as one rigged model: the mean body with one morph target per component (weight 1 = one standard deviation).",
        move |d: ScriptDb| -> ScriptResult<ScriptModel> {
            c.check()?;
            Ok(ScriptModel::new(core(d.synth()?.shape_space_model("shape_space"))?))
        },
    );
    let c = ctx.clone();
    api.func(
        "batch_export",
        ["db", "ys", "folder", "options"],
        "Synthesizes and writes one body per coordinate vector, in parallel, as `folder/body_0000.glb` ... (the folder is created); returns the paths. Options: `format` (\"glb\", \"obj\", \"x3d\"), `prefix` (\"body\"), `images` (a textured body's external images: \"copy\" beside the files, the default, \"embed\" in the GLB, or \"reference\" by the URI they came with; as the CLI's `--images`).",
        move |d: ScriptDb, ys: Array, folder: &str, o: Map| batch_export(&c, &d, &ys, folder, &o),
    );
    let c = ctx.clone();
    api.func(
        "batch_export",
        ["db", "ys", "folder"],
        "`batch_export` as GLB.",
        move |d: ScriptDb, ys: Array, folder: &str| batch_export(&c, &d, &ys, folder, &Map::new()),
    );
}
