//! Files: models, databases, folders, text.

use super::context::Ctx;
use super::convert::{ScriptResult, core, invalid};
use super::registry::Api;
use super::types::{ScriptDb, ScriptModel};
use crate::io::{self, db::Database};
use rhai::{Array, Dynamic};
use std::sync::Arc;

/// Registers the file functions.
pub fn register(api: &mut Api, ctx: &Arc<Ctx>) {
    api.section("Files");
    let c = ctx.clone();
    api.func(
        "load",
        ["path"],
        "Loads a model (OBJ, GLB or glTF) and its `NAME.landmarks.json` sidecar when present.",
        move |path: &str| -> ScriptResult<ScriptModel> {
            c.check()?;
            Ok(ScriptModel::new(c.load(&c.path(path)?)?))
        },
    );
    let c = ctx.clone();
    api.func(
        "load_reference",
        ["path"],
        "Loads the rigged reference (GLB with skin) and checks it has a rig and landmarks, as `normalize` needs.",
        move |path: &str| -> ScriptResult<ScriptModel> {
            let p = c.path(path)?;
            let m = c.load(&p)?;
            core(m.require_rig().map_err(|e| e.in_file(&p)).map(|_| ()))?;
            core(m.require_landmarks().map_err(|e| e.in_file(&p)).map(|_| ()))?;
            Ok(ScriptModel::new(m))
        },
    );
    let c = ctx.clone();
    api.func(
        "load_all",
        ["folder"],
        "Loads every OBJ, GLB and glTF model in a folder, sorted by file name.",
        move |folder: &str| -> ScriptResult<Array> {
            let mut out = Array::new();
            for p in list(&c, folder, &["obj", "glb", "gltf"])? {
                c.check()?;
                out.push(Dynamic::from(ScriptModel::new(c.load(&p)?)));
            }
            Ok(out)
        },
    );
    let c = ctx.clone();
    api.func(
        "files",
        ["folder", "extension"],
        "The paths of the files in a folder ending in `.extension`, sorted (for example `files(\"samples\", \"obj\")`).",
        move |folder: &str, ext: &str| -> ScriptResult<Array> {
            let base = c.jail.base().to_path_buf();
            Ok(list(&c, folder, &[ext.trim_start_matches('.')])?
                .into_iter()
                .map(|p| {
                    let shown = p.strip_prefix(&base).unwrap_or(&p).display().to_string();
                    Dynamic::from(shown)
                })
                .collect())
        },
    );
    // `export` is a Rhai keyword (module exports): disabled, and `export(model, path)` is
    // parsed as custom syntax instead, so scripts can use the name the pipeline documents.
    let c = ctx.clone();
    let e = api.engine();
    e.disable_symbol("export");
    let syntax = e.register_custom_syntax(
        ["export", "(", "$expr$", ",", "$expr$", ")"],
        false,
        move |cx, inputs| {
            let m = cx.eval_expression_tree(&inputs[0])?;
            let p = cx.eval_expression_tree(&inputs[1])?;
            let what = m.type_name();
            let m = m.try_cast::<ScriptModel>().ok_or_else(|| {
                invalid(
                    "export",
                    format!("the first argument is {what}, not a Model"),
                    "call export(model, \"out/body.glb\")",
                )
            })?;
            let p = p.into_string().map_err(|t| {
                invalid(
                    "export",
                    format!("the path is {t}, not a string"),
                    "give the path as a string",
                )
            })?;
            c.check()?;
            core(io::save(&m.model, c.path(&p)?))?;
            Ok(Dynamic::UNIT)
        },
    );
    debug_assert!(syntax.is_ok(), "export syntax registers");
    api.record(
        "export",
        "export(model: Model, path: string)",
        "Writes a model by extension (.obj, .glb, .x3d), atomically, with its landmarks sidecar. (`export` is syntax here, so call it as a function, not as a method.)",
    );
    let c = ctx.clone();
    api.func(
        "load_db",
        ["path"],
        "Reads and verifies a database file written by `populace analyze` or `db.save`.",
        move |path: &str| -> ScriptResult<ScriptDb> {
            Ok(ScriptDb::new(core(Database::load(c.path(path)?))?))
        },
    );
    let c = ctx.clone();
    api.func(
        "save",
        ["db", "path"],
        "Writes the database atomically, with its mappings (learned or GA) so they are not learned again.",
        move |db: &mut ScriptDb, path: &str| -> ScriptResult<()> {
            let p = c.path(path)?;
            core(db.for_saving().save(p))
        },
    );
    let c = ctx.clone();
    api.func(
        "write_text",
        ["path", "text"],
        "Writes a text file (CSV, JSON, a report) atomically.",
        move |path: &str, text: &str| -> ScriptResult<()> {
            core(io::write_atomic(&c.path(path)?, text.as_bytes()))
        },
    );
    let c = ctx.clone();
    api.func(
        "read_text",
        ["path"],
        "Reads a UTF-8 text file (at most 64 MiB).",
        move |path: &str| -> ScriptResult<String> {
            let p = c.path(path)?;
            let bytes = core(io::read_bounded(&p, 64 << 20))?;
            String::from_utf8(bytes).map_err(|_| {
                invalid(
                    p.display().to_string(),
                    "is not UTF-8 text",
                    "read text files only",
                )
            })
        },
    );
    let c = ctx.clone();
    api.func(
        "exists",
        ["path"],
        "True when the file or folder exists (false outside the allowed folders).",
        move |path: &str| c.path(path).is_ok_and(|p| p.exists()),
    );
    let c = ctx.clone();
    api.func(
        "mkdir",
        ["path"],
        "Creates a folder and its parents (no error when it exists).",
        move |path: &str| -> ScriptResult<()> {
            let p = c.path(path)?;
            std::fs::create_dir_all(&p)
                .map_err(|e| super::convert::core_error(crate::Error::io(&p, e)))
        },
    );
}

/// Files in `folder` (inside the jail) with one of `exts`, sorted.
fn list(c: &Ctx, folder: &str, exts: &[&str]) -> ScriptResult<Vec<std::path::PathBuf>> {
    let dir = c.path(folder)?;
    let rd = std::fs::read_dir(&dir)
        .map_err(|e| super::convert::core_error(crate::Error::io(&dir, e)))?;
    let mut out: Vec<_> = rd
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file())
        .filter(|p| {
            p.extension()
                .and_then(|e| e.to_str())
                .is_some_and(|e| exts.iter().any(|x| x.eq_ignore_ascii_case(e)))
        })
        .collect();
    out.sort();
    Ok(out)
}
