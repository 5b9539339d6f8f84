//! Poses and posed skeletons.

use super::Skeleton;
use crate::geom::{Mat4, Quat, Real, Vec3, stretch_along, translation_of};

/// One bone's posed local transform, plus the thesis's stretch along the bone.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BonePose {
    /// Offset from the parent (the rest offset unless animated; only roots move in fitting).
    pub translation: Vec3,
    /// Local rotation relative to the parent.
    pub rotation: Quat,
    /// Local scale (glTF's per-axis scale; inherited by descendants).
    pub scale: Vec3,
    /// Thesis eq. 3.15-3.16: factor along the bone's own axis. Stretches this bone's vertices
    /// about its head and translates (never scales) its descendants.
    pub stretch: Real,
}

/// A pose: one [`BonePose`] per bone, in joint order.
#[derive(Debug, Clone, PartialEq)]
pub struct Pose {
    /// Per-bone local transforms.
    pub bones: Vec<BonePose>,
}

impl Pose {
    /// The rest pose of `skeleton`.
    pub fn rest(skeleton: &Skeleton) -> Pose {
        Pose {
            bones: skeleton
                .bones()
                .iter()
                .map(|b| BonePose {
                    translation: b.rest.translation,
                    rotation: b.rest.rotation,
                    scale: b.rest.scale,
                    stretch: 1.0,
                })
                .collect(),
        }
    }

    /// Thesis eqs. 3.13-3.14: moves bone `b` (in practice the root) by `t`, in its parent's
    /// frame; descendants follow.
    pub fn translate(&mut self, b: usize, t: &Vec3) {
        self.bones[b].translation += t;
    }

    /// Thesis eq. 3.17: rotates bone `b` about its head by `r`, expressed in its parent's frame;
    /// descendants follow.
    pub fn rotate(&mut self, b: usize, r: &Quat) {
        self.bones[b].rotation = r * self.bones[b].rotation;
    }

    /// Thesis eqs. 3.15-3.16: multiplies bone `b`'s stretch along its axis by `s`.
    pub fn stretch(&mut self, b: usize, s: Real) {
        self.bones[b].stretch *= s;
    }
}

/// World and skinning matrices of a skeleton in a pose.
#[derive(Debug, Clone)]
pub struct PosedSkeleton {
    /// World matrix of each bone's frame (what its children hang from).
    pub world: Vec<Mat4>,
    /// `world * stretch`: the frame the bone's own vertices move with.
    pub deform: Vec<Mat4>,
    /// Skinning matrices `deform_b * IBM_b`, mapping bind-space positions to posed world ones.
    pub skin: Vec<Mat4>,
}

impl PosedSkeleton {
    /// World position of every bone's head.
    pub fn heads(&self) -> Vec<Vec3> {
        self.world.iter().map(translation_of).collect()
    }

    /// The skinning matrices (one per bone).
    pub fn skin_matrices(&self) -> &[Mat4] {
        &self.skin
    }
}

impl Skeleton {
    /// Evaluates `pose` down the hierarchy.
    pub fn posed(&self, pose: &Pose) -> PosedSkeleton {
        let n = self.bone_count();
        let mut posed = PosedSkeleton {
            world: vec![Mat4::identity(); n],
            deform: vec![Mat4::identity(); n],
            skin: vec![Mat4::identity(); n],
        };
        for b in 0..n {
            if self.bones()[b].parent.is_none() {
                self.repose(pose, b, &mut posed);
            }
        }
        posed
    }

    /// Recomputes the matrices of bone `b` and its descendants in `posed` for `pose`, reading
    /// the (unchanged) parent of `b` from `posed`. The skeleton fit calls this for the subtree
    /// it is optimizing, so an evaluation costs the subtree, not the whole skeleton.
    pub fn repose(&self, pose: &Pose, b: usize, posed: &mut PosedSkeleton) {
        let axes = self.axes();
        let rest = |k: usize| BonePose {
            translation: self.bones()[k].rest.translation,
            rotation: self.bones()[k].rest.rotation,
            scale: self.bones()[k].rest.scale,
            stretch: 1.0,
        };
        let mut stack = vec![b];
        while let Some(k) = stack.pop() {
            let bp = pose.bones.get(k).copied().unwrap_or_else(|| rest(k));
            let mut offset = bp.translation;
            let parent = match self.bones()[k].parent {
                Some(p) => {
                    // The parent's stretch translates this bone instead of scaling it.
                    let ps = pose.bones.get(p).map_or(1.0, |q| q.stretch);
                    if ps != 1.0 {
                        offset = stretch_along(&axes[p], ps) * offset;
                    }
                    posed.world[p]
                }
                None => *self.frame(),
            };
            let local = super::Transform {
                translation: offset,
                rotation: bp.rotation,
                scale: bp.scale,
            }
            .matrix();
            posed.world[k] = parent * local;
            posed.deform[k] = posed.world[k];
            if bp.stretch != 1.0 {
                let mut st = Mat4::identity();
                st.fixed_view_mut::<3, 3>(0, 0)
                    .copy_from(&stretch_along(&axes[k], bp.stretch));
                posed.deform[k] = posed.world[k] * st;
            }
            posed.skin[k] = posed.deform[k] * self.inverse_bind()[k];
            stack.extend(self.children(k).iter().rev());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rig::skeleton::fixtures::chain3;
    use approx::assert_relative_eq;

    #[test]
    fn rest_pose_skins_to_identity() {
        let s = chain3();
        let posed = s.posed(&Pose::rest(&s));
        for m in posed.skin_matrices() {
            assert_relative_eq!(*m, Mat4::identity(), epsilon = 1e-12);
        }
    }

    #[test]
    fn rotation_moves_descendants_about_head() {
        let s = chain3();
        let mut p = Pose::rest(&s);
        p.rotate(
            1,
            &Quat::from_axis_angle(&Vec3::z_axis(), std::f64::consts::FRAC_PI_2),
        );
        let h = s.posed(&p).heads();
        assert_relative_eq!(h[1], Vec3::new(0.0, 1.0, 0.0), epsilon = 1e-12);
        assert_relative_eq!(h[2], Vec3::new(-1.0, 1.0, 0.0), epsilon = 1e-12);
    }

    #[test]
    fn stretch_translates_children_without_scaling_them() {
        let s = chain3();
        let mut p = Pose::rest(&s);
        p.stretch(1, 1.5);
        let posed = s.posed(&p);
        assert_relative_eq!(posed.heads()[2], Vec3::new(0.0, 2.5, 0.0), epsilon = 1e-12);
        let k = posed.skin_matrices();
        // A vertex half-way along bone 1 moves by (s - 1) * 0.5 along the bone (eq. 3.15).
        let v = crate::geom::transform_point(&k[1], &Vec3::new(0.2, 1.5, 0.0));
        assert_relative_eq!(v, Vec3::new(0.2, 1.75, 0.0), epsilon = 1e-12);
        // The child's own vertices are only translated.
        let v = crate::geom::transform_point(&k[2], &Vec3::new(0.2, 2.3, 0.0));
        assert_relative_eq!(v, Vec3::new(0.2, 2.8, 0.0), epsilon = 1e-12);
    }

    #[test]
    fn root_translation_moves_everything() {
        let s = chain3();
        let mut p = Pose::rest(&s);
        p.translate(0, &Vec3::new(1.0, 0.0, 0.0));
        let h = s.posed(&p).heads();
        assert_relative_eq!(h[2], Vec3::new(1.0, 2.0, 0.0), epsilon = 1e-12);
    }
}
