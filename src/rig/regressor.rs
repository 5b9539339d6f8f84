//! Joint regression: where a body of the reference's topology has its joints.
//!
//! Learned from the reference alone. Each joint is tied to a ring of vertices around it: the
//! vertices skinned to the joint's bone or its parent that lie in a slab across the bone's axis
//! at the joint (the cross-section the joint sits in), or, where no such ring exists (the root
//! between the feet, a fingertip), its nearest vertices. A joint is the ring's centroid plus an
//! offset stored in units of the ring's spread along each axis, so a thicker limb or a deeper
//! torso moves its joint proportionally (the spine stays at the back of a growing belly).
//!
//! Bodies are compared in the rest pose, where the rings of every body in the topology share
//! the reference's orientation, so the spread is measured along the world axes. A root joint
//! outside the body (a game skeleton's root on the ground) keeps the reference's x and z and
//! stands on the body's soles.

use super::Rig;
use crate::geom::{Real, Vec3};

/// Fewest vertices a ring must have; fewer and the joint uses its nearest vertices instead.
const MIN_RING: usize = 8;
/// Nearest vertices used when there is no ring.
const NEAREST: usize = 12;
/// Smallest skin weight (on the bone or its parent) for a vertex to join a ring.
const RING_WEIGHT: Real = 0.2;
/// Half-thickness of the ring's slab, in bone lengths (at least 4 mm).
const SLAB: Real = 0.15;
/// Floor of a ring's spread (m), so a flat ring does not divide by zero.
const MIN_SPREAD: Real = 1e-3;

/// One joint's ring and offset.
#[derive(Debug, Clone, PartialEq)]
struct JointRing {
    vertices: Vec<u32>,
    /// Offset from the centroid, per axis, in units of the ring's spread on that axis.
    offset: Vec3,
    /// For a root outside the body (a game skeleton's root on the ground between the feet):
    /// its x and z, kept, and its height above the body's lowest point. It stays at the
    /// character's origin whatever the feet do, as MakeHuman's own root does.
    ground: Option<(Real, Real, Real)>,
}

/// Predicts joint positions from vertex positions (the reference's topology, rest pose).
#[derive(Debug, Clone, PartialEq)]
pub struct JointRegressor {
    joints: Vec<JointRing>,
}

/// The lowest height (y) of a body: where its soles stand.
fn floor(p: &[Vec3]) -> Real {
    p.iter().map(|q| q.y).fold(Real::INFINITY, Real::min)
}

fn centroid_spread(p: &[Vec3], idx: &[u32]) -> (Vec3, Vec3) {
    let n = idx.len().max(1) as Real;
    let c = idx.iter().map(|&i| p[i as usize]).sum::<Vec3>() / n;
    let var = idx
        .iter()
        .map(|&i| (p[i as usize] - c).component_mul(&(p[i as usize] - c)))
        .sum::<Vec3>()
        / n;
    (c, var.map(|v| v.sqrt().max(MIN_SPREAD)))
}

impl JointRegressor {
    /// Learns the regressor from `rig` and the reference's rest-pose vertex positions `rest`.
    pub fn learn(rig: &Rig, rest: &[Vec3]) -> JointRegressor {
        let sk = &rig.skeleton;
        let heads = sk.rest_heads();
        let tails = sk.rest_tails();
        let joints = (0..sk.bone_count())
            .map(|b| {
                let h = heads[b];
                let parent = sk.bones()[b].parent;
                let axis = match parent {
                    Some(p) => heads[b] - heads[p],
                    None => tails[b] - heads[b],
                };
                let len = axis.norm();
                let axis = axis.try_normalize(1e-12).unwrap_or_else(Vec3::y);
                let slab = (SLAB * len).max(0.004);
                let mut ring: Vec<u32> = (0..rest.len().min(rig.skin.vertex_count()))
                    .filter(|&v| {
                        let (js, ws) = rig.skin.influences(v);
                        let w: Real = js
                            .iter()
                            .zip(ws)
                            .filter(|(j, _)| **j as usize == b || Some(**j as usize) == parent)
                            .map(|(_, w)| w)
                            .sum();
                        w >= RING_WEIGHT && (rest[v] - h).dot(&axis).abs() <= slab
                    })
                    .map(|v| v as u32)
                    .collect();
                let ground = parent.is_none() && ring.len() < MIN_RING;
                if ring.len() < MIN_RING {
                    let mut by_dist: Vec<(Real, u32)> = rest
                        .iter()
                        .enumerate()
                        .map(|(i, p)| ((p - h).norm_squared(), i as u32))
                        .collect();
                    by_dist.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                    ring = by_dist.iter().take(NEAREST).map(|e| e.1).collect();
                }
                let (c, s) = centroid_spread(rest, &ring);
                let ground = ground.then(|| (h.x, h.z, h.y - floor(rest)));
                JointRing {
                    vertices: ring,
                    offset: (h - c).component_div(&s),
                    ground,
                }
            })
            .collect();
        JointRegressor { joints }
    }

