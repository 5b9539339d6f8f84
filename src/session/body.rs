//! The body on the sliders: its coordinates in the PCA space, the targets and pins of the
//! intuitive parameters, the synthesized model and its measurements.
//!
//! A component slider sets `y_i = s * sigma_i` directly. A measurement slider sets a target
//! (cm, kg) that the constrained mapping reaches from the current body, holding every other
//! target and the pins (the user's pins, or the mapping's default pins when the user pinned
//! nothing). An annotation slider (0..1) re-places the body by the artistic mapping and then
//! re-reaches the measurement targets.

use super::{Session, Space};
use crate::error::{Error, Result};
use crate::geom::Real;
use crate::mapping::constrained::{self, Request, SolveConfig};
use crate::measure::Measurements;
use crate::model::Model;
use crate::synth::{DrawConfig, draw};
use std::collections::{BTreeMap, BTreeSet};
use std::sync::Arc;

/// Largest |y_i / sigma_i| a component slider reaches (the constrained mapping's bound).
pub const SIGMA_RANGE: Real = 3.0;
/// Truncation of a random draw (sigma).
pub const DRAW_TRUNCATE: Real = 2.0;
/// Most undo steps kept.
pub const MAX_UNDO: usize = 200;

/// What an intuitive parameter is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParamKind {
    /// A measurement (reached by the constrained mapping).
    Measurement,
    /// An annotation of the examples (placed by the artistic mapping).
    Annotation,
}

/// One intuitive-parameter slider.
#[derive(Debug, Clone, PartialEq)]
pub struct Param {
    /// Name (`stature`, `waist`, `weight`, ...).
    pub name: String,
    /// Unit (`cm`, `kg`, `L`, `kg/m2`, or empty for an annotation's 0..1).
    pub unit: String,
    /// Measurement or annotation.
    pub kind: ParamKind,
    /// The slider's range: the examples' range, widened by a fifth on each side for
    /// measurements.
    pub range: (Real, Real),
}

/// How the last constrained solve went.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolveSummary {
    /// Every target and pin met within the tolerance.
    pub converged: bool,
    /// Largest |reached - target| (measurement units).
    pub target_error: Real,
    /// Largest drift of a pinned measurement.
    pub pinned_drift: Real,
    /// The body ended on the plausibility bound.
    pub at_bound: bool,
}

/// The editable part of a body (what undo restores).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BodyState {
    /// Coordinates (k).
    pub y: Vec<Real>,
    /// Measurement targets set by the user.
    pub targets: BTreeMap<String, Real>,
    /// Annotation values set by the user.
    pub annotations: BTreeMap<String, Real>,
    /// Pinned measurements.
    pub pins: BTreeSet<String>,
}

/// The body on the sliders.
#[derive(Debug, Clone, Default)]
pub struct Body {
    /// Coordinates, targets, annotations, pins.
    pub state: BodyState,
    /// The synthesized, rigged model.
    pub model: Option<Arc<Model>>,
    /// Its measurements.
    pub measured: Option<Measurements>,
    /// The last constrained solve.
    pub solve: Option<SolveSummary>,
    /// The last solve's measurement Jacobian, which starts the next one (a measurement
    /// slider's moves are small, so the next solve need not measure it again).
    pub(crate) warm: constrained::Warm,
    pub(crate) undo: Vec<BodyState>,
}

impl Body {
    /// Coordinates in sigma units (`y_i / sigma_i`), for the component sliders.
    pub fn sigmas(&self, space: &Space) -> Vec<Real> {
        let sigma = space.synth.space().sigma();
        (0..sigma.len())
            .map(|i| {
                let y = self.state.y.get(i).copied().unwrap_or(0.0);
                if sigma[i] > 0.0 { y / sigma[i] } else { 0.0 }
            })
            .collect()
    }

    /// The measured value named `name`.
    pub fn measured(&self, name: &str) -> Option<Real> {
        self.measured.as_ref().and_then(|m| m.get(name))
    }

    /// The value a parameter slider shows: the target or annotation set, else the measurement.
    pub fn value(&self, p: &Param) -> Option<Real> {
        match p.kind {
            ParamKind::Measurement => self
                .state
                .targets
                .get(&p.name)
                .copied()
                .or_else(|| self.measured(&p.name)),
            ParamKind::Annotation => self.state.annotations.get(&p.name).copied(),
        }
    }
}

