//! First-hit ray queries (picking a vertex under the mouse, landmark detection).

use super::triangle::ray_triangle;
use super::{Bvh, Node, RayHit};
use crate::geom::{Real, Vec3};

impl Bvh {
    /// The first point where the ray `origin + t * dir`, `t >= 0`, meets the surface (either
    /// side of a triangle); `None` when it misses, or when `dir` is zero or anything is not
    /// finite. Degenerate triangles are never hit.
    ///
    /// # Performance
    /// O(log F) for a ray that hits early; a ray grazing many boxes visits more nodes.
    pub fn ray(&self, origin: &Vec3, dir: &Vec3) -> Option<RayHit> {
        self.ray_within(origin, dir, Real::INFINITY)
    }

    /// [`Bvh::ray`] limited to `t <= t_max` (a segment when `t_max` is finite).
    pub fn ray_within(&self, origin: &Vec3, dir: &Vec3, t_max: Real) -> Option<RayHit> {
        let finite = origin.iter().chain(dir.iter()).all(|x| x.is_finite());
        if !finite || *dir == Vec3::zeros() || t_max.is_nan() || t_max < 0.0 {
            return None;
        }
        let o = [origin.x, origin.y, origin.z];
        let inv = [1.0 / dir.x, 1.0 / dir.y, 1.0 / dir.z];
        let mut best = t_max;
        let mut found = None;
        let mut stack: Vec<(u32, Real)> = Vec::with_capacity(self.depth + 1);
        let mut node = match slab(&self.nodes[0], &o, &inv, best) {
            Some(_) => 0usize,
            None => return None,
        };
        loop {
            let n = &self.nodes[node];
            if n.count > 0 {
                for tri in &self.tris[n.start as usize..(n.start + n.count) as usize] {
                    let [a, b, c] = &tri.corners;
                    if tri.degenerate {
                        continue;
                    }
                    if let Some((t, bary)) = ray_triangle(origin, dir, a, b, c)
                        && t >= 0.0
                        && t <= best
                    {
                        best = t;
                        found = Some(RayHit {
                            t,
                            triangle: tri.id,
                            bary,
                        });
                    }
                }
            } else {
                let c = n.start as usize;
                let h0 = slab(&self.nodes[c], &o, &inv, best);
                let h1 = slab(&self.nodes[c + 1], &o, &inv, best);
                let next = match (h0, h1) {
                    (Some(t0), Some(t1)) => {
                        let (near, far, tf) = if t0 <= t1 {
                            (c, c + 1, t1)
                        } else {
                            (c + 1, c, t0)
                        };
                        stack.push((far as u32, tf));
                        Some(near)
                    }
                    (Some(_), None) => Some(c),
                    (None, Some(_)) => Some(c + 1),
                    (None, None) => None,
                };
                if let Some(nx) = next {
                    node = nx;
                    continue;
                }
            }
            loop {
                match stack.pop() {
                    None => return found,
                    Some((nd, t)) if t <= best => {
                        node = nd as usize;
                        break;
                    }
                    Some(_) => {}
                }
            }
        }
    }
}

/// Entry parameter of the ray into the node's box if it enters at some `t` in `[0, t_max]`.
#[inline]
fn slab(n: &Node, o: &[Real; 3], inv: &[Real; 3], t_max: Real) -> Option<Real> {
    let mut lo: Real = 0.0;
    let mut hi = t_max;
    for k in 0..3 {
        if inv[k].is_infinite() {
            // The ray runs parallel to this slab: inside it constrains nothing, outside it
            // misses (the products below would be NaN on the slab's planes).
            if o[k] < n.min[k] || o[k] > n.max[k] {
                return None;
            }
            continue;
        }
        let t1 = (n.min[k] - o[k]) * inv[k];
        let t2 = (n.max[k] - o[k]) * inv[k];
        lo = lo.max(t1.min(t2));
        hi = hi.min(t1.max(t2));
    }
    // A relative slack keeps boxes of flat (zero-thickness) leaves from being lost to rounding.
    (lo <= hi * (1.0 + 1e-12) + 1e-300).then_some(lo)
}
