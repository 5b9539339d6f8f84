//! Closest-point queries: nearest-first depth-first search with pruning by box distance.

use super::triangle::{closest_on_edges, closest_on_proper_triangle};
use super::{Bvh, Hit};
use crate::error::{Error, Result};
use crate::geom::{Real, Vec3};
use rayon::prelude::*;

/// Which triangles a filtered query may return: those whose normal is within an angle of a
/// given direction (so a point on the inside of one thigh does not snap to the other thigh).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Facing {
    normal: Vec3,
    cos_max: Real,
}

impl Facing {
    /// Accepts triangles whose unit normal makes at most `max_angle` radians (clamped to
    /// `[0, pi]`) with `normal` (any length). `None` when `normal` is zero or not finite.
    pub fn new(normal: &Vec3, max_angle: Real) -> Option<Facing> {
        let n = normal.try_normalize(0.0)?;
        if !n.iter().all(|x| x.is_finite()) || max_angle.is_nan() {
            return None;
        }
        Some(Facing {
            normal: n,
            cos_max: max_angle.clamp(0.0, std::f64::consts::PI).cos(),
        })
    }

    /// Whether a triangle with unit normal `n` is accepted. A degenerate triangle (zero normal)
    /// has no side and is never accepted.
    #[inline]
    pub fn accepts(&self, n: &Vec3) -> bool {
        *n != Vec3::zeros() && n.dot(&self.normal) >= self.cos_max
    }
}

impl Bvh {
    /// The exact closest point of the surface to `p` (on a face, an edge or a corner).
    /// Among equally close triangles, any one may be returned.
    ///
    /// A `p` with a non-finite coordinate has no closest point: the hit is then on some
    /// triangle and its `distance_sq` is not finite.
    ///
    /// # Performance
    /// O(log F) for points near the surface; about 1.4 us on a 27k-triangle body. Allocates a
    /// small stack per call; [`Bvh::closest_many`] reuses one per thread.
    pub fn closest(&self, p: &Vec3) -> Hit {
        let mut stack = Vec::with_capacity(self.depth + 1);
        self.search(p, Real::INFINITY, |_| true, &mut stack)
            .unwrap_or_else(|| self.first_triangle_hit(p))
    }

    /// The closest point of the surface to `p` if it is at most `max_dist` away.
    ///
    /// # Performance
    /// Faster than [`Bvh::closest`] when `max_dist` is small: the search starts pruned.
    pub fn closest_within(&self, p: &Vec3, max_dist: Real) -> Option<Hit> {
        let mut stack = Vec::with_capacity(self.depth + 1);
        self.search(p, bound_sq(max_dist), |_| true, &mut stack)
    }

    /// [`Bvh::closest`] for every point, in parallel (rayon), in input order.
    ///
    /// # Performance
    /// Scales with the cores: 10k queries on a 20k-triangle sphere take 7-12 ms on 2 cores,
    /// 2.3x libigl's AABB tree in the same sitting (BENCHMARKS.md, `## Closest-point queries`).
    pub fn closest_many(&self, points: &[Vec3]) -> Vec<Hit> {
        points
            .par_iter()
            .with_min_len(64)
            .map_init(
                || Vec::with_capacity(self.depth + 1),
                |stack, p| {
                    self.search(p, Real::INFINITY, |_| true, stack)
                        .unwrap_or_else(|| self.first_triangle_hit(p))
                },
            )
            .collect()
    }

    /// The closest point to `p`, at most `max_dist` away, on a triangle that `accept` (given
    /// the triangle's input index) lets through; `None` when there is none.
    ///
    /// # Performance
    /// As [`Bvh::closest_within`] when most nearby triangles are accepted; the search widens
    /// (up to `max_dist`) past the rejected ones, so give a finite `max_dist`.
    pub fn closest_where(
        &self,
        p: &Vec3,
        max_dist: Real,
        accept: impl Fn(u32) -> bool,
    ) -> Option<Hit> {
        let mut stack = Vec::with_capacity(self.depth + 1);
        self.search(p, bound_sq(max_dist), accept, &mut stack)
    }

    /// The closest point to `p`, at most `max_dist` away, on a triangle whose normal agrees with
    /// `facing` (see [`Facing`]); `None` when there is none.
    ///
    /// # Performance
    /// As [`Bvh::closest_where`].
    pub fn closest_facing(&self, p: &Vec3, facing: &Facing, max_dist: Real) -> Option<Hit> {
        self.closest_where(p, max_dist, |t| facing.accepts(&self.normals[t as usize]))
    }

