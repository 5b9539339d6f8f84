//! The mappings of a database: learned from it, stored in it, and applied to parameters.

use super::ShapeSpace;
use super::artistic::{ArtisticMapping, Method};
use super::constrained::{self, ConstrainedMapping, Request, SolveConfig};
use super::ga::GaResult;
use crate::error::{Error, Result};
use crate::geom::Real;
use crate::io::db::Database;
use crate::measure::{self, Definition, Measurer};
use std::collections::BTreeMap;

/// Key of the mappings in [`Database::extensions`].
pub const KEY: &str = "mappings";

/// Version of the mappings' JSON: 2 added the polynomial annotation mapping
/// (`artistic.poly`, `artistic.loo_poly_mm`); a version 1 section (no `version`) still reads,
/// its annotations mapped by the better of the linear and RBF mappings.
pub const VERSION: u32 = 2;

fn version_1() -> u32 {
    1
}

/// Everything a database knows about intuitive parameters.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Mappings {
    /// [`VERSION`] when written by this build.
    #[serde(default = "version_1")]
    pub version: u32,
    /// The measurement definitions (the sliders in cm).
    pub measurements: Vec<Definition>,
    /// Measurements to coordinates (the default mapping).
    pub constrained: ConstrainedMapping,
    /// Annotations to coordinates, when the examples were annotated.
    pub artistic: Option<ArtisticMapping>,
    /// The thesis's GA mappings, by measurement, when run.
    #[serde(default)]
    pub ga: BTreeMap<String, GaRecord>,
}

/// What is kept of a GA run.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GaRecord {
    /// Component weights of the best specimen.
    pub weights: Vec<Real>,
    /// Coordinates of its body.
    pub coords: Vec<Real>,
    /// Best fitness per generation.
    pub best_fitness: Vec<Real>,
    /// Largest change of another measurement (cm).
    pub crosstalk_cm: Real,
}

impl From<&GaResult> for GaRecord {
    fn from(r: &GaResult) -> Self {
        GaRecord {
            weights: r.weights.clone(),
            coords: r.coords.clone(),
            best_fitness: r.best_fitness.clone(),
            crosstalk_cm: r.crosstalk_cm(),
        }
    }
}

/// The shape space of `db` (its kept components), measured with `defs` on its reference.
///
/// # Errors
/// [`Error::Invalid`] when the reference has no landmarks.
pub fn space(db: &Database, defs: Vec<Definition>) -> Result<ShapeSpace> {
    let p = db.pca();
    let k = p.kept();
    let reference = db.reference();
    let lm = reference.require_landmarks()?;
    let measurer = Measurer::new(&reference.mesh, lm, defs)?;
    let sigma: Vec<Real> = p.eigenvalues()[..k]
        .iter()
        .map(|l| l.max(0.0).sqrt())
        .collect();
    ShapeSpace::new(
        p.mean().to_vec(),
        p.components()[..k * p.dimension()].to_vec(),
        sigma,
        measurer,
    )
}

/// The examples' coordinates of `db`.
pub fn example_coords(db: &Database) -> Vec<Vec<Real>> {
    (0..db.pca().example_count())
        .map(|j| db.pca().example_coords(j).to_vec())
        .collect()
}

impl Mappings {
    /// Learns the constrained mapping (standard measurements) and, when the examples carry
    /// annotations (stored by `populace analyze`), the artistic mapping.
    ///
    /// # Errors
    /// As [`ConstrainedMapping::learn`] and [`ArtisticMapping::learn`].
    pub fn learn(db: &Database) -> Result<Mappings> {
        let defs = measure::standard();
        let sp = space(db, defs.clone())?;
        let ys = example_coords(db);
        let constrained = ConstrainedMapping::learn(&sp, &ys)?;
        let artistic = match db.extensions.get("annotations").and_then(|v| v.as_object()) {
            Some(map) => {
                let mut anns = Vec::new();
                let mut coords = Vec::new();
                for (j, name) in db.names().iter().enumerate() {
                    if let Some(a) = map.get(name).and_then(|v| {
                        serde_json::from_value::<BTreeMap<String, Real>>(v.clone()).ok()
                    }) {
                        anns.push(a);
                        coords.push(ys[j].clone());
                    }
                }
                if anns.len() >= 3 {
                    ArtisticMapping::learn(&anns, &coords, db.pca().vertex_count()).ok()
                } else {
                    None
                }
            }
            None => None,
        };
        Ok(Mappings {
            version: VERSION,
            measurements: defs,
            constrained,
            artistic,
            ga: BTreeMap::new(),
        })
    }