    /// Joint positions of a body with vertex `positions` (rest pose, this topology).
    ///
    /// # Performance
    /// O(total ring size), plus one pass over the vertices for a ground root: a few
    /// microseconds per joint.
    pub fn apply(&self, positions: &[Vec3]) -> Vec<Vec3> {
        self.joints
            .iter()
            .map(|j| match j.ground {
                Some((x, z, dy)) => Vec3::new(x, floor(positions) + dy, z),
                None => {
                    let (c, s) = centroid_spread(positions, &j.vertices);
                    c + j.offset.component_mul(&s)
                }
            })
            .collect()
    }

    /// Number of joints.
    pub fn joint_count(&self) -> usize {
        self.joints.len()
    }

    /// The plain baseline: each joint is the centroid of its `k` nearest reference vertices plus
    /// a fixed offset (for comparison in tests and benchmarks).
    pub fn nearest_vertices(rig: &Rig, rest: &[Vec3], k: usize) -> JointRegressor {
        let joints = rig
            .skeleton
            .rest_heads()
            .iter()
            .map(|h| {
                let mut by: Vec<(Real, u32)> = rest
                    .iter()
                    .enumerate()
                    .map(|(i, p)| ((p - h).norm_squared(), i as u32))
                    .collect();
                by.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                let ring: Vec<u32> = by.iter().take(k).map(|e| e.1).collect();
                let (c, s) = centroid_spread(rest, &ring);
                // A fixed offset: undo the spread scaling `apply` does, for this ring's spread.
                JointRing {
                    vertices: ring,
                    offset: (h - c).component_div(&s),
                    ground: None,
                }
            })
            .collect();
        JointRegressor { joints }
    }

    /// The ring (vertex indices) of joint `b`.
    pub fn ring(&self, b: usize) -> &[u32] {
        &self.joints[b].vertices
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rig::SkinWeights;
    use crate::rig::skeleton::fixtures::chain3;

    #[test]
    fn recovers_the_reference_and_follows_a_scaled_copy() {
        let sk = chain3();
        // A tube of rings along the chain, weighted to the nearest bone.
        let mut pos = Vec::new();
        let mut rows = Vec::new();
        for k in 0..=40 {
            let y = k as f64 * 0.06;
            for a in 0..12 {
                let t = a as f64 / 12.0 * std::f64::consts::TAU;
                pos.push(Vec3::new(0.1 * t.cos() + 0.02, y, 0.1 * t.sin()));
                rows.push(vec![((y.floor() as u16).min(2), 1.0)]);
            }
        }
        let (skin, _) = SkinWeights::from_influences(rows);
        let rig = Rig::new(sk, skin).unwrap();
        let r = JointRegressor::learn(&rig, &pos);
        for (a, b) in r.apply(&pos).iter().zip(rig.skeleton.rest_heads()) {
            assert!((a - b).norm() < 1e-9);
        }
        // Thicker around the axis: joints stay on the axis (offset scales with the spread).
        // Growing about the bone axis moves the centroid outwards, and the scaled offset back.
        let fat: Vec<Vec3> = pos
            .iter()
            .map(|p| Vec3::new(p.x * 1.5, p.y, p.z * 1.5))
            .collect();
        for (a, b) in r.apply(&fat).iter().zip(rig.skeleton.rest_heads()) {
            assert!((a - b).norm() < 1e-9, "{a} vs {b}");
        }
    }
}
