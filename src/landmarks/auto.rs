//! Automatic landmarks and contours for a humanoid mesh in a rough A- or T-pose, at any turn
//! about +Y, any scale and any topology: the thesis's weak spot (section 4.9.3) was that every
//! example needed its landmarks typed in by vertex index.
//!
//! How it works ([`body::Body::analyze`]):
//! 1. Extremities first: farthest-point picks on the surface distance (Dijkstra over the edge
//!    graph) find the head top, hand tips and toe tips; the toes say where the front is.
//! 2. Limbs: from each extremity, the level rings of the surface distance give a rough axis;
//!    plane sections across it give centres and girths. The girth profile gives the joints'
//!    features: the wrist (narrowest past the palm), the shoulder (where the girth first grows
//!    past 1.4 times the forearm's), the ankle, calf, knee and the crotch's level.
//! 3. Torso: horizontal sections from the crotch (the first downward-facing surface above the
//!    gap between the legs) up: the armpits, the neck and its base, the head.
//! 4. Landmarks are probes and contours are plane cuts placed from those features by a
//!    [`convention::Convention`]: learned from any model whose landmarks are known (the
//!    reference), or the built-in one learned from the MakeHuman reference.
//!
//! With a rigged reference, [`transfer`] also fits the reference's skeleton to the detected
//! landmarks and carries the reference's own landmarks and contours over.
//!
//! An example that has the reference's topology (bodies exported from one base mesh) gets the
//! reference's landmarks and contours by vertex index instead ([`by_index`]): exact, where
//! any detection from the shape is not.
//!
//! [`Fallback`] is how the normalizer gets landmarks for an example that has none.
//!
//! [`edit`] has the operations a workstation needs to correct landmarks by hand.

pub mod body;
pub mod convention;
pub mod edit;
pub mod extremities;
#[cfg(test)]
mod fixtures;
pub mod fold;
pub mod geodesic;
pub mod limbs;
pub mod normalize;
pub mod place;
pub mod profile;
pub mod rings;
pub mod same_topology;
pub mod section;
pub mod surface;
pub mod torso;
mod transfer;

pub use normalize::Fallback;
pub use same_topology::{by_index, same_topology};
pub use transfer::transfer;

use crate::error::{Error, Result};
use crate::geom::{Real, Vec3};
use crate::landmarks::{Anchor, Contour, Landmarks};
use crate::mesh::Mesh;
use crate::model::Model;
use body::Body;
use convention::Convention;
use std::collections::BTreeMap;

/// The built-in convention: learned by [`Convention::from_models`] from the MakeHuman
/// reference and its 24 annotated full-topology examples (`../shared/data/makehuman`:
/// `reference.glb`, `examples/body_*.obj` and their sidecars). Merged from 25 bodies it also
/// places and orients the contours the way that predicts the bodies best, which one body
/// cannot tell (`makehuman-wide`, none of whose bodies teaches it: 97% of the landmarks within
/// 30 mm where the reference's alone gets 92%). An integration test checks it still matches
/// what the detector learns there.
const MAKEHUMAN: &str = include_str!("auto/makehuman.json");

impl Convention {
    /// The built-in convention (the MakeHuman reference's and its annotated examples'
    /// landmarks and contours, merged).
    pub fn makehuman() -> Convention {
        serde_json::from_str(MAKEHUMAN).expect("the built-in convention is valid JSON")
    }

    /// Learns the convention of `model`'s landmarks and contours (a reference).
    ///
    /// # Errors
    /// [`Error::Invalid`] when the model has no landmarks, or the detector cannot analyze
    /// its mesh (see [`detect`]).
    ///
    /// # Performance
    /// One analysis of the model's mesh: about 0.1 s for 13k vertices.
    pub fn from_model(model: &Model) -> Result<Convention> {
        let lm = model.require_landmarks()?;
        let body = Body::analyze(&model.mesh).map_err(|e| e.in_file(&model.name))?;
        Ok(Convention::learn(
            &body,
            lm,
            &model.mesh.positions,
            &model.name,
        ))
    }
}

