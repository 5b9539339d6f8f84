//! Skeletons, skin weights, poses and skeleton-driven deformation (linear blend skinning).
//!
//! Conventions (glTF's): a bone's local rest transform is `T * R * S` relative to its parent;
//! world matrices compose parent first; a vertex `v` in bind space deforms to
//! `v' = sum_b w_b * G_b * IBM_b * v`, where `G_b` is the bone's posed world matrix and `IBM_b`
//! its inverse bind matrix.
//!
//! The thesis's three skeleton operations (eqs. 3.13-3.18) are the degrees of freedom of a
//! [`Pose`]: a translation of the root, a rotation of any bone about its head, and a *stretch*
//! of a bone along its own direction that moves (but does not scale) its descendants.

mod anim;
mod pose;
mod regressor;
mod skeleton;
mod skin;

pub use anim::{Channel, ChannelValues, Clip, Interpolation};
pub use pose::{BonePose, Pose, PosedSkeleton};
pub use regressor::JointRegressor;
pub use skeleton::{Bone, Skeleton, Transform};
pub use skin::{MAX_INFLUENCES, SkinReport, SkinWeights};

use crate::error::{Error, Result};
use crate::geom::Vec3;

/// A skeleton and the skin weights that bind a mesh's vertices to it.
#[derive(Debug, Clone, PartialEq)]
pub struct Rig {
    /// The bones.
    pub skeleton: Skeleton,
    /// Per-vertex influences, indexing `skeleton`'s bones.
    pub skin: SkinWeights,
}

impl Rig {
    /// Builds a rig, checking that the weights index existing bones.
    ///
    /// # Errors
    /// [`Error::Invalid`] when a weight names a bone past the skeleton.
    pub fn new(skeleton: Skeleton, skin: SkinWeights) -> Result<Self> {
        if let Some(j) = skin.max_joint()
            && j as usize >= skeleton.bone_count()
        {
            return Err(Error::invalid(
                "rig",
                format!(
                    "skin weight names joint {j} but the skeleton has {} bones",
                    skeleton.bone_count()
                ),
                "export the skin together with its skeleton",
            ));
        }
        Ok(Rig { skeleton, skin })
    }

    /// Deforms `rest` (bind-space positions, one per skinned vertex) by `pose`.
    ///
    /// # Performance
    /// O(V * influences); 13k vertices with 4 influences take well under a millisecond.
    pub fn deform(&self, rest: &[Vec3], pose: &Pose) -> Vec<Vec3> {
        let posed = self.skeleton.posed(pose);
        self.skin.apply(rest, posed.skin_matrices())
    }
}
