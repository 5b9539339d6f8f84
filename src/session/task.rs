//! The slow work of the workstation as values: a [`Task`] names what to do, [`Session::prepare`]
//! turns it into a [`Work`] (a closure over a snapshot of the inputs, safe to send to a worker
//! thread), the work returns an [`Outcome`], and [`Session::finish`] applies it.

use super::project::{BATCH_DIR, EXPORT_DIR, NORMALIZED_DIR, space_of};
use super::{ExampleStatus, Fit, GaRun, Session, Space};
use crate::error::{Error, Result};
use crate::geom::Real;
use crate::io::{self, db::Database};
use crate::job::{Job, Progress};
use crate::mapping::ga::{self, GaConfig, GaResult};
use crate::mapping::store::{GaRecord, Mappings};
use crate::model::Model;
use crate::pca::{DataMatrix, Pca, PcaConfig, PcaModel, QualityConfig, Rule, quality};
use rayon::prelude::*;
use std::path::PathBuf;
use std::sync::Arc;

/// Largest k of the quality curves an analysis measures.
pub const CURVE_MAX_K: usize = 15;
/// Sampled bodies per k for the specificity curve (fewer than the CLI's 1000, so an analysis
/// in the workstation takes seconds, not tens of seconds).
pub const CURVE_DRAWS: usize = 200;
/// The workstation's GA: a fifth of the thesis's population and 60 generations (the thesis's
/// Table 4.5 settings are `ga PARAM full` in the console).
pub fn quick_ga() -> GaConfig {
    GaConfig {
        population: 200,
        crossovers: 20,
        randoms: 20,
        iterations: 60,
        ..GaConfig::default()
    }
}

/// Slow work the workstation can start.
#[derive(Debug, Clone, PartialEq)]
pub enum Task {
    /// Normalize these examples (indices into [`Session::examples`]; empty = every loaded one).
    Normalize(Vec<usize>),
    /// PCA over the normalized examples with the session's selection rule (or re-select the
    /// components of the database when nothing new was normalized).
    Analyze,
    /// Relearn the constrained (and artistic) mapping of the database.
    MapConstrained,
    /// Run the thesis's GA for a measurement from an example's coordinates.
    MapGa {
        /// The measurement.
        parameter: String,
        /// Index of the example (into the database's examples).
        example: usize,
        /// The thesis's full settings instead of [`quick_ga`].
        full: bool,
    },
    /// Write the database (with its mappings) and the normalized models.
    Save,
    /// Write the current body as a rigged GLB (to `export/body_NNN.glb` without a path).
    Export(Option<PathBuf>),
    /// Write every queued body to `batch/NAME.glb` with a manifest.
    Batch,
    /// Place an example's landmarks and contours automatically (`lm NAME detect`).
    DetectLandmarks(String),
}

impl Task {
    /// A short title for the job list.
    pub fn title(&self) -> String {
        match self {
            Task::Normalize(v) if v.is_empty() => "normalize all".into(),
            Task::Normalize(v) => format!("normalize {} example(s)", v.len()),
            Task::Analyze => "analyze".into(),
            Task::MapConstrained => "map (constrained)".into(),
            Task::MapGa { parameter, .. } => format!("GA {parameter}"),
            Task::Save => "save".into(),
            Task::Export(_) => "export".into(),
            Task::Batch => "batch".into(),
            Task::DetectLandmarks(name) => format!("detect landmarks of {name}"),
        }
    }
}

pub(super) type Run = Box<dyn FnOnce(&Job) -> Result<Outcome> + Send>;

/// Prepared work: run it anywhere, then hand the outcome to [`Session::finish`].
pub struct Work {
    /// The task it came from.
    pub task: Task,
    run: Run,
}

impl std::fmt::Debug for Work {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Work").field("task", &self.task).finish()
    }
}

impl Work {
    /// Runs the work (on any thread), reporting to `job`.
    ///
    /// # Errors
    /// The task's own errors; [`Error::Cancelled`] when `job` is cancelled.
    pub fn run(self, job: &Job) -> Result<Outcome> {
        (self.run)(job)
    }
}