impl Convention {
    /// How a convention learned from the models `names` says where it came from: the name
    /// of one, `N bodies: a, b, ...` for several (written into each detected sidecar).
    pub fn source_of(names: &[&str]) -> String {
        match names {
            [one] => one.to_string(),
            many => format!("{} bodies: {}", many.len(), many.join(", ")),
        }
    }

    /// The convention of several annotated models (a reference, bodies whose landmarks were
    /// placed or corrected by hand), learned on each and merged by [`Convention::merge`]: the
    /// more bodies, the less one body's quirks decide where a contour leans. Learned in
    /// parallel.
    ///
    /// # Errors
    /// As [`Convention::from_model`] for the first model that fails, naming it; also when
    /// `models` is empty.
    ///
    /// # Performance
    /// One analysis per model (about 0.1 s for 13k vertices), on every core.
    pub fn from_models(models: &[&Model]) -> Result<Convention> {
        use rayon::prelude::*;
        let learned: Vec<Convention> = models
            .par_iter()
            .map(|m| Convention::from_model(m))
            .collect::<Result<_>>()?;
        let names: Vec<&str> = models.iter().map(|m| m.name.as_str()).collect();
        Convention::merge(&learned, &Convention::source_of(&names)).ok_or_else(|| {
            Error::invalid(
                "landmark convention",
                "no annotated model to learn from",
                "give at least one model with a landmarks sidecar",
            )
        })
    }
}

/// Settings of [`detect`].
#[derive(Debug, Clone)]
pub struct AutoConfig {
    /// Where each landmark and contour goes.
    pub convention: Convention,
    /// Points per contour ring (12 to 40).
    pub contour_points: usize,
    /// Confidence below which a landmark or contour is flagged.
    pub low_confidence: Real,
}

impl Default for AutoConfig {
    fn default() -> Self {
        AutoConfig {
            convention: Convention::makehuman(),
            contour_points: 24,
            low_confidence: 0.5,
        }
    }
}

impl AutoConfig {
    /// The default settings with the convention of `reference`'s landmarks.
    ///
    /// # Errors
    /// As [`Convention::from_model`].
    pub fn from_reference(reference: &Model) -> Result<AutoConfig> {
        Ok(AutoConfig {
            convention: Convention::from_model(reference)?,
            ..AutoConfig::default()
        })
    }
}

impl AutoConfig {
    /// The default settings with the convention learned from the annotated `models`
    /// ([`Convention::from_models`]); the built-in convention when there are none.
    ///
    /// # Errors
    /// As [`Convention::from_models`].
    pub fn from_models(models: &[&Model]) -> Result<AutoConfig> {
        if models.is_empty() {
            return Ok(AutoConfig::default());
        }
        Ok(AutoConfig {
            convention: Convention::from_models(models)?,
            ..AutoConfig::default()
        })
    }
}

/// The result of [`detect`] or [`transfer`].
#[derive(Debug, Clone)]
pub struct Detection {
    /// Landmarks and contours as points in the mesh's frame. `extra` carries `confidence`
    /// (landmark name to confidence), `contour_confidence`, and `automatic` (how they were
    /// placed and which are flagged), so a written sidecar keeps them.
    pub landmarks: Landmarks,
    /// Confidence in [0, 1] of every landmark.
    pub confidence: BTreeMap<String, Real>,
    /// Confidence in [0, 1] of every contour.
    pub contour_confidence: BTreeMap<String, Real>,
    /// Landmarks and contours (`contour:NAME`) below the configured confidence: flagged, kept.
    pub low: Vec<String>,
    /// The body's front in the mesh's frame (horizontal unit vector).
    pub front: Vec3,
    /// The body's height (extent along +Y).
    pub height: Real,
    /// How the landmarks were placed: `detected` or `transferred`.
    pub method: String,
}

impl Detection {
    /// The turn of the body about +Y (degrees; 0 when it faces +Z, positive towards +X).
    pub fn yaw_degrees(&self) -> Real {
        self.front.x.atan2(self.front.z).to_degrees()
    }

