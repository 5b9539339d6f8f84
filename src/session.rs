//! The one mutable document of the workstation: the project's reference and examples, their
//! normalization, the database, the mappings, the body being edited, the batch queue and a log.
//!
//! Nothing here knows a terminal. The state changes only through
//! [`Session::apply`](crate::command) with a [`crate::command::Command`]; slow work (normalize,
//! analyze, map, save, export, batch) is returned by `apply` as a [`task::Work`] that the caller
//! runs where it likes (a worker thread in the TUI, inline in tests and benchmarks), and its
//! [`task::Outcome`] comes back as [`crate::command::Command::Finish`]. So keys, console lines
//! and scripts share one vocabulary, and the UI thread never blocks.
//!
//! - [`project`]: opening a folder or a database (what is found where).
//! - [`body`]: the body on the sliders: coordinates, targets, pins, the synthesized model.
//! - [`task`]: the slow work as values: what to run, what it returns, how it is applied.

pub mod body;
pub mod detect;
pub mod landmarks;
pub mod project;
pub mod selection;
pub mod task;

use crate::fit::report::FitReport;
use crate::geom::{Real, Vec3};
use crate::io::db::Database;
use crate::landmarks::auto::convention::Convention;
use crate::mapping::store::Mappings;
use crate::model::Model;
use crate::pca::PcaModel;
use crate::synth::Synthesizer;
use body::{Body, Param};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Most lines kept in the session log.
pub const MAX_LOG: usize = 500;

/// Where an example stands.
#[derive(Debug, Clone)]
pub enum ExampleStatus {
    /// Loaded, not normalized yet.
    Pending,
    /// Normalized (now or in an earlier run, read from `normalized/`).
    Normalized(Arc<Fit>),
    /// Loading or normalizing failed; the reason.
    Failed(String),
}

/// A normalized example.
#[derive(Debug, Clone)]
pub struct Fit {
    /// The normalized model (the reference's topology, the example's rest shape).
    pub model: Model,
    /// The fitted reference in the example's frame and pose (for the side-by-side view);
    /// `None` when read back from disk.
    pub fitted: Option<Vec<Vec3>>,
    /// The normalizer's report (from `normalized/report.json` when read back).
    pub report: FitReport,
}

/// One example of the project.
#[derive(Debug, Clone)]
pub struct Example {
    /// Name (the file stem).
    pub name: String,
    /// Its file.
    pub path: PathBuf,
    /// The loaded example, unless loading failed.
    pub model: Option<Arc<Model>>,
    /// Normalization state.
    pub status: ExampleStatus,
}

impl Example {
    /// The fit, when normalized.
    pub fn fit(&self) -> Option<&Arc<Fit>> {
        match &self.status {
            ExampleStatus::Normalized(f) => Some(f),
            _ => None,
        }
    }
}

/// How serious a log line is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Level {
    /// Something happened.
    Info,
    /// Something failed; the text says what to do.
    Error,
}

/// One line of the session log.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LogLine {
    /// Severity.
    pub level: Level,
    /// The text (may span lines).
    pub text: String,
}

/// The database and everything derived from it.
#[derive(Debug, Clone)]
pub struct Space {
    /// The database (the selected components).
    pub db: Arc<Database>,
    /// The same space with every component, when analyzed in this session (so the threshold
    /// can be raised again without a new PCA).
    pub full: Option<Arc<PcaModel>>,
    /// Its synthesizer.
    pub synth: Arc<Synthesizer>,
    /// Its mappings (stored in the database or learned when it was installed).
    pub mappings: Arc<Mappings>,
    /// The sliders of the intuitive parameters, with their ranges.
    pub params: Vec<Param>,
}

/// The last GA run (live while it runs).
#[derive(Debug, Clone, PartialEq)]
pub struct GaRun {
    /// The measurement learned.
    pub parameter: String,
    /// The example it started from.
    pub example: String,
    /// Best fitness per generation so far.
    pub best_fitness: Vec<Real>,
    /// Generations in all.
    pub iterations: usize,
    /// Largest change of another measurement (cm), once finished.
    pub crosstalk_cm: Option<Real>,
}

