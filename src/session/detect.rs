//! `lm NAME detect` as work for a worker thread: the convention is learned from the reference
//! and the examples annotated by hand (each model's once, kept in the session until its
//! landmarks change), merged, and the example detected with it; the result replaces the
//! example's landmarks when it comes back, unless they were edited meanwhile.

use super::Session;
use super::task::{Outcome, Run};
use crate::error::{Error, Result};
use crate::landmarks::Landmarks;
use crate::landmarks::auto::{self, AutoConfig, convention::Convention};
use crate::model::Model;
use rayon::prelude::*;
use std::sync::Arc;

/// A finished detection, for [`Session::finish`].
#[derive(Debug)]
pub struct Detected {
    /// The example's name.
    example: String,
    /// The model it ran on: when the example's model is no longer this one, the result is
    /// stale and dropped.
    from: Arc<Model>,
    landmarks: Landmarks,
    /// Conventions learned by this run, by fingerprint, for the session's cache.
    learned: Vec<(u64, Arc<Convention>)>,
    /// Annotated examples that taught the convention (besides the reference).
    examples_taught: usize,
    /// The teacher whose topology the example has and whose landmarks it got by vertex
    /// index ([`auto::by_index`]), rather than from its shape.
    by_index: Option<String>,
}

/// The cache key of a model's convention: its name, vertex count and landmarks.
fn fingerprint(m: &Model) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    (&m.name, m.mesh.vertex_count(), format!("{:?}", m.landmarks)).hash(&mut h);
    h.finish()
}

impl Session {
    /// Snapshots what detecting `example` needs: its model, the teachers (the reference and
    /// every other example whose landmarks the detector did not place) and the conventions
    /// already learned from them.
    ///
    /// # Errors
    /// [`Error::Invalid`] for an unknown example, one that did not load, or no reference.
    pub(super) fn prepare_detect(&self, example: &str) -> Result<Run> {
        let (index, model) = self.loaded_example(example)?;
        let name = self.examples[index].name.clone();
        let reference = self
            .reference
            .as_ref()
            .map(|(_, r)| r.clone())
            .ok_or_else(|| {
                Error::invalid(
                    "lm detect",
                    "no reference is loaded",
                    "put reference.glb in the project folder",
                )
            })?;
        // The reference and every other example annotated by hand (its landmarks not placed
        // by the detector) teach the convention: annotating a few bodies by hand places the
        // rest's contours nearer how they were annotated.
        let mut teachers: Vec<Arc<Model>> = vec![reference];
        teachers.extend(
            self.examples
                .iter()
                .enumerate()
                .filter(|(i, _)| *i != index)
                .filter_map(|(_, e)| e.model.clone())
                .filter(|m| {
                    m.landmarks
                        .as_ref()
                        .is_some_and(|l| !l.extra.contains_key("automatic"))
                }),
        );
        let keys: Vec<u64> = teachers.iter().map(|m| fingerprint(m)).collect();
        let known: Vec<Option<Arc<Convention>>> = keys
            .iter()
            .map(|k| self.conventions.get(k).cloned())
            .collect();
        Ok(Box::new(move |job| {
            // An example of a teacher's topology (the reference's first) gets its
            // landmarks exactly.
            let same = teachers
                .iter()
                .find_map(|t| Some((t.name.clone(), auto::by_index(t, &model.mesh)?)));
            if let Some((teacher, found)) = same {
                return Ok(Outcome::Landmarks(Box::new(Detected {
                    example: name,
                    from: model,
                    landmarks: found.landmarks,
                    learned: vec![],
                    examples_taught: 0,
                    by_index: Some(teacher),
                })));
            }
            let missing = known.iter().filter(|c| c.is_none()).count();
            job.progress(
                0,
                2,
                format!("learning the convention of {missing} annotated bodies"),
            );
            let learned: Vec<(u64, Arc<Convention>)> = teachers
                .par_iter()
                .zip(&keys)
                .zip(&known)
                .filter(|(_, c)| c.is_none())
                .map(|((m, k), _)| Ok((*k, Arc::new(Convention::from_model(m)?))))
                .collect::<Result<_>>()?;
            job.check()?;
            let conventions: Vec<Convention> = keys
                .iter()
                .zip(&known)
                .filter_map(|(k, c)| {
                    c.as_ref()
                        .or_else(|| learned.iter().find(|(l, _)| l == k).map(|(_, c)| c))
                        .map(|c| (**c).clone())
                })
                .collect();
            let names: Vec<&str> = teachers.iter().map(|m| m.name.as_str()).collect();
            let convention = Convention::merge(&conventions, &Convention::source_of(&names))
                .ok_or_else(|| {
                    Error::invalid("lm detect", "no convention to follow", "load a reference")
                })?;
            job.progress(1, 2, format!("detecting the landmarks of {name}"));
            let cfg = AutoConfig {
                convention,
                ..AutoConfig::default()
            };
            let found = auto::detect(&model.mesh, &cfg)?;
            Ok(Outcome::Landmarks(Box::new(Detected {
                example: name,
                from: model,
                landmarks: found.landmarks,
                learned,
                examples_taught: teachers.len() - 1,
                by_index: None,
            })))
        }))
    }

    /// Keeps the learned conventions and puts the detected landmarks on the example (its
    /// annotations kept), unless the example changed since the detection started.
    pub(super) fn finish_detect(&mut self, d: Detected) {
        self.conventions.extend(d.learned);
        let name = d.example;
        let current = self
            .example_index(&name)
            .and_then(|i| self.examples[i].model.clone().map(|m| (i, m)));
        let Some((index, model)) = current.filter(|(_, m)| Arc::ptr_eq(m, &d.from)) else {
            self.error(format!(
                "{name}: its landmarks changed while they were being detected, so the \
                 detection was dropped; run `lm {name} detect` again to replace them"
            ));
            return;
        };
        let mut m = (*model).clone();
        let mut lm = d.landmarks;
        lm.annotations = m
            .landmarks
            .take()
            .map(|l| l.annotations)
            .unwrap_or_default();
        let from = match (&d.by_index, d.examples_taught) {
            (Some(t), _) => format!("{t}'s, by vertex index: it has the topology of {t}"),
            (None, 0) => "the reference's convention".to_string(),
            (None, 1) => "the convention of the reference and 1 annotated example".to_string(),
            (None, n) => format!("the convention of the reference and {n} annotated examples"),
        };
        let said = format!(
            "{name}: {} landmarks and {} contours placed automatically ({from})",
            lm.landmarks.len(),
            lm.contours.len()
        );
        m.landmarks = Some(lm);
        self.examples[index].model = Some(Arc::new(m));
        self.unsaved_marks.insert(name.clone());
        self.info(format!("{said} (not saved: `lm {name} save`)"));
    }
}
