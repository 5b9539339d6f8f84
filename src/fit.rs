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
//!    bone stretches and overall scale (shape) and removing rotations (pose); then the blend
//!    regions, where inverse skinning is not exact, re-shaped after the reference ([`blends`]).

pub mod blends;
pub mod confidence;
pub mod markers;
pub mod mesh_fit;
pub mod pose_solve;
pub mod powell;
pub mod refine;
pub mod relax;
pub mod report;
pub mod rings;
pub mod similarity;
pub mod skeleton;
pub mod unpose;

use crate::bvh::Bvh;
use crate::error::{Error, Result};
use crate::geom::{Real, Vec3};
use crate::job::Job;
use crate::landmarks::{Anchor, Contour, Landmarks, Plane};
use crate::model::Model;
use crate::rig::{Pose, Rig};
use markers::Marker;
use mesh_fit::{ContourTarget, MeshFitConfig};
use report::{DistanceStats, FitReport};
use similarity::Similarity;
use skeleton::SkeletonFitConfig;
use std::time::Instant;

/// Settings of [`normalize`].
#[derive(Debug, Clone, Default)]
pub struct FitConfig {
    /// Skeleton fit settings.
    pub skeleton: SkeletonFitConfig,
    /// Mesh fit settings.
    pub mesh: MeshFitConfig,
    /// The pose fitted again to the whole fitted surface, bones turning only, before unposing.
    pub refine: refine::RefineConfig,
    /// Blend-region relaxation after unposing.
    pub blends: blends::BlendConfig,
}

/// One normalized example.
#[derive(Debug, Clone)]
pub struct Normalized {
    /// The example's name.
    pub name: String,
    /// The example's shape in the reference's topology and rest pose, standing on the
    /// reference's ground: what PCA analyzes.
    pub rest: Vec<Vec3>,
    /// The fitted reference in the example's own frame and pose (for comparing with it).
    pub fitted: Vec<Vec3>,
    /// The fitted pose (reference frame; rotations are the example's pose).
    pub pose: Pose,
    /// Joint heads of the normalized body at rest.
    pub joints: Vec<Vec3>,
    /// The example's annotations, carried to the normalized model.
    pub annotations: std::collections::BTreeMap<String, Real>,
    /// Quality report.
    pub report: FitReport,
}