/// What finished work hands back.
#[derive(Debug)]
pub enum Outcome {
    /// Per example index: the fit or why it failed.
    Normalized(Vec<(usize, std::result::Result<Fit, String>)>),
    /// A new database, with a summary line and, for new mappings of the same components, the
    /// [`Session`]'s PCA generation they were learned on (`None`: new components).
    Space(Box<Space>, String, Option<u64>),
    /// A GA run, with the PCA generation it ran on.
    Ga(Box<GaResult>, u64),
    /// Files written, with a summary line.
    Wrote(Vec<PathBuf>, String),
    /// An example's detected landmarks.
    Landmarks(Box<super::detect::Detected>),
}

fn need_db(s: &Session) -> Result<&Space> {
    s.space.as_ref().ok_or_else(|| {
        Error::invalid(
            "database",
            "there is none yet",
            "normalize the examples and analyze them (keys N then a), or open a database",
        )
    })
}

impl Session {
    /// Snapshots what `task` needs into a [`Work`].
    ///
    /// # Errors
    /// [`Error::Invalid`] when the task cannot start (no reference, no database, nothing to
    /// normalize or export), saying what to do first.
    pub fn prepare(&self, task: Task) -> Result<Work> {
        let run: Run = match &task {
            Task::Normalize(which) => self.prepare_normalize(which)?,
            Task::Analyze => self.prepare_analyze()?,
            Task::MapConstrained => {
                let db = need_db(self)?.db.clone();
                let old = need_db(self)?.mappings.clone();
                let generation = self.pca_generation;
                Box::new(move |job| {
                    job.progress(0, 1, "learning the constrained mapping");
                    let mut m = Mappings::learn(&db)?;
                    m.ga = old.ga.clone();
                    let mut d = (*db).clone();
                    m.store(&mut d);
                    Ok(Outcome::Space(
                        Box::new(space_of(d, None)?),
                        format!(
                            "learned the mappings of {} measurements",
                            m.measurements.len()
                        ),
                        Some(generation),
                    ))
                })
            }
            Task::MapGa {
                parameter,
                example,
                full,
            } => {
                let sp = need_db(self)?;
                let n = sp.db.pca().example_count();
                if *example >= n {
                    return Err(Error::invalid(
                        "GA",
                        format!("example {example} of {n}"),
                        "select an example of the database",
                    ));
                }
                let y = sp.db.pca().example_coords(*example).to_vec();
                let space = sp.synth.space().clone();
                let (p, cfg) = (
                    parameter.clone(),
                    if *full {
                        GaConfig::default()
                    } else {
                        quick_ga()
                    },
                );
                let generation = self.pca_generation;
                Box::new(move |job| {
                    let r = ga::run(&space, &y, &p, &cfg, job)?;
                    Ok(Outcome::Ga(Box::new(r), generation))
                })
            }
            Task::Save => self.prepare_save()?,
            Task::DetectLandmarks(example) => self.prepare_detect(example)?,
            Task::Export(path) => {
                let model = self.body.model.clone().ok_or_else(|| {
                    Error::invalid("export", "there is no body yet", "analyze first (key a)")
                })?;
                let path = path.clone().unwrap_or_else(|| {
                    self.dir
                        .join(EXPORT_DIR)
                        .join(format!("body_{:03}.glb", self.exports))
                });
                let shown = self.show(&path);
                let images = self.images;
                Box::new(move |job| {
                    job.progress(0, 1, format!("writing {shown}"));
                    mkdir_parent(&path)?;
                    let mut m = (*model).clone();
                    m.name = io::model_name(&path);
                    io::save_with(&m, &path, images)?;
                    Ok(Outcome::Wrote(
                        vec![path.clone()],
                        format!("exported {shown}"),
                    ))
                })
            }
            Task::Batch => self.prepare_batch()?,
        };
        Ok(Work { task, run })
    }

    fn prepare_normalize(&self, which: &[usize]) -> Result<Run> {
        let reference = self.need_reference()?;
        let idx: Vec<usize> = if which.is_empty() {
            (0..self.examples.len()).collect()
        } else {
            which.to_vec()
        };
        let mut jobs = Vec::new();
        for i in idx {
            let e = self.examples.get(i).ok_or_else(|| {
                Error::invalid(
                    "normalize",
                    format!("no example {i}"),
                    "pick an example of the list",
                )
            })?;
            if let Some(m) = &e.model {
                jobs.push((i, m.clone()));
            }
        }
        if jobs.is_empty() {
            return Err(Error::invalid(
                "normalize",
                "no loaded example to normalize",
                "put example models (OBJ or GLB with landmarks sidecars) in the project folder",
            ));
        }
        Ok(Box::new(move |job| {
            let models: Vec<Model> = jobs.iter().map(|(_, m)| (**m).clone()).collect();
            let out =
                crate::pipeline::normalize_all(&reference, &models, &Session::fit_config(), job);
            job.check()?;
            let fits = jobs
                .iter()
                .zip(out)
                .map(|((i, _), r)| {
                    let fit = r.and_then(|n| {
                        Ok(Fit {
                            model: n.model(&reference)?,
                            fitted: Some(n.fitted),
                            report: n.report,
                        })
                    });
                    (*i, fit.map_err(|e| e.to_string()))
                })
                .collect();
            Ok(Outcome::Normalized(fits))
        }))
    }

