//! Bones and their rest transforms.

use crate::error::{Error, Result};
use crate::geom::{Mat4, Quat, Real, Vec3, translation_of};
use nalgebra as na;

/// A local transform: translation, rotation, scale (`T * R * S`), as in a glTF node.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transform {
    /// Offset from the parent's origin, in the parent's frame.
    pub translation: Vec3,
    /// Rotation relative to the parent.
    pub rotation: Quat,
    /// Scale along the local axes.
    pub scale: Vec3,
}

impl Default for Transform {
    fn default() -> Self {
        Transform {
            translation: Vec3::zeros(),
            rotation: Quat::identity(),
            scale: Vec3::repeat(1.0),
        }
    }
}

impl Transform {
    /// A pure translation.
    pub fn from_translation(t: Vec3) -> Self {
        Transform {
            translation: t,
            ..Default::default()
        }
    }

    /// The matrix `T * R * S`.
    pub fn matrix(&self) -> Mat4 {
        let mut m = self.rotation.to_homogeneous();
        for c in 0..3 {
            for r in 0..3 {
                m[(r, c)] *= self.scale[c];
            }
        }
        m[(0, 3)] = self.translation.x;
        m[(1, 3)] = self.translation.y;
        m[(2, 3)] = self.translation.z;
        m
    }

    /// Decomposes an affine matrix without shear into `T * R * S` (a negative determinant is
    /// put into the x scale).
    pub fn from_matrix(m: &Mat4) -> Self {
        let t = translation_of(m);
        let lin = m.fixed_view::<3, 3>(0, 0).into_owned();
        let mut s = Vec3::new(
            lin.column(0).norm(),
            lin.column(1).norm(),
            lin.column(2).norm(),
        );
        if lin.determinant() < 0.0 {
            s.x = -s.x;
        }
        let mut r = lin;
        for c in 0..3 {
            if s[c].abs() > 0.0 {
                let col = r.column(c) / s[c];
                r.set_column(c, &col);
            }
        }
        let rot = na::Rotation3::from_matrix_eps(&r, 1e-12, 32, na::Rotation3::identity());
        Transform {
            translation: t,
            rotation: Quat::from_rotation_matrix(&rot),
            scale: s,
        }
    }
}

/// One bone (a glTF joint).
#[derive(Debug, Clone, PartialEq)]
pub struct Bone {
    /// Unique name (the glTF node name; animation channels are matched by it on export).
    pub name: String,
    /// Index of the parent bone, if any.
    pub parent: Option<usize>,
    /// Rest transform relative to the parent.
    pub rest: Transform,
}

/// A hierarchy of bones with their rest pose and inverse bind matrices.
///
/// Bone order is the file's joint order (skin weights index it); [`Skeleton::order`] gives a
/// parents-first traversal.
#[derive(Debug, Clone, PartialEq)]
pub struct Skeleton {
    bones: Vec<Bone>,
    /// World transform of the (non-bone) frame the root bones hang from.
    frame: Mat4,
    inverse_bind: Vec<Mat4>,
    order: Vec<usize>,
    children: Vec<Vec<usize>>,
    rest_world: Vec<Mat4>,
    axes: Vec<Vec3>,
}

impl Skeleton {
    /// Builds a skeleton; `inverse_bind` of `None` binds the mesh in the rest pose
    /// (each IBM is the inverse of the bone's rest world matrix).
    ///
    /// # Errors
    /// [`Error::Invalid`] for an empty skeleton, a parent index out of range, a cycle, a
    /// duplicate name, or an inverse bind count that differs from the bone count.
    pub fn new(bones: Vec<Bone>, frame: Mat4, inverse_bind: Option<Vec<Mat4>>) -> Result<Self> {
        let n = bones.len();
        let bad =
            |msg: String| Error::invalid("skeleton", msg, "fix the rig in the modelling tool");
        if n == 0 {
            return Err(bad("the skeleton has no bones".into()));
        }
        let mut names = std::collections::HashSet::new();
        for b in &bones {
            if !names.insert(b.name.as_str()) {
                return Err(bad(format!("two bones are named {:?}", b.name)));
            }
        }
        let mut children = vec![Vec::new(); n];
        for (i, b) in bones.iter().enumerate() {
            if let Some(p) = b.parent {
                if p >= n || p == i {
                    return Err(bad(format!("bone {:?} has parent index {p}", b.name)));
                }
                children[p].push(i);
            }
        }
        let mut order = Vec::with_capacity(n);
        let mut stack: Vec<usize> = (0..n)
            .filter(|&i| bones[i].parent.is_none())
            .rev()
            .collect();
        while let Some(b) = stack.pop() {
            order.push(b);
            stack.extend(children[b].iter().rev());
        }
        if order.len() != n {
            return Err(bad("the bone hierarchy has a cycle".into()));
        }
        let mut rest_world = vec![Mat4::identity(); n];
        for &b in &order {
            let parent = bones[b].parent.map_or(frame, |p| rest_world[p]);
            rest_world[b] = parent * bones[b].rest.matrix();
        }
        let inverse_bind = match inverse_bind {
            Some(ibm) if ibm.len() != n => {
                return Err(bad(format!(
                    "{} inverse bind matrices for {n} bones",
                    ibm.len()
                )));
            }
            Some(ibm) => ibm,
            None => rest_world
                .iter()
                .map(|m| m.try_inverse().unwrap_or_else(Mat4::identity))
                .collect(),
        };
        let mut s = Skeleton {
            bones,
            frame,
            inverse_bind,
            order,
            children,
            rest_world,
            axes: Vec::new(),
        };
        let (heads, tails) = (s.rest_heads(), s.rest_tails());
        s.axes = (0..n)
            .map(|b| {
                let lin = s.rest_world[b].fixed_view::<3, 3>(0, 0).into_owned();
                let inv = lin
                    .try_inverse()
                    .unwrap_or_else(crate::geom::Mat3::identity);
                (inv * (tails[b] - heads[b]))
                    .try_normalize(1e-12)
                    .unwrap_or_else(Vec3::y)
            })
            .collect();
        Ok(s)
    }

