//! Rigging a body of the reference's topology like the reference: its skeleton re-placed at
//! the joints the [`JointRegressor`] finds on the body, the reference's skin, clips and
//! landmarks carried over by vertex index. Synthesis rigs every body it makes this way, and
//! `populace rig` rigs a body that was made elsewhere from the same base mesh (a MakeHuman
//! export, a studio's morph of its base).

use crate::error::{Error, Result};
use crate::geom::{Real, Vec3};
use crate::landmarks::auto::same_topology;
use crate::model::Model;
use crate::rig::{JointRegressor, Pose, Rig};

/// A bone of a rigged body whose direction at rest is this far (degrees) from the reference's
/// is reported: on the 24 MakeHuman bodies at their own rest, every limb is within 6 degrees
/// of the reference's and the heaviest body's pelvis 13; their posed examples reach 12-30.
pub const POSED_DEGREES: Real = 15.0;

/// Shortest bone (m) whose direction [`Rigged::turned_bones`] looks at.
const MIN_BONE: Real = 0.05;

/// Rigs bodies of one reference's topology.
#[derive(Debug, Clone)]
pub struct Rigger {
    reference: Model,
    regressor: JointRegressor,
}

/// A rigged body and what was noticed while rigging it.
#[derive(Debug, Clone)]
pub struct Rigged {
    /// The rigged model.
    pub model: Model,
    /// Bones whose rest direction is more than [`POSED_DEGREES`] from the reference's, with
    /// the angle: a sign that the body was not given at the reference's rest pose.
    pub turned_bones: Vec<(String, Real)>,
}

impl Rigger {
    /// A rigger for `reference`'s topology (the regressor is learned from its rest pose).
    ///
    /// # Errors
    /// [`Error::Invalid`] when the reference has no rig.
    pub fn new(reference: Model) -> Result<Rigger> {
        let rig = reference.require_rig()?;
        let rest = rig.deform(&reference.mesh.positions, &Pose::rest(&rig.skeleton));
        let regressor = JointRegressor::learn(rig, &rest);
        Ok(Rigger {
            reference,
            regressor,
        })
    }

    /// The reference.
    pub fn reference(&self) -> &Model {
        &self.reference
    }

    /// The joint regressor.
    pub fn regressor(&self) -> &JointRegressor {
        &self.regressor
    }

    /// Rigs `positions` (the reference's topology, at its rest pose) like the reference.
    ///
    /// # Errors
    /// [`Error::Invalid`] when the vertex count differs or the re-placed skeleton is
    /// degenerate.
    ///
    /// # Performance
    /// The joint rings plus a copy of the reference's skin and clips: about a millisecond for
    /// the 13k-vertex MakeHuman reference.
    pub fn rig(&self, positions: Vec<Vec3>, name: &str) -> Result<Model> {
        let rig = self.reference.require_rig()?;
        let joints = self.regressor.apply(&positions);
        let mut m = Model {
            name: name.to_string(),
            mesh: self.reference.mesh.with_positions(positions)?,
            rig: Some(Rig::new(
                rig.skeleton.with_heads(&joints)?,
                rig.skin.clone(),
            )?),
            clips: self.reference.clips.clone(),
            landmarks: self.reference.landmarks.clone(),
            morphs: Vec::new(),
            notes: Vec::new(),
            // The reference's split vertices, UVs and materials: the body is textured like it.
            layout: self.reference.layout.clone(),
            look: self.reference.look.clone(),
        };
        if let Some(lm) = &mut m.landmarks {
            lm.annotations.clear();
        }
        Ok(m)
    }

    /// Rigs a body given as a model: it must have the reference's topology (as many vertices,
    /// in the same order, most edges between the same indices). The body's own annotations
    /// are kept; its landmarks and contours become the reference's (by vertex index, exact on
    /// a body of this topology).
    ///
    /// # Errors
    /// [`Error::Invalid`] for a body of another topology (it must be normalized first) or
    /// with a degenerate skeleton.
    pub fn rig_model(&self, body: &Model) -> Result<Rigged> {
        let (nv, rv) = (body.mesh.vertex_count(), self.reference.mesh.vertex_count());
        if nv != rv || !same_topology(&self.reference.mesh, &body.mesh) {
            let why = if nv != rv {
                format!("it has {nv} vertices, the reference {rv}")
            } else {
                format!("it has the reference's {nv} vertices but not its faces")
            };
            return Err(Error::invalid(
                format!("body {:?}", body.name),
                format!("is not in the reference's topology: {why}"),
                "rig needs a body made from the reference's mesh (same vertices in the same order); \
                 bring any other body to it first with `populace normalize --reference REF --out DIR BODY`",
            ));
        }
        let mut model = self.rig(body.mesh.positions.clone(), &body.name)?;
        if let (Some(lm), Some(given)) = (&mut model.landmarks, &body.landmarks) {
            lm.annotations = given.annotations.clone();
        }
        let turned_bones = self.turned_bones(&model);
        Ok(Rigged {
            model,
            turned_bones,
        })
    }

    /// Bones of `model` (rigged by [`Rigger::rig`]) whose direction from their head to their
    /// children's heads is more than [`POSED_DEGREES`] from the reference's.
    fn turned_bones(&self, model: &Model) -> Vec<(String, Real)> {
        let (Some(ours), Ok(theirs)) = (&model.rig, self.reference.require_rig()) else {
            return Vec::new();
        };
        let (a, b) = (&ours.skeleton, &theirs.skeleton);
        let (ha, hb) = (a.rest_heads(), b.rest_heads());
        let mut worst: std::collections::BTreeMap<usize, Real> = Default::default();
        for (c, bone) in a.bones().iter().enumerate() {
            let Some(p) = bone.parent else { continue };
            let (da, db) = (ha[c] - ha[p], hb[c] - hb[p]);
            // Fingers and toes are too short for their direction to say much.
            if da.norm() < MIN_BONE || db.norm() < MIN_BONE || a.bones()[p].parent.is_none() {
                continue;
            }
            let deg = da.angle(&db).to_degrees();
            if deg > POSED_DEGREES {
                let w = worst.entry(p).or_default();
                *w = w.max(deg);
            }
        }
        let mut out: Vec<(String, Real)> = worst
            .into_iter()
            .map(|(p, deg)| (a.bones()[p].name.clone(), deg))
            .collect();
        out.sort_by(|x, y| y.1.total_cmp(&x.1));
        out
    }
}
