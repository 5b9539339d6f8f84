//! The normalizer's fallback for examples without landmarks: carry the reference's by vertex
//! index when the example has its topology, else detect them with the reference's own
//! convention; then normalize, and say so in the report.

use super::{AutoConfig, Detection, by_index, detect};
use crate::error::{Error, Result};
use crate::fit::{self, FitConfig, Normalized};
use crate::job::Job;
use crate::model::Model;
use std::sync::OnceLock;

/// Automatic landmarks for the examples of one normalization run that have none.
///
/// The convention is learned from the reference's landmarks on first need (an analysis of the
/// reference's mesh, about 0.15 s for 13k vertices) and shared by every thread; a run whose
/// examples all have sidecars never pays for it.
#[derive(Debug)]
pub struct Fallback<'a> {
    reference: &'a Model,
    config: OnceLock<std::result::Result<AutoConfig, String>>,
}

impl<'a> Fallback<'a> {
    /// The fallback for normalizing with `reference` (rigged, with landmarks).
    pub fn new(reference: &'a Model) -> Self {
        Fallback {
            reference,
            config: OnceLock::new(),
        }
    }

    /// The detector's settings: the default ones with the reference's convention.
    ///
    /// # Errors
    /// [`Error::Invalid`] when the reference has no landmarks or the detector cannot analyze
    /// its mesh (the same message every time it is asked).
    pub fn config(&self) -> Result<&AutoConfig> {
        self.config
            .get_or_init(|| AutoConfig::from_reference(self.reference).map_err(|e| e.to_string()))
            .as_ref()
            .map_err(|msg| {
                Error::invalid(
                    format!("automatic landmarks with reference {}", self.reference.name),
                    format!("the reference's landmark convention could not be learned: {msg}"),
                    "give every example a landmarks sidecar (`populace landmarks` writes one)",
                )
            })
    }

    /// The landmarks of `example` when it has none (`None` when it has them): the
    /// reference's by vertex index when the example has its topology ([`by_index`]), else
    /// detected.
    ///
    /// # Errors
    /// As [`Fallback::config`] and [`detect`]; the message names the example.
    pub fn detect(&self, example: &Model) -> Result<Option<Detection>> {
        if example.landmarks.is_some() {
            return Ok(None);
        }
        let named = |e: Error| match e {
            Error::Invalid { context, msg, hint } => Error::Invalid {
                context: format!("{} has no landmarks sidecar; {context}", example.name),
                msg,
                hint,
            },
            other => other,
        };
        if let Some(d) = by_index(self.reference, &example.mesh) {
            return Ok(Some(d));
        }
        let cfg = self.config().map_err(named)?;
        detect(&example.mesh, cfg).map(Some).map_err(named)
    }

    /// [`fit::normalize`] of `example`; an example without landmarks gets detected ones, and
    /// its report says `landmark_source: "automatic"` (or `"same topology"` when they were
    /// carried by vertex index) and lists the low-confidence landmarks and contours
    /// (`contour:NAME`).
    ///
    /// # Errors
    /// As [`Fallback::detect`] and [`fit::normalize`].
    ///
    /// # Performance
    /// [`fit::normalize`] plus, for an example without landmarks, one detection (about 0.2 s
    /// for 13k vertices, BENCHMARKS.md `## Automatic landmarks`).
    pub fn normalize(&self, example: &Model, cfg: &FitConfig, job: &Job) -> Result<Normalized> {
        let Some(d) = self.detect(example)? else {
            return fit::normalize(self.reference, example, cfg, job);
        };
        job.check()?;
        let mut with = example.clone();
        with.landmarks = Some(d.landmarks);
        let mut n = fit::normalize(self.reference, &with, cfg, job)?;
        n.report.landmark_source = match d.method.as_str() {
            "same topology" => "same topology",
            _ => "automatic",
        }
        .into();
        n.report.low_confidence = d.low;
        Ok(n)
    }
}

#[cfg(test)]
mod tests;