    /// Number of bones.
    pub fn bone_count(&self) -> usize {
        self.bones.len()
    }

    /// The bones, in joint order.
    pub fn bones(&self) -> &[Bone] {
        &self.bones
    }

    /// The world frame the roots hang from (identity unless the file nests the skeleton).
    pub fn frame(&self) -> &Mat4 {
        &self.frame
    }

    /// Inverse bind matrices, in joint order.
    pub fn inverse_bind(&self) -> &[Mat4] {
        &self.inverse_bind
    }

    /// Bone indices with every parent before its children.
    pub fn order(&self) -> &[usize] {
        &self.order
    }

    /// Children of bone `b`.
    pub fn children(&self, b: usize) -> &[usize] {
        &self.children[b]
    }

    /// Index of the bone named `name`.
    pub fn find(&self, name: &str) -> Option<usize> {
        self.bones.iter().position(|b| b.name == name)
    }

    /// Rest world matrices.
    pub fn rest_world(&self) -> &[Mat4] {
        &self.rest_world
    }

    /// Each bone's direction (head to tail) as a unit vector in the bone's own local frame: the
    /// axis along which the thesis's bone scaling stretches.
    pub fn axes(&self) -> &[Vec3] {
        &self.axes
    }

    /// Rest world position of every bone's head (its origin).
    pub fn rest_heads(&self) -> Vec<Vec3> {
        self.rest_world.iter().map(translation_of).collect()
    }

    /// Rest world position of every bone's tail: the mean of its children's heads, or for a
    /// leaf its head extended along the parent direction by 60% of the parent's length (a
    /// nominal length: glTF stores no tails).
    pub fn rest_tails(&self) -> Vec<Vec3> {
        let heads = self.rest_heads();
        let mut tails = heads.clone();
        for &b in self.order.iter().rev() {
            let ch = &self.children[b];
            if !ch.is_empty() {
                let sum: Vec3 = ch.iter().map(|&c| heads[c]).sum();
                tails[b] = sum / ch.len() as Real;
            }
        }
        for b in 0..self.bones.len() {
            if self.children[b].is_empty() {
                if let Some(p) = self.bones[b].parent {
                    let dir = heads[b] - heads[p];
                    tails[b] = heads[b] + dir * 0.6;
                } else {
                    tails[b] = heads[b] + Vec3::new(0.0, 0.1, 0.0);
                }
            }
        }
        tails
    }

    /// Depth of each bone (roots are 0).
    pub fn depths(&self) -> Vec<usize> {
        let mut d = vec![0; self.bones.len()];
        for &b in &self.order {
            if let Some(p) = self.bones[b].parent {
                d[b] = d[p] + 1;
            }
        }
        d
    }

    /// All descendants of `b` (not including `b`), parents first.
    pub fn descendants(&self, b: usize) -> Vec<usize> {
        let mut out = Vec::new();
        let mut stack: Vec<usize> = self.children[b].iter().rev().copied().collect();
        while let Some(c) = stack.pop() {
            out.push(c);
            stack.extend(self.children[c].iter().rev());
        }
        out
    }

