//! The script's own types: `Model` and `Db`. Rhai clones values on assignment, so both hold
//! their data behind an `Arc`: a copy is a reference count, not a mesh.

use super::convert::{ScriptResult, core};
use super::registry::Api;
use crate::io::db::Database;
use crate::mapping::store::Mappings;
use crate::model::Model;
use crate::synth::Synthesizer;
use std::sync::{Arc, OnceLock};

/// A model in a script: the model, and the reference it was normalized to when a script
/// normalized it (so `analyze` can find the reference by itself).
#[derive(Debug, Clone)]
pub struct ScriptModel {
    /// The model.
    pub model: Arc<Model>,
    /// The reference of a model that `normalize` made.
    pub reference: Option<Arc<Model>>,
}

impl ScriptModel {
    /// A model with no known reference.
    pub fn new(model: Model) -> Self {
        ScriptModel {
            model: Arc::new(model),
            reference: None,
        }
    }
}

impl std::fmt::Display for ScriptModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let m = &self.model;
        write!(
            f,
            "Model {:?} ({} vertices, {} triangles{}{})",
            m.name,
            m.mesh.vertex_count(),
            m.mesh.triangle_count(),
            m.rig.as_ref().map_or(String::new(), |r| format!(
                ", {} bones",
                r.skeleton.bones().len()
            )),
            m.landmarks.as_ref().map_or(String::new(), |l| format!(
                ", {} landmarks",
                l.landmarks.len()
            )),
        )
    }
}

/// A database in a script, with its synthesizer and mappings made once, when first needed.
#[derive(Debug, Clone)]
pub struct ScriptDb(Arc<DbState>);

#[derive(Debug, Clone)]
struct DbState {
    db: Database,
    synth: OnceLock<Arc<Synthesizer>>,
    maps: OnceLock<Arc<Mappings>>,
}

impl ScriptDb {
    /// Wraps a database.
    pub fn new(db: Database) -> Self {
        ScriptDb(Arc::new(DbState {
            db,
            synth: OnceLock::new(),
            maps: OnceLock::new(),
        }))
    }

    /// The database.
    pub fn db(&self) -> &Database {
        &self.0.db
    }

    /// The synthesizer (made on first use).
    ///
    /// # Errors
    /// As [`crate::pipeline::synthesizer`].
    pub fn synth(&self) -> ScriptResult<Arc<Synthesizer>> {
        if let Some(s) = self.0.synth.get() {
            return Ok(s.clone());
        }
        let s = Arc::new(core(crate::pipeline::synthesizer(&self.0.db))?);
        Ok(self.0.synth.get_or_init(|| s).clone())
    }

    /// The mappings: stored in the database, or learned on first use.
    ///
    /// # Errors
    /// As [`Mappings::of`].
    pub fn maps(&self) -> ScriptResult<Arc<Mappings>> {
        if let Some(m) = self.0.maps.get() {
            return Ok(m.clone());
        }
        let m = Arc::new(core(Mappings::of(&self.0.db))?);
        Ok(self.0.maps.get_or_init(|| m).clone())
    }

    /// Replaces the mappings (stored into the database, which is copied only when another
    /// script variable shares it).
    pub fn set_maps(&mut self, maps: Mappings) {
        let st = Arc::make_mut(&mut self.0);
        maps.store(&mut st.db);
        st.maps = OnceLock::from(Arc::new(maps));
    }

    /// The database with the mappings stored in it when they were learned, so a saved file
    /// does not learn them again.
    pub fn for_saving(&mut self) -> &Database {
        if let Some(m) = self.0.maps.get().cloned() {
            let st = Arc::make_mut(&mut self.0);
            m.store(&mut st.db);
        }
        &self.0.db
    }
}

impl std::fmt::Display for ScriptDb {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let p = self.0.db.pca();
        write!(
            f,
            "Db ({} examples, {} vertices, {} components kept, {:.2}% of the variance)",
            p.example_count(),
            p.vertex_count(),
            p.kept(),
            100.0 * p.selection().energy
        )
    }
}

/// Registers the types and their printing.
pub fn register(api: &mut Api) {
    let e = api.engine();
    e.register_type_with_name::<ScriptModel>("Model")
        .register_type_with_name::<ScriptDb>("Db")
        .register_fn("to_string", |m: &mut ScriptModel| m.to_string())
        .register_fn("to_debug", |m: &mut ScriptModel| m.to_string())
        .register_fn("to_string", |d: &mut ScriptDb| d.to_string())
        .register_fn("to_debug", |d: &mut ScriptDb| d.to_string());
}
