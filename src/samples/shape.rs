//! The body as a signed distance field: a smooth union of round cones and ellipsoids hung on
//! the joints of a [`Layout`].

mod build;
mod prim;

pub use prim::{Prim, smin};

use super::body::BONE_COUNT;
use crate::geom::{Aabb, Real, Vec3};

/// A primitive, the bone it belongs to (for skin weights) and how softly it joins the rest.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Part {
    /// The primitive.
    pub prim: Prim,
    /// Owning bone (joint index).
    pub bone: usize,
    /// Smooth-union blend radius (m).
    pub blend: Real,
    /// `prim.bounds()` grown by `blend`: outside it the part cannot change the field.
    pub reach: Aabb,
}

/// The body's field: the smooth union of its parts, in a fixed order.
#[derive(Debug, Clone, PartialEq)]
pub struct BodyShape {
    /// The parts, in union order.
    pub parts: Vec<Part>,
    /// A box holding the whole body.
    pub bounds: Aabb,
}

impl BodyShape {
    /// The field at `p` (negative inside).
    pub fn distance(&self, p: &Vec3) -> Real {
        let mut d = Real::INFINITY;
        for part in &self.parts {
            if !contains(&part.reach, p) {
                continue;
            }
            d = union(d, part.prim.distance(p), part.blend);
        }
        if d.is_finite() { d } else { FAR }
    }

    /// The field at `p` using only the parts listed in `subset` (in union order); exact
    /// wherever the other parts are farther than their blend radius.
    #[inline]
    pub fn distance_subset(&self, subset: &[u16], p: &Vec3) -> Real {
        let mut d = Real::INFINITY;
        for &i in subset {
            let part = &self.parts[i as usize];
            d = union(d, part.prim.distance(p), part.blend);
        }
        if d.is_finite() { d } else { FAR }
    }

    /// The gradient of the field by central differences.
    pub fn gradient(&self, p: &Vec3, eps: Real) -> Vec3 {
        let mut g = Vec3::zeros();
        for i in 0..3 {
            let mut e = Vec3::zeros();
            e[i] = eps;
            g[i] = (self.distance(&(p + e)) - self.distance(&(p - e))) / (2.0 * eps);
        }
        g
    }

    /// Moves `p` onto the surface by Newton steps along the gradient, each at most `max_step`;
    /// with `plane_normal`, only within the plane through `p` with that normal.
    pub fn project(&self, p: &Vec3, max_step: Real, plane_normal: Option<&Vec3>) -> Vec3 {
        let mut q = *p;
        for _ in 0..4 {
            let d = self.distance(&q);
            let mut g = self.gradient(&q, 1e-4);
            if let Some(n) = plane_normal {
                g -= n * g.dot(n);
            }
            let g2 = g.norm_squared();
            if g2 < 1e-12 || d.abs() < 1e-7 {
                break;
            }
            let mut step = g * (d / g2);
            let len = step.norm();
            if len > max_step {
                step *= max_step / len;
            }
            q -= step;
        }
        q
    }

    /// The smallest part distance of every bone at `p` (`FAR` for bones without parts).
    pub fn bone_distances(&self, p: &Vec3, out: &mut [Real; BONE_COUNT]) {
        out.fill(FAR);
        for part in &self.parts {
            let d = part.prim.distance(p);
            if d < out[part.bone] {
                out[part.bone] = d;
            }
        }
    }
}

/// The field's value far from the body.
pub const FAR: Real = 1.0;

#[inline]
fn union(d: Real, e: Real, k: Real) -> Real {
    if d.is_infinite() { e } else { smin(d, e, k) }
}

#[inline]
fn contains(b: &Aabb, p: &Vec3) -> bool {
    p.x >= b.min.x
        && p.y >= b.min.y
        && p.z >= b.min.z
        && p.x <= b.max.x
        && p.y <= b.max.y
        && p.z <= b.max.z
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::samples::body::*;

    #[test]
    fn body_is_inside_at_joints_and_outside_between_legs() {
        let l = Layout::new(&BodyParams::reference());
        let s = BodyShape::new(&l);
        for b in [PELVIS, SPINE_02, HEAD, CALF_L, LOWERARM_R, HAND_L] {
            assert!(s.distance(&l.heads[b]) < 0.0, "{}", BONES[b].0);
        }
        let between_knees = (l.heads[CALF_L] + l.heads[CALF_R]) * 0.5;
        assert!(s.distance(&between_knees) > 0.0);
        let p = s.project(&(l.head_top + Vec3::new(0.0, 0.02, 0.0)), 0.05, None);
        assert!(s.distance(&p).abs() < 1e-5);
    }
}
