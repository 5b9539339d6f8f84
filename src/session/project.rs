//! Opening a project: a folder of models, or a database file.
//!
//! A folder holds the rigged reference (`reference.glb`, or the one `--reference` names), the
//! examples (every other `.obj` / `.glb` beside it, or in `examples/` when there are none), and
//! what populace wrote there earlier: `normalized/NAME.glb` with `normalized/report.json` (as
//! `populace normalize --out DIR/normalized` writes them) and the database (`populace.safetensors`,
//! or the only `.safetensors` file). Outputs go back to the same places.

use super::{Example, ExampleStatus, Fit, Session, Space, body};
use crate::error::{Error, Location, Result};
use crate::fit::report::{DistanceStats, FitReport};
use crate::io::{self, db::Database};
use crate::job::Job;
use crate::mapping::store::Mappings;
use crate::model::Model;
use crate::pca::PcaModel;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The database file a folder's session saves to.
pub const DB_FILE: &str = "populace.safetensors";
/// The reference a folder is expected to hold.
pub const REFERENCE_FILE: &str = "reference.glb";
/// Where normalized models are written and read back.
pub const NORMALIZED_DIR: &str = "normalized";
/// Where exported bodies go.
pub const EXPORT_DIR: &str = "export";
/// Where batches go.
pub const BATCH_DIR: &str = "batch";

/// Builds the derived parts of a database: synthesizer, mappings (stored or learned) and the
/// parameter sliders.
///
/// # Errors
/// As [`crate::pipeline::synthesizer`] and [`Mappings::of`].
///
/// # Performance
/// The joint regressor, the measurer and, without stored mappings, the constrained mapping's
/// Jacobian (k + 1 measurements) and the examples' measurements (N): a few hundred ms for the
/// 13k-vertex MakeHuman database. Run it off the UI thread.
pub fn space_of(db: Database, full: Option<PcaModel>) -> Result<Space> {
    let synth = crate::pipeline::synthesizer(&db)?;
    let mappings = Mappings::of(&db)?;
    let mut sp = Space {
        db: Arc::new(db),
        full: full.map(Arc::new),
        synth: Arc::new(synth),
        mappings: Arc::new(mappings),
        params: Vec::new(),
    };
    sp.params = body::params(&sp.db, &sp);
    Ok(sp)
}

fn model_files(dir: &Path) -> Result<Vec<PathBuf>> {
    let rd = std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))?;
    let mut v: Vec<PathBuf> = rd
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file())
        .filter(|p| {
            let ext = p.extension().and_then(|e| e.to_str()).unwrap_or("");
            ext.eq_ignore_ascii_case("obj") || ext.eq_ignore_ascii_case("glb")
        })
        .collect();
    v.sort();
    Ok(v)
}

/// A fit report as `populace normalize` writes it to `report.json` (the fields the panels show).
fn report_from_json(v: &Value) -> FitReport {
    let f = |p: &str| v.pointer(p).and_then(Value::as_f64).unwrap_or(f64::NAN);
    let list = |p: &str| -> Vec<f64> {
        v.pointer(p)
            .and_then(Value::as_array)
            .map(|a| a.iter().filter_map(Value::as_f64).collect())
            .unwrap_or_default()
    };
    let stats = |p: &str| DistanceStats {
        mean_mm: f(&format!("{p}/mean_mm")),
        p95_mm: f(&format!("{p}/p95_mm")),
        max_mm: f(&format!("{p}/max_mm")),
    };
    FitReport {
        name: v["name"].as_str().unwrap_or_default().to_string(),
        landmark_rms_mm: f("/landmark_rms_mm"),
        to_example: stats("/to_example"),
        from_example: stats("/from_example"),
        skeleton_errors_mm: list("/skeleton_errors_mm"),
        mesh_errors: list("/mesh_errors"),
        mesh_iterations: v["mesh_iterations"].as_u64().unwrap_or(0) as usize,
        pose_surface_rms_mm: f("/pose_surface_rms_mm"),
        pose: serde_json::from_value(v["pose"].clone()).unwrap_or_default(),
        settings: serde_json::from_value(v["settings"].clone()).unwrap_or_default(),
        ..FitReport::default()
    }
}