    fn prepare_analyze(&self) -> Result<Run> {
        let rule = self.selection;
        rule.check()?;
        let models = self.normalized_models();
        let same = self.space.as_ref().is_some_and(|s| {
            s.db.names().len() == models.len()
                && s.db.names().iter().zip(&models).all(|(n, m)| *n == m.name)
        });
        if let Some(sp) = self.space.as_ref().filter(|_| same || models.len() < 2) {
            // Nothing new to analyze: re-select the components of the same PCA.
            let db = sp.db.clone();
            let full = sp.full.clone();
            return Ok(Box::new(move |job| {
                job.progress(0, 1, "re-selecting components");
                let base: &PcaModel = full.as_deref().unwrap_or(db.pca());
                let model = base.reselect(&rule, None, true)?;
                let kept = model.kept();
                let mut d = Database::new(
                    model,
                    db.names().to_vec(),
                    db.reference().clone(),
                    db.quality().cloned(),
                )?;
                if let Some(a) = db.extensions.get("annotations") {
                    d.extensions.insert("annotations".into(), a.clone());
                }
                Ok(Outcome::Space(
                    Box::new(space_of(d, full.map(|f| (*f).clone()))?),
                    format!("kept {kept} components ({rule})"),
                    None,
                ))
            }));
        }
        if models.len() < 2 {
            return Err(Error::invalid(
                "analyze",
                format!("{} normalized example(s)", models.len()),
                "normalize at least two examples first (key N)",
            ));
        }
        let reference = self.need_reference()?;
        Ok(Box::new(move |job| {
            job.progress(0, 3, "PCA");
            let positions: Vec<&[crate::geom::Vec3]> =
                models.iter().map(|m| m.mesh.positions.as_slice()).collect();
            let data = DataMatrix::from_models(&positions)?;
            let all = PcaConfig {
                rule: Rule::Energy { threshold: 1.0 },
                max_components: None,
                alternatives: true,
            };
            let full = Pca::fit_matrix(&data, &all, job)?;
            let model = full.reselect(&rule, None, true)?;
            let kept = model.kept();
            job.progress(1, 3, "quality curves");
            let kmax = full.eigenvalues().len().min(CURVE_MAX_K).max(kept);
            let mut qc = QualityConfig::curves(kmax);
            qc.draws = CURVE_DRAWS;
            let q = quality::evaluate(&data, &full, &qc, job)?;
            let names = models.iter().map(|m| m.name.clone()).collect();
            let mut db = Database::new(model, names, (*reference).clone(), Some(q))?;
            let anns = crate::pipeline::annotations(&models);
            if !anns.is_empty() {
                db.extensions
                    .insert("annotations".into(), serde_json::Value::Object(anns));
            }
            job.progress(2, 3, "mappings");
            let n = models.len();
            Ok(Outcome::Space(
                Box::new(space_of(db, Some(full))?),
                format!("analyzed {n} models: kept {kept} components ({rule})"),
                None,
            ))
        }))
    }

