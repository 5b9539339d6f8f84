//! Model properties, measuring and posing.

use super::context::Ctx;
use super::convert::{self, ScriptResult, core};
use super::registry::Api;
use super::types::ScriptModel;
use crate::measure;
use rhai::{Array, Dynamic, Map};
use std::sync::Arc;

/// A model's measurements as name -> value (cm, kg, L); values that cannot be measured on it
/// (a landmark or contour missing) are left out.
pub fn measurements(m: &ScriptModel) -> ScriptResult<Map> {
    let ms = core(measure::measure_model(&m.model, &measure::standard()))?;
    let map: std::collections::BTreeMap<String, f64> = ms
        .to_map()
        .into_iter()
        .filter(|(_, v)| v.is_finite())
        .collect();
    Ok(convert::number_map(&map))
}

/// Registers model properties and functions.
pub fn register(api: &mut Api, ctx: &Arc<Ctx>) {
    api.section("Models");
    api.getter(
        "Model",
        "name",
        "The model's name (used for file names and sheet labels).",
        |m: &mut ScriptModel| m.model.name.clone(),
    );
    api.func(
        "rename",
        ["model", "name"],
        "The same model under another name (the mesh is shared, not copied).",
        |m: &mut ScriptModel, name: &str| {
            let mut c = (*m.model).clone();
            c.name = name.to_string();
            ScriptModel {
                model: Arc::new(c),
                reference: m.reference.clone(),
            }
        },
    );
    api.getter(
        "Model",
        "vertex_count",
        "Number of vertices.",
        |m: &mut ScriptModel| m.model.mesh.vertex_count() as i64,
    );
    api.getter(
        "Model",
        "triangle_count",
        "Number of triangles.",
        |m: &mut ScriptModel| m.model.mesh.triangle_count() as i64,
    );
    api.getter(
        "Model",
        "bounds",
        "Axis-aligned bounds in metres: `#{min: [x, y, z], max: [x, y, z], size: [x, y, z]}`.",
        |m: &mut ScriptModel| {
            let b = m.model.mesh.bounds();
            let mut map = Map::new();
            map.insert("min".into(), convert::point(&b.min));
            map.insert("max".into(), convert::point(&b.max));
            map.insert("size".into(), convert::point(&(b.max - b.min)));
            map
        },
    );
    api.getter(
        "Model",
        "landmarks",
        "Landmark positions by name, `#{head_top: [x, y, z], ...}` (empty without landmarks).",
        |m: &mut ScriptModel| {
            let mut map = Map::new();
            if let Some(l) = &m.model.landmarks {
                for (name, p) in l.resolve(&m.model.mesh.positions) {
                    map.insert(name.into(), convert::point(&p));
                }
            }
            map
        },
    );
    api.getter(
        "Model",
        "annotations",
        "The model's annotations (`weight`, `muscle`, ...) from its landmarks file.",
        |m: &mut ScriptModel| {
            m.model
                .landmarks
                .as_ref()
                .map(|l| convert::number_map(&l.annotations))
                .unwrap_or_default()
        },
    );
    api.getter(
        "Model",
        "measurements",
        "The standard measurements (as `measure(model)`), `#{}` when it has no landmarks.",
        |m: &mut ScriptModel| measurements(m).unwrap_or_default(),
    );
    api.getter(
        "Model",
        "rigged",
        "True when it has a skeleton and skin.",
        |m: &mut ScriptModel| m.model.rig.is_some(),
    );
    api.getter(
        "Model",
        "bones",
        "The bone names, parents first.",
        |m: &mut ScriptModel| -> Array {
            m.model
                .rig
                .iter()
                .flat_map(|r| {
                    r.skeleton
                        .bones()
                        .iter()
                        .map(|b| Dynamic::from(b.name.clone()))
                })
                .collect()
        },
    );
    api.getter(
        "Model",
        "clips",
        "The animation clip names.",
        |m: &mut ScriptModel| -> Array {
            m.model
                .clips
                .iter()
                .map(|c| Dynamic::from(c.name.clone()))
                .collect()
        },
    );
    api.func(
        "measure",
        ["model"],
        "Stature, limb lengths, tape-measure girths (cm), volume (L), mass (kg) and BMI of a model with landmarks. Fails when it has none.",
        |m: ScriptModel| measurements(&m),
    );
    let c = ctx.clone();
    api.func(
        "pose",
        ["model", "clip", "time: number"],
        "The model deformed by its clip `clip` at `time` seconds (a static mesh with the same landmarks; no rig).",
        move |m: ScriptModel, clip: &str, time: Dynamic| -> ScriptResult<ScriptModel> {
            let time = convert::num(&time, "pose time")?;
            c.check()?;
            let mesh = core(m.model.animated_mesh(clip, time))?;
            let mut out = crate::model::Model::new(m.model.name.clone(), mesh);
            out.landmarks = m.model.landmarks.clone();
            Ok(ScriptModel::new(out))
        },
    );
    let c = ctx.clone();
    api.func(
        "rig",
        ["reference", "body"],
        "The body (a model with the reference's vertices in the same order, at its rest pose: a MakeHuman export, a morph of the base mesh) rigged like the rigged reference: its skeleton placed at the body's joints by the joint regressor, the reference's skin, clips and landmarks. Fails for a body of another topology (normalize it first).",
        move |r: ScriptModel, body: ScriptModel| -> ScriptResult<ScriptModel> {
            c.check()?;
            let rigger = core(crate::synth::Rigger::new((*r.model).clone()))?;
            let rigged = core(rigger.rig_model(&body.model))?;
            Ok(ScriptModel {
                model: Arc::new(rigged.model),
                reference: Some(r.model.clone()),
            })
        },
    );
}