    /// The mappings stored in `db`, if any.
    ///
    /// # Errors
    /// [`Error::Invalid`] when the stored section does not parse (a database from another version).
    pub fn load(db: &Database) -> Result<Option<Mappings>> {
        match db.extensions.get(KEY) {
            None => Ok(None),
            Some(v) => {
                let m: Mappings = serde_json::from_value(v.clone()).map_err(|e| {
                    Error::invalid(
                        "database mappings",
                        format!("cannot be read: {e}"),
                        "run `populace map --db DB` again to relearn them",
                    )
                })?;
                if m.version > VERSION {
                    return Err(Error::invalid(
                        "database mappings",
                        format!(
                            "are version {}, this build reads up to {VERSION}",
                            m.version
                        ),
                        "use a newer populace, or run `populace map --db DB` to relearn them",
                    ));
                }
                Ok(Some(m))
            }
        }
    }

    /// Stores the mappings in `db` (save the database afterwards).
    pub fn store(&self, db: &mut Database) {
        if let Ok(v) = serde_json::to_value(self) {
            db.extensions.insert(KEY.into(), v);
        }
    }

    /// The stored mappings of `db`, or freshly learned ones.
    ///
    /// # Errors
    /// As [`Mappings::learn`] and [`Mappings::load`].
    pub fn of(db: &Database) -> Result<Mappings> {
        match Mappings::load(db)? {
            Some(m) => Ok(m),
            None => Mappings::learn(db),
        }
    }

    /// Names a parameter map may use: measurements, then annotations.
    pub fn parameter_names(&self) -> Vec<String> {
        let mut v: Vec<String> = self.measurements.iter().map(|d| d.name.clone()).collect();
        if let Some(a) = &self.artistic {
            v.extend(a.names.iter().cloned());
        }
        v
    }