/// The workstation's document.
#[derive(Debug, Clone)]
pub struct Session {
    pub(crate) dir: PathBuf,
    pub(crate) reference: Option<(Option<PathBuf>, Arc<Model>)>,
    pub(crate) examples: Vec<Example>,
    pub(crate) space: Option<Space>,
    pub(crate) db_path: PathBuf,
    pub(crate) db_saved: bool,
    pub(crate) selection: crate::pca::Rule,
    pub(crate) body: Body,
    pub(crate) batch: Vec<(String, Vec<Real>)>,
    pub(crate) ga: Option<GaRun>,
    pub(crate) log: Vec<LogLine>,
    pub(crate) revision: u64,
    pub(crate) exports: usize,
    /// How exports, saved normalized models and the batch store a textured body's external
    /// images (`images copy|embed|reference`; copy by default, as the CLI's `--images`).
    pub(crate) images: crate::io::glb::ImagePolicy,
    /// Bumped each time a database with new components is installed (an analysis, an opened
    /// file): work computed on an older one (a GA, a constrained mapping) is dropped when it
    /// finishes, rather than applied to components it was not computed for.
    pub(crate) pca_generation: u64,
    /// Examples whose landmarks were edited and not saved since.
    pub(crate) unsaved_marks: std::collections::BTreeSet<String>,
    /// Landmark conventions learned from annotated models for `lm NAME detect`, by a
    /// fingerprint of the model's name, vertex count and landmarks (learning one is an
    /// analysis of its mesh, so each is learned once until its landmarks change).
    pub(crate) conventions: std::collections::BTreeMap<u64, Arc<Convention>>,
}

impl Session {
    /// An empty session whose outputs go to `dir`.
    pub fn empty(dir: impl Into<PathBuf>) -> Session {
        let dir = dir.into();
        Session {
            db_path: dir.join(project::DB_FILE),
            dir,
            reference: None,
            examples: Vec::new(),
            space: None,
            db_saved: false,
            selection: selection::default_rule(),
            body: Body::default(),
            batch: Vec::new(),
            ga: None,
            log: Vec::new(),
            revision: 0,
            exports: 0,
            images: crate::io::glb::ImagePolicy::Copy,
            pca_generation: 0,
            unsaved_marks: Default::default(),
            conventions: Default::default(),
        }
    }

    /// How the session's writes store a textured body's external images.
    pub fn images(&self) -> crate::io::glb::ImagePolicy {
        self.images
    }

    /// The project folder (outputs go to `normalized/`, `export/`, `batch/` under it).
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The reference and its file (`None` when it came from the database).
    pub fn reference(&self) -> Option<(Option<&Path>, &Model)> {
        self.reference
            .as_ref()
            .map(|(p, m)| (p.as_deref(), m.as_ref()))
    }

    /// The index of the example named `name` (its file stem) in [`Session::examples`].
    pub fn example_index(&self, name: &str) -> Option<usize> {
        self.examples.iter().position(|e| e.name == name)
    }

    /// The examples, in file-name order.
    pub fn examples(&self) -> &[Example] {
        &self.examples
    }

    /// The database and its derived synthesizer and mappings, when there is one.
    pub fn space(&self) -> Option<&Space> {
        self.space.as_ref()
    }

    /// The database.
    pub fn database(&self) -> Option<&Database> {
        self.space.as_ref().map(|s| s.db.as_ref())
    }

    /// The database's components that follow a bone's fitted pose across the examples
    /// normalized in this session ([`crate::pca::leak::pose_leaks`]), strongest first.
    pub fn pose_leaks(&self) -> Vec<crate::pca::leak::PoseLeak> {
        let Some(db) = self.database() else {
            return Vec::new();
        };
        let angles: Vec<_> = db
            .names()
            .iter()
            .map(|n| {
                let f = self.examples.iter().find(|e| &e.name == n)?.fit()?;
                Some(f.report.pose_angles())
            })
            .collect();
        crate::pca::leak::pose_leaks(db.pca(), &angles)
    }