/// The slider ranges of `space`'s parameters, from its examples.
pub fn params(space_db: &crate::io::db::Database, space: &Space) -> Vec<Param> {
    let sp = space.synth.space();
    let coords = crate::mapping::store::example_coords(space_db);
    let measured: Vec<Measurements> = coords.iter().map(|y| sp.measure(y)).collect();
    let mut out = Vec::new();
    for (i, d) in sp.measurer().definitions().iter().enumerate() {
        let vals: Vec<Real> = measured
            .iter()
            .map(|m| m.values[i])
            .filter(|v| v.is_finite())
            .collect();
        if vals.is_empty() {
            continue;
        }
        let lo = vals.iter().copied().fold(Real::INFINITY, Real::min);
        let hi = vals.iter().copied().fold(Real::NEG_INFINITY, Real::max);
        let pad = ((hi - lo) * 0.2).max(hi.abs() * 0.01).max(1e-3);
        out.push(Param {
            name: d.name.clone(),
            unit: d.unit.clone(),
            kind: ParamKind::Measurement,
            range: (lo - pad, hi + pad),
        });
    }
    if let Some(a) = &space.mappings.artistic {
        for (k, n) in a.names.iter().enumerate() {
            out.push(Param {
                name: n.clone(),
                unit: String::new(),
                kind: ParamKind::Annotation,
                range: a.range[k],
            });
        }
    }
    out
}

impl Session {
    fn need_space(&self) -> Result<&Space> {
        self.space.as_ref().ok_or_else(|| {
            Error::invalid(
                "sliders",
                "there is no database yet",
                "normalize the examples and analyze them (keys n/N then a), or open a database",
            )
        })
    }

    fn remember(&mut self) {
        let s = self.body.state.clone();
        self.body.undo.push(s);
        if self.body.undo.len() > MAX_UNDO {
            self.body.undo.remove(0);
        }
    }

    /// Sets component `index` (0-based) to `sigma` standard deviations (clamped to
    /// ±[`SIGMA_RANGE`]); measurement targets are dropped, since the body now is what it is.
    pub(crate) fn set_component(&mut self, index: usize, sigma: Real) -> Result<()> {
        let s = self.need_space()?.synth.space().sigma().to_vec();
        if index >= s.len() {
            return Err(Error::invalid(
                format!("component {}", index + 1),
                format!("the database keeps {} components", s.len()),
                format!("give a component from 1 to {}", s.len()),
            ));
        }
        let v = sigma.clamp(-SIGMA_RANGE, SIGMA_RANGE) * s[index];
        self.remember();
        let st = &mut self.body.state;
        st.y.resize(s.len(), 0.0);
        st.y[index] = v;
        st.targets.clear();
        self.body.solve = None;
        self.resynthesize()
    }

    /// Component `index` in sigma units now.
    pub(crate) fn component_sigma(&self, index: usize) -> Result<Real> {
        let sp = self.need_space()?;
        Ok(self.body.sigmas(sp).get(index).copied().unwrap_or_default())
    }

    /// The parameter slider named `name`.
    ///
    /// # Errors
    /// [`Error::Invalid`] listing the known names.
    pub fn param(&self, name: &str) -> Result<&Param> {
        let sp = self.need_space()?;
        sp.params.iter().find(|p| p.name == name).ok_or_else(|| {
            let known: Vec<&str> = sp.params.iter().map(|p| p.name.as_str()).collect();
            Error::invalid(
                format!("parameter {name:?}"),
                "is not a slider of this database",
                format!("known: {}", known.join(", ")),
            )
        })
    }

    /// Sets parameter `name` to `value` (clamped to its slider range) and re-places the body.
    pub(crate) fn set_parameter(&mut self, name: &str, value: Real) -> Result<()> {
        let p = self.param(name)?.clone();
        if !value.is_finite() {
            return Err(Error::invalid(
                format!("parameter {name}"),
                format!("value {value}"),
                "give a finite number",
            ));
        }
        let v = value.clamp(p.range.0, p.range.1);
        self.remember();
        match p.kind {
            ParamKind::Measurement => {
                self.body.state.targets.insert(p.name.clone(), v);
            }
            ParamKind::Annotation => {
                self.body.state.annotations.insert(p.name.clone(), v);
                self.place_by_annotations()?;
            }
        }
        let r = self.reach_targets();
        if r.is_err() {
            // A target that cannot be reached is not kept.
            if let Some(prev) = self.body.undo.pop() {
                self.body.state = prev;
            }
        }
        r?;
        self.resynthesize()
    }

    fn place_by_annotations(&mut self) -> Result<()> {
        let sp = self.need_space()?;
        let k = sp.synth.space().dim();
        let Some(a) = &sp.mappings.artistic else {
            return Ok(());
        };
        let (mut y, _clamped) = a.coords(&self.body.state.annotations, a.best());
        y.resize(k, 0.0);
        self.body.state.y =
            constrained::within_bound(sp.synth.space(), y, SolveConfig::default().bound);
        Ok(())
    }

