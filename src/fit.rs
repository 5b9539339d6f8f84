//! The normalizer (thesis 3.2): make the rigged reference take the shape of an example of any
//! topology, so that every example is expressed in the reference's vertices.
//!
//! 1. Similarity fit of the reference's landmarks onto the example's ([`similarity`]), so turned,
//!    offset or differently sized examples start close.
//! 2. Skeleton fit ([`skeleton`]): Powell's method per bone, top-down, over rotation and stretch
//!    (root: translation, rotation, scale), the mesh following by linear blend skinning.
//! 3. Mesh fit ([`mesh_fit`]): project every vertex to the closest point of the example's
//!    surface, relax under edge deformation and contour coplanarity (eqs. 3.10-3.12), repeat.
//! 4. Back to rest pose ([`unpose`]): inverse skinning by the fitted pose, keeping the fitted
//!    bone stretches and overall scale (shape) and removing rotations (pose).

pub mod markers;
pub mod powell;
pub mod similarity;
pub mod skeleton;
pub mod unpose;

use crate::error::{Error, Result};
use crate::geom::{Real, Vec3};
use crate::job::Job;
use crate::model::Model;
use crate::rig::Pose;
use markers::Marker;
use similarity::Similarity;
use skeleton::SkeletonFitConfig;

/// Settings of [`normalize`].
#[derive(Debug, Clone, Default)]
pub struct FitConfig {
    /// Skeleton fit settings.
    pub skeleton: SkeletonFitConfig,
}

/// Weight of a contour-centroid marker relative to a landmark in the skeleton fit.
pub const CONTOUR_MARKER_WEIGHT: Real = 1.0;

/// The skeleton-fitted state (steps 1 and 2).
#[derive(Debug, Clone)]
pub struct PoseFit {
    /// Example frame -> reference frame (rigid part of the similarity, inverted).
    pub similarity: Similarity,
    /// The fitted pose (in the reference frame).
    pub pose: Pose,
    /// The reference mesh deformed by `pose` (reference frame).
    pub posed: Vec<Vec3>,
    /// The markers (targets in the reference frame).
    pub markers: Vec<Marker>,
    /// Mean marker error per sweep (m).
    pub errors: Vec<Real>,
}

/// Steps 1-2: similarity and skeleton fit of `reference` onto `example`.
///
/// # Errors
/// [`Error::Invalid`] when the reference has no rig or landmarks, the example has no
/// landmarks, or fewer than 3 landmarks are shared; [`Error::Cancelled`].
pub fn fit_pose(reference: &Model, example: &Model, cfg: &FitConfig, job: &Job) -> Result<PoseFit> {
    let rig = reference.require_rig()?;
    let rl = reference.require_landmarks()?;
    let el = example.require_landmarks()?;
    let rest = &reference.mesh.positions;
    let rest_posed = rig.deform(rest, &Pose::rest(&rig.skeleton));
    let raw = markers::build(
        rl,
        rest,
        el,
        &example.mesh.positions,
        CONTOUR_MARKER_WEIGHT,
        &|p| *p,
    );
    let lms: Vec<&Marker> = raw.iter().filter(|m| m.verts.len() == 1).collect();
    if lms.len() < 3 {
        return Err(Error::invalid(
            format!("normalize {}", example.name),
            format!(
                "only {} landmarks are shared with the reference (need at least 3)",
                lms.len()
            ),
            "give the example the reference's landmark names (see `populace inspect` of both)",
        ));
    }
    let src: Vec<Vec3> = lms
        .iter()
        .map(|m| markers::position(m, &rest_posed))
        .collect();
    let dst: Vec<Vec3> = lms.iter().map(|m| m.target).collect();
    let w: Vec<Real> = lms.iter().map(|m| if m.core { 1.0 } else { 0.2 }).collect();
    let sim = similarity::fit(&src, &dst, &w).ok_or_else(|| {
        Error::invalid(
            format!("normalize {}", example.name),
            "the shared landmarks are degenerate (collinear or coincident)",
            "check the example's landmarks: they should span the body",
        )
    })?;
    let mk: Vec<Marker> = raw
        .into_iter()
        .map(|mut m| {
            m.target = sim.rigid_inverse(&m.target);
            m
        })
        .collect();
    let mut init = Pose::rest(&rig.skeleton);
    let sk = &rig.skeleton;
    let heads = sk.rest_heads();
    for (b, head) in heads.iter().enumerate() {
        if sk.bones()[b].parent.is_none() {
            // Scale about the origin (what the similarity found) = scale about the root's head
            // plus a shift of the root.
            init.bones[b].scale *= sim.scale;
            init.bones[b].translation += head * (sim.scale - 1.0);
        }
    }
    let fit = skeleton::fit(rig, rest, &mk, &init, &cfg.skeleton, job)?;
    let posed = rig.deform(rest, &fit.pose);
    Ok(PoseFit {
        similarity: sim,
        pose: fit.pose,
        posed,
        markers: mk,
        errors: fit.errors,
    })
}
