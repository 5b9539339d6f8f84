//! Correcting an example's landmarks by hand (issue 12): the session's side of the
//! `lm` command. Edits change the example in memory, so the next `normalize NAME` fits with
//! them; `lm NAME save` writes its sidecar. `lm NAME detect` is a job (`detect.rs`).

use super::Session;
use crate::error::{Error, Result};
use crate::geom::Vec3;
use crate::io;
use crate::landmarks::auto;
use crate::landmarks::{Anchor, Landmarks};
use crate::model::Model;
use std::sync::Arc;

/// Where a landmark goes: a vertex of the example, or the vertex nearest to a point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Spot {
    /// Vertex index (0-based).
    Vertex(u32),
    /// The vertex nearest to this point (the example's units).
    Near(Vec3),
}

/// One edit of an example's landmarks.
#[derive(Debug, Clone, PartialEq)]
pub enum LandmarkEdit {
    /// Move landmark `name` (adding it when new) to `to`.
    Set {
        /// Landmark name.
        name: String,
        /// Where.
        to: Spot,
    },
    /// Rename a landmark or contour.
    Rename {
        /// Old name.
        from: String,
        /// New name.
        to: String,
    },
    /// Delete a landmark or contour.
    Delete {
        /// Its name.
        name: String,
    },
    /// Replace every landmark and contour by the automatic detector's (kept: annotations).
    Detect,
    /// Write the example's sidecar (`NAME.landmarks.json` beside it).
    Save,
}

impl Session {
    /// The index and model of the example named `example`.
    ///
    /// # Errors
    /// [`Error::Invalid`] for an unknown example or one that did not load.
    pub(super) fn loaded_example(&self, example: &str) -> Result<(usize, Arc<Model>)> {
        let index = self.example_index(example).ok_or_else(|| {
            Error::invalid(
                format!("example {example:?}"),
                "there is no example of that name",
                "give a name from the pipeline panel",
            )
        })?;
        let e = &self.examples[index];
        let model = e.model.clone().ok_or_else(|| {
            Error::invalid(
                format!("example {}", e.name),
                "it did not load",
                "fix the file (see the log), then reopen the project",
            )
        })?;
        Ok((index, model))
    }

    /// Examples whose landmarks were edited and not saved since, by name.
    pub fn unsaved_landmarks(&self) -> Vec<&str> {
        self.unsaved_marks.iter().map(String::as_str).collect()
    }

    /// Applies `edit` to the landmarks of the example named `example`.
    ///
    /// # Errors
    /// [`Error::Invalid`] for an unknown example or one that did not load, an unknown name, a
    /// vertex out of range; the detector's and the sidecar writer's errors.
    pub(crate) fn edit_landmarks(&mut self, example: &str, edit: &LandmarkEdit) -> Result<()> {
        let (index, model) = self.loaded_example(example)?;
        let name = self.examples[index].name.clone();
        let path = self.examples[index].path.clone();
        if let LandmarkEdit::Detect = edit {
            // Detection is slow work: `Session::apply` runs it as a job (`Task::DetectLandmarks`).
            return Err(Error::invalid(
                format!("lm {name} detect"),
                "detection runs as a job",
                "send the command through Session::apply",
            ));
        }
        if let LandmarkEdit::Save = edit {
            let lm = model.landmarks.as_ref().ok_or_else(|| {
                Error::invalid(
                    format!("example {name}"),
                    "it has no landmarks to save",
                    format!("place them first: `lm {name} detect`"),
                )
            })?;
            let side = io::sidecar_path(&path);
            // A textured example's sidecar names the file's vertices, not the welded ones.
            io::sidecar::write(&side, &io::file_landmarks(&model, lm))?;
            self.unsaved_marks.remove(&name);
            let shown = self.show(&side);
            self.info(format!(
                "saved {shown}; `normalize {name}` fits with these landmarks"
            ));
            return Ok(());
        }
        let mut m = (*model).clone();
        let mesh = &m.mesh;
        let vertices = mesh.vertex_count();
        let mut lm = m.landmarks.take().unwrap_or_default();
        let said = match edit {
            LandmarkEdit::Set { name: n, to } => {
                let v = match *to {
                    Spot::Vertex(v) if (v as usize) < vertices => v,
                    Spot::Vertex(v) => {
                        return Err(Error::invalid(
                            format!("vertex {v}"),
                            format!("{name} has {vertices} vertices"),
                            format!("give an index below {vertices}"),
                        ));
                    }
                    Spot::Near(p) => auto::edit::nearest_vertex(mesh, &p).ok_or_else(|| {
                        Error::invalid(
                            format!("example {name}"),
                            "it has no vertices",
                            "check its file: a mesh needs vertices to carry landmarks",
                        )
                    })?,
                };
                let before = lm.set_landmark(n, Anchor::Vertex(v))?;
                match before {
                    Some(_) => format!("{name}: moved {n} to vertex {v}"),
                    None => format!("{name}: added {n} at vertex {v}"),
                }
            }
            LandmarkEdit::Rename { from, to } => {
                if lm.landmarks.contains_key(from) {
                    lm.rename_landmark(from, to)?;
                } else {
                    lm.rename_contour(from, to)
                        .map_err(|_| unknown(&name, from, &lm))?;
                }
                format!("{name}: renamed {from} to {to}")
            }
            LandmarkEdit::Delete { name: n } => {
                if lm.landmarks.contains_key(n) {
                    lm.remove_landmark(n)?;
                } else {
                    lm.remove_contour(n).map_err(|_| unknown(&name, n, &lm))?;
                }
                format!("{name}: deleted {n}")
            }
            LandmarkEdit::Detect | LandmarkEdit::Save => unreachable!("handled above"),
        };
        m.landmarks = Some(lm);
        self.examples[index].model = Some(Arc::new(m));
        self.unsaved_marks.insert(name.clone());
        self.info(format!("{said} (not saved: `lm {name} save`)"));
        Ok(())
    }
}

fn unknown(example: &str, name: &str, lm: &Landmarks) -> Error {
    let names: Vec<&str> = lm
        .landmarks
        .keys()
        .chain(lm.contours.keys())
        .map(String::as_str)
        .collect();
    Error::invalid(
        format!("{example}: {name:?}"),
        "there is no landmark or contour of that name",
        format!("use one of: {}", names.join(", ")),
    )
}