/// Reads `normalized/report.json`: reports by example name and failures by example name.
fn read_reports(dir: &Path) -> (Vec<FitReport>, Vec<(String, String)>) {
    let path = dir.join("report.json");
    let Ok(text) = std::fs::read_to_string(&path) else {
        return (Vec::new(), Vec::new());
    };
    let Ok(v) = serde_json::from_str::<Value>(&text) else {
        return (Vec::new(), Vec::new());
    };
    let reports = v["examples"]
        .as_array()
        .map(|a| a.iter().map(report_from_json).collect())
        .unwrap_or_default();
    let failures = v["failures"]
        .as_array()
        .map(|a| {
            a.iter()
                .map(|f| {
                    let ex = f["example"].as_str().unwrap_or_default();
                    (
                        io::model_name(Path::new(ex)),
                        f["error"].as_str().unwrap_or_default().to_string(),
                    )
                })
                .collect()
        })
        .unwrap_or_default();
    (reports, failures)
}

impl Session {
    /// Opens `path`: a database file (`.safetensors`), or a folder (see the module docs);
    /// `reference` overrides the folder's reference.
    ///
    /// Examples that fail to load are listed as failed with the reason, not refused.
    ///
    /// # Errors
    /// [`Error::Io`] for a missing path; the database's load errors; a reference that does not
    /// load or has no rig or landmarks (naming the file).
    ///
    /// # Performance
    /// Loads every model and the database, and builds the synthesizer and mappings
    /// ([`space_of`]); about a second for the MakeHuman set.
    pub fn open(path: &Path, reference: Option<&Path>, job: &Job) -> Result<Session> {
        let meta = std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
        if meta.is_file() {
            return Self::open_database(path, reference, job);
        }
        let mut s = Session::empty(path);
        let ref_path = reference
            .map(Path::to_path_buf)
            .unwrap_or_else(|| path.join(REFERENCE_FILE));
        if ref_path.exists() {
            s.load_reference(&ref_path)?;
        } else if reference.is_some() {
            return Err(Error::io(
                &ref_path,
                std::io::Error::from(std::io::ErrorKind::NotFound),
            ));
        }
        let mut files: Vec<PathBuf> = model_files(path)?
            .into_iter()
            .filter(|p| *p != ref_path && !io::model_name(p).starts_with("reference"))
            .collect();
        if files.is_empty() && path.join("examples").is_dir() {
            files = model_files(&path.join("examples"))?;
        }
        let total = files.len();
        for (i, f) in files.iter().enumerate() {
            job.check()?;
            job.progress(i, total, format!("loading {}", f.display()));
            let name = io::model_name(f);
            let (model, status) = match io::load(f) {
                Ok(m) => (Some(Arc::new(m)), ExampleStatus::Pending),
                Err(e) => (None, ExampleStatus::Failed(e.to_string())),
            };
            s.examples.push(Example {
                name,
                path: f.clone(),
                model,
                status,
            });
        }
        s.read_normalized()?;
        let db = [path.join(DB_FILE)]
            .into_iter()
            .find(|p| p.exists())
            .or_else(|| only_database(path));
        if let Some(db) = db {
            job.progress(total, total, format!("loading {}", db.display()));
            let space = space_of(Database::load(&db)?, None)?;
            s.install_space(space);
            s.db_path = db.clone();
            s.db_saved = true;
            s.info(format!("opened database {}", s.show(&db)));
        }
        s.info(format!(
            "opened {}: {} examples, {} normalized",
            path.file_name().map_or_else(
                || path.display().to_string(),
                |n| n.to_string_lossy().into_owned()
            ),
            s.examples.len(),
            s.examples.iter().filter(|e| e.fit().is_some()).count()
        ));
        Ok(s)
    }

    fn open_database(path: &Path, reference: Option<&Path>, job: &Job) -> Result<Session> {
        let dir = path
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        let mut s = Session::empty(dir);
        job.progress(0, 1, format!("loading {}", path.display()));
        let db = Database::load(path)?;
        match reference {
            Some(r) => s.load_reference(r)?,
            None => s.reference = Some((None, Arc::new(db.reference().clone()))),
        }
        s.install_space(space_of(db, None)?);
        s.db_path = path.to_path_buf();
        s.db_saved = true;
        s.info(format!("opened database {}", s.show(path)));
        Ok(s)
    }

    /// Loads the rigged reference.
    fn load_reference(&mut self, path: &Path) -> Result<()> {
        let m = io::load(path)?;
        m.require_rig().map_err(|e| e.in_file(path))?;
        m.require_landmarks().map_err(|e| e.in_file(path))?;
        self.reference = Some((Some(path.to_path_buf()), Arc::new(m)));
        Ok(())
    }