    fn prepare_save(&self) -> Result<Run> {
        let db = self
            .space
            .as_ref()
            .map(|s| (s.db.clone(), s.mappings.clone()));
        let db_path = self.db_path.clone();
        let images = self.images;
        let fits: Vec<Arc<Fit>> = self
            .examples
            .iter()
            .filter_map(|e| e.fit().filter(|f| f.fitted.is_some()).cloned())
            .collect();
        let failures: Vec<serde_json::Value> = self
            .examples
            .iter()
            .filter_map(|e| match &e.status {
                ExampleStatus::Failed(why) => Some(serde_json::json!({
                    "example": e.path.display().to_string(), "error": why })),
                _ => None,
            })
            .collect();
        let reference = self
            .reference
            .as_ref()
            .and_then(|(p, _)| p.clone())
            .map(|p| p.display().to_string());
        let norm_dir = self.dir.join(NORMALIZED_DIR);
        let db_shown = self.show(&db_path);
        if db.is_none() && fits.is_empty() {
            return Err(Error::invalid(
                "save",
                "nothing new to save",
                "normalize (N) or analyze (a) first",
            ));
        }
        Ok(Box::new(move |job| {
            let mut wrote = Vec::new();
            let total = fits.len() + 1;
            for (i, f) in fits.iter().enumerate() {
                job.check()?;
                job.progress(i, total, format!("writing {}", f.model.name));
                std::fs::create_dir_all(&norm_dir).map_err(|e| Error::io(&norm_dir, e))?;
                let p = norm_dir.join(format!("{}.glb", f.model.name));
                io::save_with(&f.model, &p, images)?;
                wrote.push(p);
            }
            if !fits.is_empty() {
                let report = serde_json::json!({
                    "reference": reference,
                    "examples": fits.iter().map(|f| &f.report).collect::<Vec<_>>(),
                    "failures": failures,
                });
                let p = norm_dir.join("report.json");
                let text = serde_json::to_string_pretty(&report).map_err(|e| {
                    Error::invalid("save report.json", e.to_string(), "report this bug")
                })?;
                io::write_atomic(&p, text.as_bytes())?;
                wrote.push(p);
            }
            if let Some((db, maps)) = db {
                job.progress(total - 1, total, format!("writing {db_shown}"));
                let mut d = (*db).clone();
                maps.store(&mut d);
                mkdir_parent(&db_path)?;
                d.save(&db_path)?;
                wrote.push(db_path.clone());
            }
            let mut what = Vec::new();
            if wrote.contains(&db_path) {
                what.push(db_shown);
            }
            if !fits.is_empty() {
                what.push(format!("{} normalized models", fits.len()));
            }
            Ok(Outcome::Wrote(
                wrote,
                format!("saved {}", what.join(" and ")),
            ))
        }))
    }

    fn prepare_batch(&self) -> Result<Run> {
        let synth = need_db(self)?.synth.clone();
        if self.batch.is_empty() {
            return Err(Error::invalid(
                "batch",
                "the batch is empty",
                "send bodies to the batch first (key b on the preview)",
            ));
        }
        let members = self.batch.clone();
        let images = self.images;
        let dir = self.dir.join(BATCH_DIR);
        let shown = self.show(&dir);
        Ok(Box::new(move |job| {
            std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
            let done = std::sync::atomic::AtomicUsize::new(0);
            let n = members.len();
            let rows: Vec<Result<(PathBuf, serde_json::Value)>> = members
                .par_iter()
                .map(|(name, y)| {
                    job.check()?;
                    let m = synth.synthesize(y, name)?;
                    let p = dir.join(format!("{name}.glb"));
                    io::save_with(&m, &p, images)?;
                    let d = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                    job.progress(d, n, format!("wrote {name}"));
                    let meas = crate::pipeline::measurement_map(&synth, y);
                    Ok((p, serde_json::json!({ "name": name, "file": format!("{name}.glb"), "coords": y, "measurements": meas })))
                })
                .collect();
            let mut files = Vec::new();
            let mut manifest = Vec::new();
            for r in rows {
                let (p, v) = r?;
                files.push(p);
                manifest.push(v);
            }
            let mp = dir.join("manifest.json");
            let text = serde_json::to_string_pretty(&serde_json::json!({ "members": manifest }))
                .map_err(|e| Error::invalid("batch manifest", e.to_string(), "report this bug"))?;
            io::write_atomic(&mp, text.as_bytes())?;
            files.push(mp);
            Ok(Outcome::Wrote(
                files,
                format!("wrote a batch of {n} bodies to {shown}/"),
            ))
        }))
    }