    /// [`Bvh::closest_facing`] for every point with its own normal (the mesh fit's projection of
    /// all reference vertices along their normals), in parallel (rayon), in input order.
    /// A point whose normal is zero or not finite gets `None`.
    ///
    /// # Errors
    /// [`Error::Invalid`] when `points` and `normals` differ in length.
    ///
    /// # Performance
    /// As [`Bvh::closest_many`] when most nearby triangles are accepted.
    pub fn closest_many_facing(
        &self,
        points: &[Vec3],
        normals: &[Vec3],
        max_angle: Real,
        max_dist: Real,
    ) -> Result<Vec<Option<Hit>>> {
        if points.len() != normals.len() {
            return Err(Error::invalid(
                "closest points facing normals",
                format!("{} points but {} normals", points.len(), normals.len()),
                "pass one normal per point",
            ));
        }
        let bound = bound_sq(max_dist);
        Ok(points
            .par_iter()
            .zip(normals)
            .with_min_len(64)
            .map_init(
                || Vec::with_capacity(self.depth + 1),
                |stack, (p, n)| {
                    let f = Facing::new(n, max_angle)?;
                    self.search(p, bound, |t| f.accepts(&self.normals[t as usize]), stack)
                },
            )
            .collect())
    }

    /// The search itself: the closest accepted point with squared distance `<= bound`.
    #[inline]
    fn search(
        &self,
        p: &Vec3,
        bound: Real,
        accept: impl Fn(u32) -> bool,
        stack: &mut Vec<(u32, Real)>,
    ) -> Option<Hit> {
        let q = [p.x, p.y, p.z];
        // Candidates must be strictly closer than `best`; one ulp up makes `bound` inclusive.
        let mut best = bound.next_up();
        let mut found: Option<Hit> = None;
        stack.clear();
        let root = self.nodes[0].dist_sq(&q);
        if root.is_nan() || root >= best {
            return None;
        }
        let mut node = 0usize;
        loop {
            let n = &self.nodes[node];
            if n.count > 0 {
                let (s, e) = (n.start as usize, (n.start + n.count) as usize);
                for tri in &self.tris[s..e] {
                    let [a, b, c] = &tri.corners;
                    let (point, bary) = if tri.degenerate {
                        closest_on_edges(p, a, b, c)
                    } else {
                        closest_on_proper_triangle(p, a, b, c)
                    };
                    let d = (p - point).norm_squared();
                    if d < best && accept(tri.id) {
                        best = d;
                        found = Some(Hit {
                            point,
                            triangle: tri.id,
                            bary,
                            distance_sq: d,
                        });
                    }
                }
            } else {
                let c = n.start as usize;
                let d0 = self.nodes[c].dist_sq(&q);
                let d1 = self.nodes[c + 1].dist_sq(&q);
                let (near, dn, far, df) = if d0 <= d1 {
                    (c, d0, c + 1, d1)
                } else {
                    (c + 1, d1, c, d0)
                };
                if dn < best {
                    if df < best {
                        stack.push((far as u32, df));
                    }
                    node = near;
                    continue;
                }
            }
            // Resume with the nearest deferred subtree that can still beat `best`.
            loop {
                match stack.pop() {
                    None => return found,
                    Some((nd, d)) if d < best => {
                        node = nd as usize;
                        break;
                    }
                    Some(_) => {}
                }
            }
        }
    }

    /// The answer for a query no triangle can beat (a non-finite point): the first leaf
    /// triangle's closest point, with its non-finite distance.
    fn first_triangle_hit(&self, p: &Vec3) -> Hit {
        let tri = &self.tris[0];
        let [a, b, c] = &tri.corners;
        let (point, bary) = super::triangle::closest_on_triangle(p, a, b, c);
        Hit {
            point,
            triangle: tri.id,
            bary,
            distance_sq: (p - point).norm_squared(),
        }
    }
}

/// `max_dist` as a squared bound (a negative or NaN distance admits nothing).
fn bound_sq(max_dist: Real) -> Real {
    if max_dist >= 0.0 {
        max_dist * max_dist
    } else {
        -1.0
    }
}