impl Normalized {
    /// The normalized model: the reference's topology, skin, clips and landmarks with this
    /// example's rest shape, a skeleton re-placed at its joints, and its annotations.
    ///
    /// # Errors
    /// [`Error::Invalid`] when `reference` is not the reference this was fitted with.
    pub fn model(&self, reference: &Model) -> Result<Model> {
        let rig = reference.require_rig()?;
        let mut m = reference.clone();
        m.name = self.name.clone();
        m.mesh = reference.mesh.with_positions(self.rest.clone())?;
        m.rig = Some(Rig::new(
            rig.skeleton.with_heads(&self.joints)?,
            rig.skin.clone(),
        )?);
        m.morphs.clear();
        m.notes.clear();
        if let Some(lm) = &mut m.landmarks {
            lm.annotations = self.annotations.clone();
        }
        Ok(m)
    }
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
    let lms = markers::landmarks(rl, rest, el, &example.mesh.positions);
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
    let contours = markers::contours(
        &markers::Side {
            landmarks: rl,
            positions: &rest_posed,
            triangles: &reference.mesh.triangles,
        },
        (el, &example.mesh.positions),
        &sim.rotation,
        CONTOUR_MARKER_WEIGHT,
    );
    let mk: Vec<Marker> = lms
        .into_iter()
        .chain(contours)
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

/// Normalizes `example` with `reference` (steps 1-4) and measures the result.
///
/// # Errors
/// As [`fit_pose`]; [`Error::Invalid`] for an unusable example mesh; [`Error::Cancelled`].
///
/// # Performance
/// A 1.2k-vertex reference onto a 13k-vertex example: well under a second on one core
/// (BENCHMARKS.md, `populace bench normalize`).
pub fn normalize(
    reference: &Model,
    example: &Model,
    cfg: &FitConfig,
    job: &Job,
) -> Result<Normalized> {
    let t0 = Instant::now();
    example
        .mesh
        .ensure_usable(&format!("example {}", example.name))?;
    let rig = reference.require_rig()?;
    let pf = fit_pose(reference, example, cfg, job)?;
    let t1 = Instant::now();
    let sim = pf.similarity;
    let ex_pos: Vec<Vec3> = example
        .mesh
        .positions
        .iter()
        .map(|p| sim.rigid_inverse(p))
        .collect();
    let bvh = Bvh::new(&ex_pos, &example.mesh.triangles).map_err(|e| e.in_file(&example.name))?;
    let rl = reference.require_landmarks()?;
    let el = example.require_landmarks()?;
    let contours = contour_targets(rl, el, &example.mesh.positions, &sim);
    let landmarks: Vec<(u32, Vec3)> = pf
        .markers
        .iter()
        .filter(|m| m.verts.len() == 1)
        .map(|m| (m.verts[0].0, m.target))
        .collect();
    let edges = reference.mesh.edges();
    let input = mesh_fit::MeshFitInput {
        start: &pf.posed,
        tris: &reference.mesh.triangles,
        edges: &edges,
        bvh: &bvh,
        contours: &contours,
        landmarks: &landmarks,
    };
    let mf = mesh_fit::fit(&input, &cfg.mesh, job)?;
    let t2 = Instant::now();

    let back = to_rest(reference, &edges, &pf, &mf.positions, cfg, job)?;
    let (pose, rest, joints) = (back.pose, back.rest, back.joints);
    let (pose_bones, pose_rms) = confidence::pose_confidence(
        rig,
        &reference.mesh.positions,
        &mf.positions,
        &pose,
        &pf.markers,
    );

    // Quality.
    let to_ex: Vec<Real> = bvh
        .closest_many(&mf.positions)
        .iter()
        .map(|h| h.distance())
        .collect();
    let fitted_bvh =
        Bvh::new(&mf.positions, &reference.mesh.triangles).map_err(|e| e.in_file(&example.name))?;
    let from_ex: Vec<Real> = fitted_bvh
        .closest_many(&ex_pos)
        .iter()
        .map(|h| h.distance())
        .collect();
    let lm_sq: Vec<Real> = landmarks
        .iter()
        .map(|(v, p)| (mf.positions[*v as usize] - p).norm_squared())
        .collect();
    let fitted: Vec<Vec3> = mf
        .positions
        .iter()
        .map(|p| sim.rotation * p + sim.translation)
        .collect();
    let report = FitReport {
        name: example.name.clone(),
        landmarks: landmarks.len(),
        contours: contours.len(),
        landmark_source: "sidecar".into(),
        low_confidence: Vec::new(),
        yaw_deg: sim.yaw_degrees(),
        scale: sim.scale,
        landmark_rms_mm: (lm_sq.iter().sum::<Real>() / lm_sq.len().max(1) as Real).sqrt() * 1e3,
        to_example: DistanceStats::of(&to_ex),
        from_example: DistanceStats::of(&from_ex),
        flips: mf.flips,
        skeleton_sweeps: pf.errors.len().saturating_sub(1),
        skeleton_errors_mm: pf.errors.iter().map(|e| e * 1e3).collect(),
        mesh_iterations: mf.iterations,
        mesh_errors: mf.errors.clone(),
        seconds: [
            (t1 - t0).as_secs_f64(),
            (t2 - t1).as_secs_f64(),
            t0.elapsed().as_secs_f64(),
        ],
        pose_surface_rms_mm: pose_rms,
        pose: pose_bones,
        settings: report::FitSettings::of(cfg),
    };
    Ok(Normalized {
        name: example.name.clone(),
        rest,
        fitted,
        pose,
        joints,
        annotations: el.annotations.clone(),
        report,
    })
}

/// A fitted surface brought back to the reference's rest pose (step 4).
#[derive(Debug, Clone)]
pub struct BackToRest {
    /// The pose refined against the fitted surface (what was undone).
    pub pose: Pose,
    /// The body at rest, standing on the reference's ground.
    pub rest: Vec<Vec3>,
    /// Its joint heads, from the regressor learned on the reference.
    pub joints: Vec<Vec3>,
}

/// Step 4 of [`normalize`] for any `fitted` surface in the reference's topology and the skeleton
/// fit's frame (`edges`: the reference's, as [`crate::Mesh::edges`] gives them, computed once by
/// the caller): the pose fitted again to every vertex, inverse skinning, the blend regions, the
/// reference's ground. Public so that the unposing can be measured alone, from a fitted surface
/// whose correspondence is known (the pose series in the reference's own topology).
///
/// # Errors
/// [`Error::Invalid`] when the reference has no rig or landmarks; [`Error::Cancelled`].
pub fn to_rest(
    reference: &Model,
    edges: &[(u32, u32)],
    pf: &PoseFit,
    fitted: &[Vec3],
    cfg: &FitConfig,
    job: &Job,
) -> Result<BackToRest> {
    let rig = reference.require_rig()?;
    let rl = reference.require_landmarks()?;
    let rest_ref = rig.deform(&reference.mesh.positions, &Pose::rest(&rig.skeleton));
    let knees = refine::knees(rig, rl, &rest_ref);
    let pose = refine::refine(
        rig,
        &reference.mesh.positions,
        fitted,
        &pf.pose,
        &pf.markers,
        &knees,
        &cfg.refine,
        &cfg.skeleton,
        job,
    )?;
    let regressor = crate::rig::JointRegressor::learn(rig, &rest_ref);
    let mut rest = unpose::unpose(rig, fitted, &pose);
    blends::relax(rig, &rest_ref, edges, &mut rest, &cfg.blends);
    let feet = feet_vertices(rl);
    let ground = unpose::ground_height(&rest_ref, &feet);
    unpose::stand_on(&mut rest, &feet, ground);
    // The normalized body's own joints, from the regressor learned on the reference (the
    // fitted skeleton's stretches only approximate where its joints are).
    let joints = regressor.apply(&rest);
    Ok(BackToRest { pose, rest, joints })
}

/// Reference vertices of the heel and toe landmarks (the feet a body stands on).
fn feet_vertices(lm: &Landmarks) -> Vec<u32> {
    ["l_heel", "r_heel", "l_toe", "r_toe"]
        .iter()
        .filter_map(|n| match lm.landmarks.get(*n) {
            Some(Anchor::Vertex(v)) => Some(*v),
            _ => None,
        })
        .collect()
}

/// The reference's contours (by vertex) paired with the example's contour planes.
fn contour_targets(
    rl: &Landmarks,
    el: &Landmarks,
    ex_positions: &[Vec3],
    sim: &Similarity,
) -> Vec<ContourTarget> {
    rl.contours
        .iter()
        .filter_map(|(name, c)| {
            let Contour::Vertices(v) = c else { return None };
            let pts: Vec<Vec3> = el
                .contour_points(name, ex_positions)?
                .iter()
                .map(|p| sim.rigid_inverse(p))
                .collect();
            Plane::fit(&pts).map(|plane| ContourTarget {
                vertices: v.clone(),
                plane,
            })
        })
        .collect()
}