    /// Applies finished work (or logs why it failed).
    pub(crate) fn finish(&mut self, task: &Task, result: Result<Outcome>) {
        let outcome = match result {
            Ok(o) => o,
            Err(Error::Cancelled) => {
                self.info(format!("{}: cancelled", task.title()));
                return;
            }
            Err(e) => {
                self.error(format!("{} failed: {e}", task.title()));
                return;
            }
        };
        match outcome {
            Outcome::Landmarks(d) => self.finish_detect(*d),
            Outcome::Normalized(fits) => {
                let (mut ok, mut bad) = (0, 0);
                let mut check = Vec::new();
                for (i, f) in fits {
                    let Some(e) = self.examples.get_mut(i) else {
                        continue;
                    };
                    e.status = match f {
                        Ok(fit) => {
                            ok += 1;
                            if !fit.report.concerns().is_empty() {
                                check.push(e.name.clone());
                            }
                            ExampleStatus::Normalized(Arc::new(fit))
                        }
                        Err(why) => {
                            bad += 1;
                            ExampleStatus::Failed(why)
                        }
                    };
                }
                self.info(format!("normalized {ok} example(s), {bad} failed"));
                if !check.is_empty() {
                    // As `populace normalize` ends: the fits to look at before analyzing.
                    self.error(format!("check before analyze: {}", check.join(", ")));
                }
            }
            Outcome::Space(sp, msg, None) => {
                self.install_space(*sp);
                self.db_saved = false;
                self.info(msg);
            }
            Outcome::Space(_, _, Some(g)) | Outcome::Ga(_, g) if g != self.pca_generation => {
                self.error(format!(
                    "{}: dropped, the database was analyzed again while it ran; run it again",
                    task.title()
                ));
                return;
            }
            Outcome::Space(sp, msg, Some(_)) => {
                self.replace_mappings(*sp);
                self.db_saved = false;
                self.info(msg);
            }
            Outcome::Ga(r, _) => {
                if let Some(sp) = self.space.as_mut() {
                    let mut m = (*sp.mappings).clone();
                    m.ga.insert(r.parameter.clone(), GaRecord::from(r.as_ref()));
                    sp.mappings = Arc::new(m);
                }
                self.db_saved = false;
                let run = GaRun {
                    parameter: r.parameter.clone(),
                    example: self
                        .ga
                        .as_ref()
                        .map(|g| g.example.clone())
                        .unwrap_or_default(),
                    iterations: r.best_fitness.len(),
                    best_fitness: r.best_fitness.clone(),
                    crosstalk_cm: Some(r.crosstalk_cm()),
                };
                self.info(format!(
                    "GA {}: {:.1} -> {:.1} (target {:.1}), best fitness {:.3}, crosstalk {:.1} cm",
                    r.parameter,
                    r.start,
                    r.measurements
                        .iter()
                        .find(|m| m.0 == r.parameter)
                        .map_or(Real::NAN, |m| m.2),
                    r.target,
                    r.best_fitness.last().copied().unwrap_or(Real::NAN),
                    r.crosstalk_cm()
                ));
                self.ga = Some(run);
            }
            Outcome::Wrote(files, msg) => {
                if matches!(task, Task::Save) && files.contains(&self.db_path) {
                    self.db_saved = true;
                }
                if matches!(task, Task::Export(None)) {
                    self.exports += 1;
                }
                self.info(msg);
            }
        }
        self.touch();
    }

    /// Notes a running task's progress (the GA's best fitness per generation, live).
    pub(crate) fn progress(&mut self, task: &Task, p: &Progress) {
        if let Task::MapGa {
            parameter,
            example,
            full,
        } = task
        {
            let best = p
                .message
                .rsplit(' ')
                .next()
                .and_then(|w| w.parse::<Real>().ok());
            let name = self
                .database()
                .and_then(|d| d.names().get(*example).cloned())
                .unwrap_or_default();
            let total = if *full {
                GaConfig::default().iterations
            } else {
                quick_ga().iterations
            };
            let run = self.ga.get_or_insert_with(|| GaRun {
                parameter: parameter.clone(),
                example: name.clone(),
                best_fitness: Vec::new(),
                iterations: total,
                crosstalk_cm: None,
            });
            if run.parameter != *parameter || p.done <= 1 && run.crosstalk_cm.is_some() {
                *run = GaRun {
                    parameter: parameter.clone(),
                    example: name,
                    best_fitness: Vec::new(),
                    iterations: total,
                    crosstalk_cm: None,
                };
            }
            if let Some(b) = best {
                run.best_fitness.truncate(p.done.saturating_sub(1));
                run.best_fitness.push(b);
            }
            self.touch();
        }
    }
}

fn mkdir_parent(path: &std::path::Path) -> Result<()> {
    if let Some(d) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(d).map_err(|e| Error::io(d, e))?;
    }
    Ok(())
}