    /// Runs the constrained solve for the current targets and pins from the current body.
    fn reach_targets(&mut self) -> Result<()> {
        let mut warm = std::mem::take(&mut self.body.warm);
        let sp = self.need_space()?;
        let space = sp.synth.space();
        let st = &self.body.state;
        if st.targets.is_empty() {
            self.body.solve = None;
            return Ok(());
        }
        let pinned: Vec<String> = if st.pins.is_empty() {
            constrained::default_pins(space, &st.targets)
        } else {
            st.pins
                .iter()
                .filter(|p| !st.targets.contains_key(*p))
                .cloned()
                .collect()
        };
        let mut y0 = st.y.clone();
        y0.resize(space.dim(), 0.0);
        let req = Request {
            targets: st.targets.clone(),
            pinned,
        };
        let sol = sp.mappings.constrained.solve_warm(
            space,
            &y0,
            &req,
            &SolveConfig::default(),
            &mut warm,
        )?;
        self.body.warm = warm;
        self.body.solve = Some(SolveSummary {
            converged: sol.converged,
            target_error: sol.target_error(),
            pinned_drift: sol.pinned_drift(),
            at_bound: sol.at_bound,
        });
        self.body.state.y = sol.y;
        Ok(())
    }

    /// Pins (`Some(true)`), unpins (`Some(false)`) or toggles (`None`) measurement `name`.
    pub(crate) fn pin(&mut self, name: &str, on: Option<bool>) -> Result<()> {
        let p = self.param(name)?.clone();
        if p.kind != ParamKind::Measurement {
            return Err(Error::invalid(
                format!("pin {name}"),
                "only measurements can be pinned",
                "pin a length or girth such as stature or waist",
            ));
        }
        self.remember();
        let pins = &mut self.body.state.pins;
        let now = on.unwrap_or(!pins.contains(name));
        if now {
            pins.insert(p.name);
        } else {
            pins.remove(name);
        }
        self.touch();
        Ok(())
    }

    /// Back to the mean body, no targets, no annotations (pins stay).
    pub(crate) fn reset_body(&mut self) -> Result<()> {
        let k = self.need_space()?.synth.space().dim();
        self.remember();
        let st = &mut self.body.state;
        st.y = vec![0.0; k];
        st.targets.clear();
        st.annotations.clear();
        self.body.solve = None;
        self.resynthesize()
    }

    /// A seeded random body (`y_i ~ N(0, sigma_i^2)` truncated at [`DRAW_TRUNCATE`]).
    pub(crate) fn random_body(&mut self, seed: u64) -> Result<()> {
        let sigma = self.need_space()?.synth.space().sigma().to_vec();
        let y = draw(
            &sigma,
            1,
            &DrawConfig {
                truncate: DRAW_TRUNCATE,
                min_distance: 0.0,
                seed,
            },
        )?
        .remove(0);
        self.remember();
        let st = &mut self.body.state;
        st.y = y;
        st.targets.clear();
        st.annotations.clear();
        self.body.solve = None;
        self.resynthesize()
    }

    /// Restores the body before the last change.
    pub(crate) fn undo_body(&mut self) -> Result<()> {
        let Some(prev) = self.body.undo.pop() else {
            return Err(Error::invalid(
                "undo",
                "nothing to undo",
                "move a slider first",
            ));
        };
        self.body.state = prev;
        self.body.solve = None;
        self.resynthesize()
    }

    /// Queues the current body for the next batch.
    pub(crate) fn send_to_batch(&mut self) -> Result<String> {
        self.need_space()?;
        let name = format!("body_{:03}", self.batch.len());
        self.batch.push((name.clone(), self.body.state.y.clone()));
        self.touch();
        Ok(name)
    }

    /// Rebuilds the model and the measurements from the coordinates.
    pub(crate) fn resynthesize(&mut self) -> Result<()> {
        let Some(sp) = self.space.as_ref() else {
            self.body.model = None;
            self.body.measured = None;
            self.touch();
            return Ok(());
        };
        let k = sp.synth.space().dim();
        self.body.state.y.resize(k, 0.0);
        let model = sp.synth.synthesize(&self.body.state.y, "body")?;
        self.body.measured = Some(sp.synth.space().measurer().measure(&model.mesh.positions));
        self.body.model = Some(Arc::new(model));
        self.touch();
        Ok(())
    }
}
