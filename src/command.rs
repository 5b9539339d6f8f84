//! The one vocabulary that changes a [`Session`]: keys, console lines and benchmarks build
//! [`Command`]s, and [`Session::apply`] is the only place they take effect.
//!
//! Every command a person can type has a text form ([`Command::parse`] reads it, `Display`
//! writes it back), so the workstation's log replays as a console session:
//!
//! ```text
//! set pc2 1.5          set stature 182      nudge waist -2       pin waist
//! unpin waist          reset                random 7             send
//! undo                 rule min-std 0.7     threshold 0.95       normalize all
//! analyze
//! map                  ga stature body_003  save                 export out/a.glb
//! batch                clear-batch          images embed         help
//! lm body_003 set l_elbow 4127                  lm body_003 set l_elbow 0.31 1.12 -0.05
//! lm body_003 rename l_elbow r_elbow            lm body_003 delete l_elbow
//! lm body_003 detect                            lm body_003 save
//! ```

mod parse;

use crate::error::{Error, Result};
use crate::geom::Real;
use crate::job::Progress;
use crate::pca::Rule;
use crate::session::Session;
pub use crate::session::landmarks::{LandmarkEdit, Spot};
use crate::session::task::{Outcome, Task, Work};
use std::fmt;

pub use parse::HELP;

/// A change to the session.
#[derive(Debug)]
pub enum Command {
    /// Set component `index` (0-based) to `sigma` standard deviations.
    SetComponent {
        /// Component, 0-based (`pc1` is 0).
        index: usize,
        /// Value in standard deviations.
        sigma: Real,
    },
    /// Move component `index` by `by` standard deviations.
    NudgeComponent {
        /// Component, 0-based.
        index: usize,
        /// Change in standard deviations.
        by: Real,
    },
    /// Set an intuitive parameter (cm, kg, or an annotation's 0..1).
    SetParameter {
        /// Parameter name.
        name: String,
        /// New value.
        value: Real,
    },
    /// Move an intuitive parameter by `by` (its unit).
    NudgeParameter {
        /// Parameter name.
        name: String,
        /// Change.
        by: Real,
    },
    /// Pin or unpin a measurement (held while other parameters move).
    Pin {
        /// Measurement name.
        name: String,
        /// Pinned or not.
        on: bool,
    },
    /// The mean body; targets and annotations cleared.
    Reset,
    /// A seeded random body.
    Random {
        /// Seed.
        seed: u64,
    },
    /// Queue the current body for the batch.
    SendToBatch,
    /// Empty the batch queue.
    ClearBatch,
    /// Undo the last body change.
    Undo,
    /// Select the next analysis's components by the thesis's energy threshold.
    SetThreshold(Real),
    /// Select the next analysis's components by this rule.
    SetRule(crate::pca::Rule),
    /// Move the selection rule's value by this many steps towards keeping more components
    /// (negative: fewer); see [`crate::session::selection::nudge`].
    NudgeSelection(i32),
    /// How exports, saves and the batch store a textured body's external images.
    SetImages(crate::io::glb::ImagePolicy),
    /// Start slow work ([`Session::apply`] returns it as [`Effect::Spawn`]).
    Run(Task),
    /// Progress of running work.
    Progress(Task, Progress),
    /// Finished work.
    Finish(Task, Result<Outcome>),
    /// Correct an example's landmarks by hand (see [`LandmarkEdit`]).
    Landmark {
        /// The example's name.
        example: String,
        /// The edit.
        edit: LandmarkEdit,
    },
    /// The command list, as text.
    Help,
}

/// What applying a command asks of the caller.
#[derive(Debug)]
pub enum Effect {
    /// Nothing more: the session changed (or not).
    Done,
    /// Run this work off the UI thread and send back [`Command::Finish`].
    Spawn(Work),
    /// Show this text (help, a reply).
    Text(String),
}

impl Command {
    /// Reads the text form of a command (see the module docs); `session` resolves names such as
    /// examples and checks parameters.
    ///
    /// # Errors
    /// [`Error::Invalid`] naming the word that is wrong and showing the expected form.
    pub fn parse(line: &str, session: &Session) -> Result<Command> {
        parse::parse(line, session)
    }

    /// True for the commands that change the body (and so ask for a new frame).
    pub fn moves_body(&self) -> bool {
        matches!(
            self,
            Command::SetComponent { .. }
                | Command::NudgeComponent { .. }
                | Command::SetParameter { .. }
                | Command::NudgeParameter { .. }
                | Command::Reset
                | Command::Random { .. }
                | Command::Undo
        )
    }
}