    /// Fills `landmarks.extra` with the confidences and the flags.
    fn annotate(&mut self, convention: &str) {
        let num = |m: &BTreeMap<String, Real>| {
            serde_json::Value::Object(
                m.iter()
                    .map(|(k, v)| (k.clone(), serde_json::json!((v * 1000.0).round() / 1000.0)))
                    .collect(),
            )
        };
        let yaw = (self.yaw_degrees() * 10.0).round() / 10.0;
        let extra = &mut self.landmarks.extra;
        extra.insert("confidence".into(), num(&self.confidence));
        extra.insert("contour_confidence".into(), num(&self.contour_confidence));
        extra.insert(
            "automatic".into(),
            serde_json::json!({
                "method": self.method,
                "convention": convention,
                "low_confidence": self.low,
                "yaw_deg": yaw,
            }),
        );
    }
}

/// Places every landmark and contour of `cfg.convention` on `mesh` (+Y up; any turn about
/// +Y, scale and topology), each with a confidence.
///
/// # Errors
/// [`Error::Invalid`] when the mesh is not a humanoid the detector can follow (fewer than
/// five well-separated extremities, no gap between the legs, an arm that never joins the
/// torso): the message says which, and suggests placing the landmarks by hand.
///
/// # Performance
/// About 0.1-0.3 s for a 13k-vertex body on one core (BENCHMARKS.md, `## Automatic
/// landmarks`); linear in the mesh size apart from the sorts.
pub fn detect(mesh: &Mesh, cfg: &AutoConfig) -> Result<Detection> {
    if !(12..=40).contains(&cfg.contour_points) {
        return Err(Error::invalid(
            "automatic landmarks",
            format!(
                "{} points per contour asked for; contours have 12 to 40",
                cfg.contour_points
            ),
            "set contour_points between 12 and 40",
        ));
    }
    let body = Body::analyze(mesh)?;
    Ok(place_all(&body, cfg))
}

/// Applies `cfg.convention` to an analyzed body.
pub fn place_all(body: &Body, cfg: &AutoConfig) -> Detection {
    let s = &body.surface;
    let mut lm = Landmarks::default();
    let mut confidence = BTreeMap::new();
    for (name, probe) in &cfg.convention.landmarks {
        let (p, c) = body.place(probe);
        lm.landmarks
            .insert(name.clone(), Anchor::Point(s.to_world(&p)));
        confidence.insert(name.clone(), c.clamp(0.0, 1.0));
    }
    let mut contour_confidence = BTreeMap::new();
    for (name, cut) in &cfg.convention.contours {
        let (pts, c) = match body.cut(cut, cfg.contour_points) {
            Some(x) => x,
            None => continue,
        };
        lm.contours.insert(
            name.clone(),
            Contour::Points(pts.iter().map(|p| s.to_world(p)).collect()),
        );
        contour_confidence.insert(name.clone(), c.clamp(0.0, 1.0));
    }
    let mut low = low_confidence(&confidence, &contour_confidence, cfg.low_confidence);
    // A contour the convention has but no plane cut found is flagged, never silently gone.
    low.extend(
        cfg.convention
            .contours
            .keys()
            .filter(|n| !lm.contours.contains_key(*n))
            .map(|n| format!("contour:{n} (not found)")),
    );
    let mut d = Detection {
        landmarks: lm,
        confidence,
        contour_confidence,
        low,
        front: s.to_world(&Vec3::z()),
        height: s.height(),
        method: "detected".into(),
    };
    d.annotate(&cfg.convention.source);
    d
}

/// Names whose confidence is under `threshold`: landmarks, then contours as `contour:NAME`.
fn low_confidence(
    landmarks: &BTreeMap<String, Real>,
    contours: &BTreeMap<String, Real>,
    threshold: Real,
) -> Vec<String> {
    let under = |m: &BTreeMap<String, Real>| {
        m.iter()
            .filter(|(_, c)| **c < threshold)
            .map(|(n, _)| n.clone())
            .collect::<Vec<_>>()
    };
    let mut low = under(landmarks);
    low.extend(under(contours).into_iter().map(|n| format!("contour:{n}")));
    low
}
