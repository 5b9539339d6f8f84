//! Closest-point and ray queries on a triangle mesh, through a bounding volume hierarchy.
//!
//! The mesh fit (thesis 3.2.2) projects every reference vertex onto the example's surface; the
//! thesis did that by brute force ("a few minutes" per 761-vertex model). [`Bvh`] answers the
//! same query exactly (face, edge or corner of the nearest triangle) in about 1.5 microseconds on
//! a 27k-triangle body, and builds in about 10 ms, so each example gets its own tree.
//!
//! The tree is a binary BVH over axis-aligned boxes, built with the binned surface-area
//! heuristic, in `f64` like the rest of populace. Triangles are copied into leaf order, so a
//! query touches only the tree, never the input arrays.

mod build;
mod closest;
mod ray;
#[cfg(test)]
mod tests;
pub mod triangle;

pub use closest::Facing;

use crate::error::{Error, Result};
use crate::geom::{Aabb, Real, Vec3};
use crate::mesh::Mesh;

/// The most triangles one tree takes (2^31 - 1: node indices are `u32`).
pub const MAX_TRIANGLES: usize = (u32::MAX / 2) as usize;

/// One node: a box, and either two children or a run of leaf triangles.
#[derive(Debug, Clone, Copy)]
struct Node {
    min: [Real; 3],
    max: [Real; 3],
    /// Interior node: index of the first child (the second is `start + 1`). Leaf: index of its
    /// first triangle in [`Bvh::tris`].
    start: u32,
    /// 0 for an interior node, else the number of triangles in the leaf.
    count: u32,
}

impl Node {
    /// Squared distance from `p` to the box (0 inside).
    #[inline(always)]
    fn dist_sq(&self, p: &[Real; 3]) -> Real {
        let mut d = 0.0;
        for ((lo, hi), x) in self.min.iter().zip(&self.max).zip(p) {
            let e = (lo - x).max(x - hi).max(0.0);
            d += e * e;
        }
        d
    }
}

/// A triangle as the leaves store it.
#[derive(Debug, Clone, Copy)]
struct Tri {
    corners: [Vec3; 3],
    /// Input index.
    id: u32,
    /// Degenerate in the sense of [`triangle::SLIVER`]: queried as its edges, never hit by rays.
    degenerate: bool,
}

/// A bounding volume hierarchy over the triangles of one mesh, for exact closest-point and
/// first-hit ray queries. Immutable once built, `Send + Sync`: share it across threads.
#[derive(Debug, Clone)]
pub struct Bvh {
    nodes: Vec<Node>,
    /// Triangles in leaf order.
    tris: Vec<Tri>,
    /// Unit normal of every triangle by input index; zero for a degenerate one.
    normals: Vec<Vec3>,
    depth: usize,
}

/// The closest point of a surface to a query point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// The closest point on the surface.
    pub point: Vec3,
    /// Index of its triangle in the input triangles.
    pub triangle: u32,
    /// Barycentric coordinates of `point` in that triangle (corner order as given), each in
    /// `[0, 1]`, summing to 1; a 0 marks the edge or corner regions.
    pub bary: [Real; 3],
    /// Squared distance from the query point to `point`.
    pub distance_sq: Real,
}

impl Hit {
    /// Distance from the query point to the surface.
    pub fn distance(&self) -> Real {
        self.distance_sq.sqrt()
    }
}

/// Where a ray first meets the surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RayHit {
    /// Ray parameter: the hit is at `origin + t * dir` (in units of `dir`'s length), `t >= 0`.
    pub t: Real,
    /// Index of the triangle hit, in the input triangles.
    pub triangle: u32,
    /// Barycentric coordinates of the hit in that triangle.
    pub bary: [Real; 3],
}