    /// A copy with other rest transforms (same hierarchy), binding in the new rest pose.
    ///
    /// # Errors
    /// As [`Skeleton::new`], and when the count differs.
    pub fn with_rest(&self, rest: Vec<Transform>) -> Result<Skeleton> {
        if rest.len() != self.bones.len() {
            return Err(Error::invalid(
                "skeleton",
                format!(
                    "{} rest transforms for {} bones",
                    rest.len(),
                    self.bones.len()
                ),
                "give one transform per bone",
            ));
        }
        let bones = self
            .bones
            .iter()
            .zip(rest)
            .map(|(b, r)| Bone {
                rest: r,
                ..b.clone()
            })
            .collect();
        Skeleton::new(bones, self.frame, None)
    }

    /// A copy whose rest pose puts each bone's head at `heads` (world positions), keeping the
    /// rest rotations and unit scales, and binding in that new rest pose. This is how a body of
    /// other proportions gets its own skeleton (normalized examples, synthesized bodies).
    ///
    /// # Errors
    /// [`Error::Invalid`] when the count differs from the bone count.
    pub fn with_heads(&self, heads: &[Vec3]) -> Result<Skeleton> {
        if heads.len() != self.bones.len() {
            return Err(Error::invalid(
                "skeleton",
                format!(
                    "{} joint positions for {} bones",
                    heads.len(),
                    self.bones.len()
                ),
                "give one position per bone",
            ));
        }
        // World rotation of every bone at rest, without scale.
        let rot: Vec<crate::geom::Mat3> = self
            .rest_world
            .iter()
            .map(|m| {
                let t = Transform::from_matrix(m);
                *t.rotation.to_rotation_matrix().matrix()
            })
            .collect();
        let frame_inv = self.frame.try_inverse().unwrap_or_else(Mat4::identity);
        let rest = (0..self.bones.len())
            .map(|b| {
                let translation = match self.bones[b].parent {
                    Some(p) => rot[p].transpose() * (heads[b] - heads[p]),
                    None => crate::geom::transform_point(&frame_inv, &heads[b]),
                };
                Transform {
                    translation,
                    rotation: self.bones[b].rest.rotation,
                    scale: Vec3::repeat(1.0),
                }
            })
            .collect();
        self.with_rest(rest)
    }

    /// A text tree of the bones (two spaces per level), for `inspect`.
    pub fn tree(&self) -> String {
        let depth = self.depths();
        let heads = self.rest_heads();
        let mut s = String::new();
        for &b in &self.order {
            let h = heads[b];
            s.push_str(&format!(
                "{}{} ({:.3}, {:.3}, {:.3})\n",
                "  ".repeat(depth[b]),
                self.bones[b].name,
                h.x,
                h.y,
                h.z
            ));
        }
        s
    }
}

#[cfg(test)]
pub(crate) mod fixtures {
    use super::*;

    /// A 3-bone chain along +Y: root at the origin, 1 m bones.
    pub fn chain3() -> Skeleton {
        let bone = |name: &str, parent: Option<usize>, y: f64| Bone {
            name: name.into(),
            parent,
            rest: Transform::from_translation(Vec3::new(0.0, y, 0.0)),
        };
        Skeleton::new(
            vec![
                bone("root", None, 0.0),
                bone("mid", Some(0), 1.0),
                bone("tip", Some(1), 1.0),
            ],
            Mat4::identity(),
            None,
        )
        .unwrap()
    }
}

#[cfg(test)]
mod tests {
    use super::fixtures::chain3;
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn transform_round_trip() {
        let t = Transform {
            translation: Vec3::new(1.0, 2.0, 3.0),
            rotation: Quat::from_euler_angles(0.3, -0.2, 1.0),
            scale: Vec3::new(2.0, 0.5, 1.5),
        };
        let back = Transform::from_matrix(&t.matrix());
        assert_relative_eq!(back.matrix(), t.matrix(), epsilon = 1e-9);
    }

    #[test]
    fn chain_heads_tails_and_order() {
        let s = chain3();
        assert_eq!(s.order(), &[0, 1, 2]);
        assert_relative_eq!(s.rest_heads()[2], Vec3::new(0.0, 2.0, 0.0));
        assert_relative_eq!(s.rest_tails()[0], Vec3::new(0.0, 1.0, 0.0));
        assert_relative_eq!(s.rest_tails()[2], Vec3::new(0.0, 2.6, 0.0));
        assert_eq!(s.descendants(0), vec![1, 2]);
        assert!(s.tree().contains("    tip"));
    }

    #[test]
    fn rejects_cycles_and_duplicates() {
        let b = |n: &str, p| Bone {
            name: n.into(),
            parent: p,
            rest: Transform::default(),
        };
        assert!(
            Skeleton::new(
                vec![b("a", Some(1)), b("b", Some(0))],
                Mat4::identity(),
                None
            )
            .is_err()
        );
        assert!(
            Skeleton::new(vec![b("a", None), b("a", Some(0))], Mat4::identity(), None).is_err()
        );
        assert!(Skeleton::new(vec![], Mat4::identity(), None).is_err());
    }
}