    /// Marks examples normalized in an earlier run (`normalized/NAME.glb` in the reference's
    /// topology) with their reports.
    fn read_normalized(&mut self) -> Result<()> {
        let dir = self.dir.join(NORMALIZED_DIR);
        if !dir.is_dir() {
            return Ok(());
        }
        let (reports, failures) = read_reports(&dir);
        let vertices = self.reference.as_ref().map(|(_, r)| r.mesh.vertex_count());
        // Bodies made otherwise than the workstation normalizes are said, so that a database
        // does not silently mix two normalizations.
        let ours = crate::fit::report::FitSettings::of(&Session::fit_config());
        let mut other = Vec::new();
        for e in &mut self.examples {
            if let Some((_, why)) = failures.iter().find(|(n, _)| *n == e.name) {
                e.status = ExampleStatus::Failed(why.clone());
            }
            let p = dir.join(format!("{}.glb", e.name));
            if !p.exists() {
                continue;
            }
            match io::load(&p) {
                Ok(m) if Some(m.mesh.vertex_count()) == vertices => {
                    let report = reports
                        .iter()
                        .find(|r| r.name == e.name)
                        .cloned()
                        .unwrap_or_else(|| FitReport {
                            name: e.name.clone(),
                            ..FitReport::default()
                        });
                    if report.settings != ours {
                        other.push((e.name.clone(), report.settings.to_string()));
                    }
                    e.status = ExampleStatus::Normalized(Arc::new(Fit {
                        model: m,
                        fitted: None,
                        report,
                    }));
                }
                Ok(m) => {
                    e.status = ExampleStatus::Failed(
                        Error::format(
                            &p,
                            Location::File,
                            format!(
                                "has {} vertices, the reference {}",
                                m.mesh.vertex_count(),
                                vertices.unwrap_or(0)
                            ),
                            "normalize the example again (key n)",
                        )
                        .to_string(),
                    )
                }
                Err(err) => e.status = ExampleStatus::Failed(err.to_string()),
            }
        }
        if let Some((_, how)) = other.first() {
            let names: Vec<&str> = other.iter().map(|(n, _)| n.as_str()).collect();
            self.error(format!(
                "normalized/ holds {} made with other settings than this workstation's ({ours}), e.g. {how}: {}; normalize them again (N) before analyzing",
                other.len(),
                names.join(", ")
            ));
        }
        Ok(())
    }

    /// Makes `space` the session's database and puts the body at its mean.
    pub(crate) fn install_space(&mut self, space: Space) {
        self.pca_generation += 1;
        let k = space.synth.space().dim();
        // The next analysis selects as this database was selected, until the user changes it.
        self.selection = space.db.pca().selection().rule;
        self.space = Some(space);
        let pins = std::mem::take(&mut self.body.state.pins);
        self.body = body::Body::default();
        self.body.state.y = vec![0.0; k];
        self.body.state.pins = pins;
        if let Err(e) = self.resynthesize() {
            self.error(format!("synthesizing the mean body: {e}"));
        }
    }

    /// Takes new mappings of the same components (a constrained mapping learned on the
    /// current database): the body on the sliders stays, and GA mappings that finished while
    /// it was learned are kept (they are newer than the ones it copied when it started).
    pub(crate) fn replace_mappings(&mut self, mut space: Space) {
        if let Some(cur) = &self.space {
            let mut m = (*space.mappings).clone();
            for (name, ga) in &cur.mappings.ga {
                m.ga.insert(name.clone(), ga.clone());
            }
            space.mappings = Arc::new(m);
            space.full = cur.full.clone();
        }
        self.space = Some(space);
        if let Err(e) = self.resynthesize() {
            self.error(format!("synthesizing the body: {e}"));
        }
    }

    /// The reference, as an error when there is none.
    pub(crate) fn need_reference(&self) -> Result<Arc<Model>> {
        self.reference
            .as_ref()
            .map(|(_, m)| m.clone())
            .ok_or_else(|| {
                Error::invalid(
                    "normalize",
                    "the project has no reference",
                    format!(
                        "put the rigged reference at {} or open with --reference REF.glb",
                        self.dir.join(REFERENCE_FILE).display()
                    ),
                )
            })
    }
}

/// The only `.safetensors` file in `dir`, if there is exactly one.
fn only_database(dir: &Path) -> Option<PathBuf> {
    let rd = std::fs::read_dir(dir).ok()?;
    let v: Vec<PathBuf> = rd
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "safetensors"))
        .collect();
    (v.len() == 1).then(|| v[0].clone())
}