impl Bvh {
    /// Builds the tree over `triangles` (indices into `positions`).
    ///
    /// Degenerate triangles are allowed (they are queried as their edges); unused vertices
    /// cost nothing.
    ///
    /// # Errors
    /// [`Error::Invalid`] when there is no triangle, an index is out of range, or a corner has
    /// a non-finite coordinate (naming the triangle and what to do); [`Error::Limit`] past
    /// [`MAX_TRIANGLES`].
    ///
    /// # Performance
    /// O(F log F), single-threaded: about 10-13 ms for a 27k-triangle body (see BENCHMARKS.md,
    /// `populace bench closest`), so it can be built per example.
    pub fn new(positions: &[Vec3], triangles: &[[u32; 3]]) -> Result<Bvh> {
        if triangles.is_empty() {
            return Err(Error::invalid(
                "closest-point tree",
                "the mesh has no triangles",
                "give a mesh with at least one face",
            ));
        }
        // Node and triangle indices are u32; a tree has fewer than two nodes per triangle.
        if triangles.len() > MAX_TRIANGLES {
            return Err(Error::limit(
                "closest-point tree",
                format!("{} triangles", triangles.len()),
                MAX_TRIANGLES,
                "split the mesh into parts",
            ));
        }
        let mut corners = Vec::with_capacity(triangles.len());
        for (f, t) in triangles.iter().enumerate() {
            let mut c = [Vec3::zeros(); 3];
            for (k, &i) in t.iter().enumerate() {
                let v = positions.get(i as usize).ok_or_else(|| {
                    Error::invalid(
                        format!("closest-point tree, triangle {f}"),
                        format!(
                            "vertex index {i} is out of range ({} vertices)",
                            positions.len()
                        ),
                        "validate the mesh first (`populace inspect` lists bad faces)",
                    )
                })?;
                if !v.iter().all(|x| x.is_finite()) {
                    return Err(Error::invalid(
                        format!("closest-point tree, triangle {f}"),
                        format!("vertex {i} has a non-finite coordinate {v:?}"),
                        "fix or remove the vertex (`populace inspect` validates meshes)",
                    ));
                }
                c[k] = *v;
            }
            corners.push(c);
        }
        let normals = corners
            .iter()
            .map(|[a, b, c]| {
                if triangle::is_degenerate(a, b, c) {
                    Vec3::zeros()
                } else {
                    (b - a).cross(&(c - a)).normalize()
                }
            })
            .collect();
        let (nodes, order) = build::build(&corners);
        let tris = order
            .iter()
            .map(|&i| {
                let c = corners[i as usize];
                Tri {
                    corners: c,
                    id: i,
                    degenerate: triangle::is_degenerate(&c[0], &c[1], &c[2]),
                }
            })
            .collect();
        let depth = tree_depth(&nodes);
        Ok(Bvh {
            nodes,
            tris,
            normals,
            depth,
        })
    }

    /// Builds the tree over a mesh's triangles.
    ///
    /// # Errors
    /// As [`Bvh::new`].
    pub fn from_mesh(mesh: &Mesh) -> Result<Bvh> {
        Bvh::new(&mesh.positions, &mesh.triangles)
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.tris.len()
    }

    /// Number of tree nodes.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// Levels below the root of the deepest leaf.
    pub fn depth(&self) -> usize {
        self.depth
    }

    /// The box around all triangles.
    pub fn bounds(&self) -> Aabb {
        let r = &self.nodes[0];
        Aabb {
            min: Vec3::from(r.min),
            max: Vec3::from(r.max),
        }
    }

    /// Unit normal of triangle `t` (input index; counter-clockwise corners), zero when it is
    /// degenerate, `None` when `t` is out of range.
    pub fn face_normal(&self, t: u32) -> Option<Vec3> {
        self.normals.get(t as usize).copied()
    }
}

/// Levels below the root of the deepest leaf.
fn tree_depth(nodes: &[Node]) -> usize {
    let mut deepest = 0;
    let mut work = vec![(0usize, 0usize)];
    while let Some((n, d)) = work.pop() {
        deepest = deepest.max(d);
        if nodes[n].count == 0 {
            let c = nodes[n].start as usize;
            work.push((c, d + 1));
            work.push((c + 1, d + 1));
        }
    }
    deepest
}
