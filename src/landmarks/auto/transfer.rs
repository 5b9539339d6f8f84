//! Landmarks carried over from a rigged reference: the detected landmarks and contours drive
//! the normalizer's similarity and skeleton fit ([`crate::fit::fit_pose`]); the reference's
//! own landmark vertices, posed by the fitted skeleton, are then snapped to the example's
//! surface, and its contours are cut through the example on their posed planes.

use super::body::Body;
use super::section::around;
use super::{AutoConfig, Detection, place_all};
use crate::error::Result;
use crate::fit::{self, FitConfig};
use crate::geom::{Real, Vec3};
use crate::job::Job;
use crate::landmarks::{Anchor, Contour, Landmarks, Plane};
use crate::mesh::Mesh;
use crate::model::Model;
use std::collections::BTreeMap;

/// How far (fraction of height) a carried landmark may land from the detected one before its
/// confidence halves.
const AGREEMENT: Real = 0.02;

/// Detects the landmarks of `mesh` with `cfg`, fits the rigged `reference` to them, and
/// returns the reference's landmarks and contours carried onto `mesh`. Each confidence is the
/// detected one, lowered where the carried landmark disagrees with the detected one.
///
/// # Errors
/// As [`super::detect`]; [`crate::Error::Invalid`] when the reference has no rig or no
/// landmarks; [`crate::Error::Cancelled`].
///
/// # Performance
/// The detection plus one skeleton fit: about 0.5-1.5 s for a 13k-vertex example with the
/// 1.2k-vertex reference (BENCHMARKS.md, `## Automatic landmarks`).
pub fn transfer(reference: &Model, mesh: &Mesh, cfg: &AutoConfig, job: &Job) -> Result<Detection> {
    let body = Body::analyze(mesh)?;
    let detected = place_all(&body, cfg);
    job.check()?;
    let rl = reference.require_landmarks()?;
    reference.require_rig()?;
    let mut example = Model::new("example", mesh.clone());
    example.landmarks = Some(detected.landmarks.clone());
    let pf = fit::fit_pose(reference, &example, &FitConfig::default(), job)?;
    let sim = pf.similarity;
    let to_example = |p: &Vec3| sim.rotation * p + sim.translation;
    let s = &body.surface;
    let to_body = s.rotation.transpose();
    let h = s.height();
    let nearest_ref =
        |p: &Vec3| crate::geom::nearest_index(&reference.mesh.positions, p).unwrap_or(0);
    let vertex_of = |a: &Anchor| match a {
        Anchor::Vertex(v) => *v as usize,
        Anchor::Point(p) => nearest_ref(p),
    };
    let mut lm = Landmarks::default();
    let mut confidence = BTreeMap::new();
    for (name, a) in &rl.landmarks {
        let v = vertex_of(a);
        let Some(p) = pf.posed.get(v) else { continue };
        // Snap onto the example in the detector's frame, where its tree lives.
        let q = s.bvh.closest(&(to_body * to_example(p))).point;
        let w = s.to_world(&q);
        let c = match (
            detected.landmarks.point(name, &[]),
            detected.confidence.get(name),
        ) {
            (Some(d), Some(&c)) => {
                let r = (w - d).norm() / (AGREEMENT * h);
                c * (0.5 + 0.5 * (-0.5 * r * r).exp())
            }
            _ => 0.5,
        };
        lm.landmarks.insert(name.clone(), Anchor::Point(w));
        confidence.insert(name.clone(), c);
    }
    let mut contour_confidence = BTreeMap::new();
    for (name, c) in &rl.contours {
        let ring: Vec<Vec3> = match c {
            Contour::Vertices(v) => v
                .iter()
                .filter_map(|&i| pf.posed.get(i as usize))
                .map(|p| to_body * to_example(p))
                .collect(),
            Contour::Points(p) => p
                .iter()
                .filter_map(|q| pf.posed.get(nearest_ref(q)))
                .map(|p| to_body * to_example(p))
                .collect(),
        };
        let Some(plane) = Plane::fit(&ring) else {
            continue;
        };
        let pieces = body.slicer.pieces(s, &plane, &plane.point, 0.3 * h);
        let Some(k) = around(&pieces, &plane.point) else {
            continue;
        };
        let piece = &pieces[k];
        let pts: Vec<Vec3> = piece
            .resample(cfg.contour_points)
            .iter()
            .map(|p| s.to_world(p))
            .collect();
        lm.contours.insert(name.clone(), Contour::Points(pts));
        let base = detected
            .contour_confidence
            .get(name)
            .copied()
            .unwrap_or(0.5);
        contour_confidence.insert(name.clone(), if piece.closed { base } else { 0.4 * base });
    }
    let low = super::low_confidence(&confidence, &contour_confidence, cfg.low_confidence);
    let mut d = Detection {
        landmarks: lm,
        confidence,
        contour_confidence,
        low,
        front: detected.front,
        height: detected.height,
        method: "transferred".into(),
    };
    d.annotate(&format!("{} (rough fit)", reference.name));
    Ok(d)
}

#[cfg(test)]
mod tests;