impl fmt::Display for Command {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Command::SetComponent { index, sigma } => write!(f, "set pc{} {sigma:.2}", index + 1),
            Command::NudgeComponent { index, by } => write!(f, "nudge pc{} {by:.2}", index + 1),
            Command::SetParameter { name, value } => write!(f, "set {name} {value:.2}"),
            Command::NudgeParameter { name, by } => write!(f, "nudge {name} {by:.2}"),
            Command::Pin { name, on: true } => write!(f, "pin {name}"),
            Command::Pin { name, on: false } => write!(f, "unpin {name}"),
            Command::Reset => f.write_str("reset"),
            Command::Random { seed } => write!(f, "random {seed}"),
            Command::SendToBatch => f.write_str("send"),
            Command::ClearBatch => f.write_str("clear-batch"),
            Command::Undo => f.write_str("undo"),
            Command::SetThreshold(t) => write!(f, "threshold {t:.3}"),
            Command::SetRule(r) => f.write_str(&crate::session::selection::text(r)),
            Command::NudgeSelection(d) => write!(f, "nudge selection {d}"),
            Command::SetImages(p) => write!(f, "images {}", p.name()),
            Command::Run(t) => f.write_str(&parse::task_text(t)),
            Command::Progress(t, p) => {
                write!(f, "# {}: {}/{} {}", t.title(), p.done, p.total, p.message)
            }
            Command::Finish(t, _) => write!(f, "# {} finished", t.title()),
            Command::Landmark { example, edit } => {
                write!(f, "lm {example} ")?;
                match edit {
                    LandmarkEdit::Set {
                        name,
                        to: Spot::Vertex(v),
                    } => write!(f, "set {name} {v}"),
                    LandmarkEdit::Set {
                        name,
                        to: Spot::Near(p),
                    } => write!(f, "set {name} {:.4} {:.4} {:.4}", p.x, p.y, p.z),
                    LandmarkEdit::Rename { from, to } => write!(f, "rename {from} {to}"),
                    LandmarkEdit::Delete { name } => write!(f, "delete {name}"),
                    LandmarkEdit::Detect => f.write_str("detect"),
                    LandmarkEdit::Save => f.write_str("save"),
                }
            }
            Command::Help => f.write_str("help"),
        }
    }
}

impl Session {
    /// Applies `cmd`: the only way the session changes. Quick commands take effect now; slow
    /// ones come back as [`Effect::Spawn`]. Failures are logged in the session as well as
    /// returned.
    ///
    /// # Errors
    /// What the command's operation returns: an unknown parameter, no database yet, a target
    /// the constrained mapping cannot measure, ...; each says what to do.
    ///
    /// # Performance
    /// A slider command re-synthesizes and re-measures the body: about a millisecond for a
    /// component on the 13k-vertex MakeHuman database, plus the constrained solve for a
    /// measurement (BENCHMARKS.md, `## Workstation`).
    pub fn apply(&mut self, cmd: Command) -> Result<Effect> {
        let r = self.apply_inner(cmd);
        if let Err(e) = &r {
            self.error(e.to_string());
        }
        r
    }

    fn apply_inner(&mut self, cmd: Command) -> Result<Effect> {
        match cmd {
            Command::SetComponent { index, sigma } => self.set_component(index, sigma)?,
            Command::NudgeComponent { index, by } => {
                let s = self.component_sigma(index)?;
                self.set_component(index, s + by)?;
            }
            Command::SetParameter { name, value } => self.set_parameter(&name, value)?,
            Command::NudgeParameter { name, by } => {
                let p = self.param(&name)?.clone();
                let now = self.body.value(&p).ok_or_else(|| {
                    Error::invalid(
                        format!("parameter {name}"),
                        "cannot be measured on this body",
                        "check the reference's landmarks and contours",
                    )
                })?;
                self.set_parameter(&name, now + by)?;
            }
            Command::Pin { name, on } => self.pin(&name, Some(on))?,
            Command::Reset => self.reset_body()?,
            Command::Random { seed } => self.random_body(seed)?,
            Command::SendToBatch => {
                let n = self.send_to_batch()?;
                self.info(format!("queued {n} ({} in the batch)", self.batch.len()));
            }
            Command::ClearBatch => {
                self.batch.clear();
                self.info("batch cleared");
            }
            Command::Undo => self.undo_body()?,
            Command::SetThreshold(threshold) => self.set_rule(Rule::Energy { threshold })?,
            Command::SetRule(rule) => self.set_rule(rule)?,
            Command::NudgeSelection(d) => {
                self.set_rule(crate::session::selection::nudge(self.selection, d))?;
            }
            Command::SetImages(p) => {
                self.images = p;
                self.info(format!(
                    "textured bodies are written with their external images {}",
                    match p {
                        crate::io::glb::ImagePolicy::Copy => "copied beside them",
                        crate::io::glb::ImagePolicy::Embed => "embedded",
                        crate::io::glb::ImagePolicy::Reference => "referenced by their URIs",
                    }
                ));
            }
            Command::Run(task) => {
                if let Task::MapGa { parameter, .. } = &task {
                    self.ga = None;
                    if let Some(sp) = &self.space {
                        sp.synth.space().measurement_index(parameter)?;
                    }
                }
                let w = self.prepare(task)?;
                return Ok(Effect::Spawn(w));
            }
            Command::Progress(task, p) => self.progress(&task, &p),
            Command::Finish(task, r) => self.finish(&task, r),
            // Detection learns conventions and analyzes the mesh (seconds in a project of
            // many annotated bodies): a worker's job, like a fit.
            Command::Landmark {
                example,
                edit: LandmarkEdit::Detect,
            } => return Ok(Effect::Spawn(self.prepare(Task::DetectLandmarks(example))?)),
            Command::Landmark { example, edit } => self.edit_landmarks(&example, &edit)?,
            Command::Help => return Ok(Effect::Text(HELP.to_string())),
        }
        Ok(Effect::Done)
    }

    fn set_rule(&mut self, rule: Rule) -> Result<()> {
        rule.check()?;
        self.selection = rule;
        self.touch();
        Ok(())
    }
}

#[cfg(test)]
mod tests;