    /// Coordinates for intuitive parameters: annotations (via the artistic mapping, `method`)
    /// set the starting body, then measurements (cm, kg) are reached by the constrained
    /// mapping, holding the measurements named in `pins` at the starting body's values and
    /// letting every other follow the data: the least unusual body (smallest Mahalanobis
    /// distance from the start) that meets the request.
    ///
    /// # Errors
    /// [`Error::Invalid`] naming an unknown parameter or pin and listing the known ones.
    pub fn coords(
        &self,
        space: &ShapeSpace,
        params: &BTreeMap<String, Real>,
        pins: &[String],
        method: Method,
        cfg: &SolveConfig,
    ) -> Result<Placement> {
        let known = self.parameter_names();
        let mut ann = BTreeMap::new();
        let mut targets = BTreeMap::new();
        for (name, &v) in params {
            if self.measurements.iter().any(|d| &d.name == name) {
                targets.insert(name.clone(), v);
            } else if self
                .artistic
                .as_ref()
                .is_some_and(|a| a.names.contains(name))
            {
                ann.insert(name.clone(), v);
            } else {
                return Err(Error::invalid(
                    format!("parameter {name:?}"),
                    "is neither a measurement nor an annotation of this database",
                    format!("known: {}", known.join(", ")),
                ));
            }
        }
        for p in pins {
            if !self.measurements.iter().any(|d| &d.name == p) {
                return Err(Error::invalid(
                    format!("pin {p:?}"),
                    "is not a measurement of this database (only measurements can be held)",
                    format!(
                        "pin one of: {}",
                        self.measurements
                            .iter()
                            .map(|d| d.name.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                ));
            }
            if targets.contains_key(p) {
                return Err(Error::invalid(
                    format!("pin {p:?}"),
                    "is also requested: a measurement is either moved to a value or held",
                    format!("drop --pin {p} or --param {p}=..."),
                ));
            }
        }
        let k = space.dim();
        let (mut y, clamped_annotations) = match (&self.artistic, ann.is_empty()) {
            (Some(a), false) => a.coords(&ann, method),
            _ => (vec![0.0; k], Vec::new()),
        };
        y.resize(k, 0.0);
        // Start the solve inside the plausible region.
        let mut y = constrained::within_bound(space, y, cfg.bound);
        let request = Request {
            targets,
            pinned: pins.to_vec(),
        };
        let solution = if request.targets.is_empty() {
            None
        } else if ann.is_empty() {
            Some(self.constrained.solve_from_mean(space, &request, cfg)?)
        } else {
            Some(self.constrained.solve(space, &y, &request, cfg)?)
        };
        let why = match &solution {
            Some(s) if !s.converged => Some(self.explain(space, &y, &request, s, cfg)?),
            _ => None,
        };
        if let Some(s) = &solution {
            y = s.y.clone();
        }
        Ok(Placement {
            y,
            solution,
            clamped_annotations,
            why,
        })
    }

    /// Why a request was not met, and what would meet it: the targets missed and the pins that
    /// drifted, with the nearest values reached; whether the body is held at the plausibility
    /// bound (a wider bound would go further) or the pins conflict with the targets (solved
    /// again without them, the request is met: fewer pins would do).
    fn explain(
        &self,
        space: &ShapeSpace,
        y0: &[Real],
        request: &Request,
        s: &constrained::Solution,
        cfg: &SolveConfig,
    ) -> Result<String> {
        use std::fmt::Write as _;
        let mut t = String::from("the request is not fully met:");
        for (n, want, got) in &s.targets {
            if (want - got).abs() > cfg.tolerance_cm {
                let _ = write!(t, " {n} {got:.2} of {want:.2} asked;");
            }
        }
        for (n, was, got) in &s.pinned {
            if (was - got).abs() > cfg.tolerance_cm {
                let _ = write!(t, " pinned {n} drifted {was:.2} -> {got:.2};");
            }
        }
        let (d, r) = s.distance;
        if s.at_bound {
            let _ = write!(
                t,
                " the body is at the plausibility bound ({:.1} sigma: Mahalanobis distance {d:.2} of {r:.2}), so these are the nearest values the data makes plausible;",
                cfg.bound
            );
        }
        if !request.pinned.is_empty() {
            let free = Request {
                targets: request.targets.clone(),
                pinned: Vec::new(),
            };
            let f = self.constrained.solve(space, y0, &free, cfg)?;
            if f.converged {
                let mut moved: Vec<(String, Real)> = request
                    .pinned
                    .iter()
                    .filter_map(|p| {
                        let i = space.measurement_index(p).ok()?;
                        let (_, before, after) = &f.measurements[i];
                        Some((p.clone(), (after - before).abs()))
                    })
                    .collect();
                moved.sort_by(|a, b| b.1.total_cmp(&a.1));
                let list: Vec<String> = moved
                    .iter()
                    .take(3)
                    .map(|(n, m)| format!("{n} (moves {m:.1})"))
                    .collect();
                let _ = write!(
                    t,
                    " without the pins it is met: the pins conflict with the targets; unpin {}",
                    list.join(", ")
                );
                return Ok(t);
            }
        }
        if s.at_bound {
            let _ = write!(
                t,
                " what it would take: a wider bound (--bound {:.1} or more)",
                cfg.bound + 1.0
            );
        } else {
            let _ = write!(
                t,
                " the solve stalled off the bound: the space does not make these values together; ask for fewer at once or add examples like the body wanted"
            );
        }
        Ok(t)
    }
}

/// Where parameters put a body.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Placement {
    /// The coordinates.
    pub y: Vec<Real>,
    /// The constrained solve, when measurements were requested.
    pub solution: Option<constrained::Solution>,
    /// Annotations outside the examples' range, clamped.
    pub clamped_annotations: Vec<String>,
    /// Why the request was not met and what would meet it (see [`Mappings::coords`]).
    pub why: Option<String>,
}