    /// Where `save` writes the database, and whether the database there is up to date.
    pub fn database_file(&self) -> (&Path, bool) {
        (&self.db_path, self.db_saved)
    }

    /// The component selection of the next analysis (by default `populace analyze`'s: every
    /// component that moves the body by at least 1 mm).
    pub fn selection(&self) -> crate::pca::Rule {
        self.selection
    }

    /// Components the selection keeps, from the database's eigenvalues (what the next
    /// analysis will keep), when there is a database whose eigenvalues the rule can use.
    pub fn kept_by_selection(&self) -> Option<usize> {
        let p = self.database()?.pca();
        let k = crate::pca::select::count_for(
            &self.selection,
            p.eigenvalues(),
            p.standardized_eigenvalues(),
            p.vertex_count(),
        )
        .ok()?;
        Some(k.max(1))
    }

    /// The body on the sliders.
    pub fn body(&self) -> &Body {
        &self.body
    }

    /// Bodies queued for the next batch: name and coordinates.
    pub fn batch(&self) -> &[(String, Vec<Real>)] {
        &self.batch
    }

    /// The last GA run.
    pub fn ga(&self) -> Option<&GaRun> {
        self.ga.as_ref()
    }

    /// The log, oldest first.
    pub fn log(&self) -> &[LogLine] {
        &self.log
    }

    /// A counter bumped by every change (views cache on it).
    pub fn revision(&self) -> u64 {
        self.revision
    }

    /// Normalized models of the examples, in order.
    pub fn normalized_models(&self) -> Vec<Model> {
        self.examples
            .iter()
            .filter_map(|e| e.fit().map(|f| f.model.clone()))
            .collect()
    }

    /// A copy holding only what the sliders change (the database's space and the body, with
    /// its undo steps), so body commands can run on a worker thread;
    /// [`Session::adopt_body`] takes the result back.
    ///
    /// # Performance
    /// Cheap: the database, synthesizer and mappings are shared, the body is small.
    pub fn body_sandbox(&self) -> Session {
        Session {
            space: self.space.clone(),
            body: self.body.clone(),
            selection: self.selection,
            pca_generation: self.pca_generation,
            ..Session::empty(self.dir.clone())
        }
    }

    /// Takes the body of `sandbox` (from [`Session::body_sandbox`]) when the database is still
    /// the one it was computed on; returns false and changes nothing when an analysis replaced
    /// it meanwhile.
    pub fn adopt_body(&mut self, sandbox: Session) -> bool {
        let same = match (&self.space, &sandbox.space) {
            (Some(a), Some(b)) => Arc::ptr_eq(&a.db, &b.db) && Arc::ptr_eq(&a.synth, &b.synth),
            (None, None) => true,
            _ => false,
        };
        if same {
            self.body = sandbox.body;
            self.touch();
        }
        same
    }

    /// `path` as the log shows it: relative to the project folder when inside it.
    pub fn show(&self, path: &Path) -> String {
        shown(&self.dir, path)
    }

    /// How the workstation normalizes: the library's defaults, as `populace normalize` without
    /// options. Bodies read back from `normalized/` made otherwise are named on opening.
    pub(crate) fn fit_config() -> crate::fit::FitConfig {
        crate::fit::FitConfig::default()
    }

    pub(crate) fn info(&mut self, text: impl Into<String>) {
        self.push_log(Level::Info, text.into());
    }

    pub(crate) fn error(&mut self, text: impl Into<String>) {
        self.push_log(Level::Error, text.into());
    }

    fn push_log(&mut self, level: Level, text: String) {
        self.log.push(LogLine { level, text });
        if self.log.len() > MAX_LOG {
            let drop = self.log.len() - MAX_LOG;
            self.log.drain(..drop);
        }
        self.revision += 1;
    }

    pub(crate) fn touch(&mut self) {
        self.revision += 1;
    }
}

/// `path` relative to `dir` when inside it, else as given.
pub fn shown(dir: &Path, path: &Path) -> String {
    path.strip_prefix(dir)
        .ok()
        .filter(|p| !p.as_os_str().is_empty())
        .map_or_else(|| path.display().to_string(), |p| p.display().to_string())
}
