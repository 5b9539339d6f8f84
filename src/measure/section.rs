//! Plane sections of a triangle mesh and the tape-measure girth (convex hull perimeter).

use super::smooth::{Patch, subdivisions};
use crate::geom::{Real, Vec3};
use crate::landmarks::Plane;

/// The surface a tape is cut from: positions, the triangles that may be cut, and what their
/// vertex normals (for the smooth surface between them, [`super::smooth`]) are taken over.
#[derive(Debug, Clone, Copy)]
pub struct Surface<'a> {
    /// Vertex positions.
    pub positions: &'a [Vec3],
    /// Unit vertex normals when already known (as many as the positions).
    pub normals: Option<&'a [Vec3]>,
    /// Triangles that may be cut (indices into the positions).
    pub triangles: &'a [[u32; 3]],
    /// Triangles the vertex normals are taken over: `triangles` and every other one around
    /// their vertices.
    pub around: &'a [[u32; 3]],
    /// Subdivisions of each triangle's patch where a tape is cut
    /// ([`super::smooth::subdivisions`]), fixed for a topology so that a girth changes
    /// smoothly with the body; `None` picks them from the triangles' current shape.
    pub subdivisions: Option<&'a [u8]>,
    /// The triangles of [`Surface::around`] at each vertex (CSR: vertex `v`'s are
    /// `triangles[offsets[v]..offsets[v + 1]]`, ascending), so that the normals of a few
    /// vertices can be had without the whole surface's.
    pub incident: Option<Incidence<'a>>,
}

/// Which triangles touch each vertex, in compressed rows.
#[derive(Debug, Clone, Copy)]
pub struct Incidence<'a> {
    /// Row starts, one per vertex and one past the end.
    pub offsets: &'a [u32],
    /// Triangle indices, each vertex's ascending (a triangle twice if it holds the vertex twice).
    pub triangles: &'a [u32],
}

impl Surface<'_> {
    /// The vertex normals: as given, or computed over [`Surface::around`].
    pub fn vertex_normals(&self) -> std::borrow::Cow<'_, [Vec3]> {
        match self.normals {
            Some(n) => std::borrow::Cow::Borrowed(n),
            None => {
                std::borrow::Cow::Owned(crate::mesh::vertex_normals(self.positions, self.around))
            }
        }
    }

    /// The vertex normals at least at the vertices of `triangles` (indices into
    /// [`Surface::triangles`]), the others possibly zero: the same values as
    /// [`Surface::vertex_normals`], summed over the same triangles in the same order.
    ///
    /// # Performance
    /// With [`Surface::incident`], only those vertices' triangles are visited: a tape crosses
    /// a hundred triangles of a band of thousands.
    pub fn normals_at(&self, triangles: &[u32]) -> std::borrow::Cow<'_, [Vec3]> {
        let Some(inc) = self.incident.filter(|_| self.normals.is_none()) else {
            return self.vertex_normals();
        };
        let p = self.positions;
        let mut n = vec![Vec3::zeros(); p.len()];
        let mut done = vec![false; p.len()];
        for &ti in triangles {
            for v in self.triangles[ti as usize] {
                let v = v as usize;
                if std::mem::replace(&mut done[v], true) {
                    continue;
                }
                let (lo, hi) = (inc.offsets[v] as usize, inc.offsets[v + 1] as usize);
                let mut acc = Vec3::zeros();
                for &t in &inc.triangles[lo..hi] {
                    let [a, b, c] = self.around[t as usize].map(|i| i as usize);
                    acc += (p[b] - p[a]).cross(&(p[c] - p[a]));
                }
                n[v] = acc.try_normalize(0.0).unwrap_or_else(Vec3::zeros);
            }
        }
        std::borrow::Cow::Owned(n)
    }
}

/// The cross-section of `surface` with `plane`, as its connected pieces: each piece is the
/// set of points where the mesh's edges cross the plane, joined through the triangles they
/// share (a torso, an arm and the other arm are three pieces).
pub fn section_pieces(surface: &Surface, plane: &Plane) -> Vec<Vec<Vec3>> {
    section(surface, plane)
        .into_iter()
        .map(|p| p.points)
        .collect()
}

/// One connected piece of a section: its flat crossing points and the triangles (indices
/// into the surface's) it crosses.
#[derive(Debug, Clone, Default)]
pub struct Piece {
    /// Where the mesh's edges cross the plane.
    pub points: Vec<Vec3>,
    /// The crossed triangles.
    pub triangles: Vec<u32>,
}

impl AsRef<[Vec3]> for Piece {
    fn as_ref(&self) -> &[Vec3] {
        &self.points
    }
}

/// [`section_pieces`] with each piece's triangles, in the same order.
pub fn section(surface: &Surface, plane: &Plane) -> Vec<Piece> {
    // Each crossing triangle joins its two crossed edges; an edge crossed by two triangles
    // joins their pieces. Edges are matched by sorting their keys (no hashing: this runs
    // thousands of times per second in the mappings).
    let Surface {
        positions,
        triangles,
        ..
    } = *surface;
    // Each vertex's side of the plane, once (a vertex is in about six triangles).
    let dist: Vec<Real> = positions.iter().map(|q| plane.distance(q)).collect();
    let mut ends: Vec<((u32, u32), Vec3)> = Vec::new();
    let mut segments: Vec<([(u32, u32); 2], u32)> = Vec::new();
    for (ti, t) in triangles.iter().enumerate() {
        let d = t.map(|i| dist[i as usize]);
        if (d[0] < 0.0) == (d[1] < 0.0) && (d[1] < 0.0) == (d[2] < 0.0) {
            continue;
        }
        let mut seg = [(0u32, 0u32); 2];
        let mut k_end = 0;
        for k in 0..3 {
            let (a, b) = (k, (k + 1) % 3);
            // Half-open test so a vertex exactly on the plane counts on one side only.
            if (d[a] < 0.0) != (d[b] < 0.0) && k_end < 2 {
                let key = (t[a].min(t[b]), t[a].max(t[b]));
                let (pa, pb) = (positions[t[a] as usize], positions[t[b] as usize]);
                ends.push((key, pa + (pb - pa) * (d[a] / (d[a] - d[b]))));
                seg[k_end] = key;
                k_end += 1;
            }
        }
        if k_end == 2 {
            segments.push((seg, ti as u32));
        }
    }
    // Each edge once, its first crossing kept, in the order of the edges: a stable sort by
    // edge, done as an unstable sort of (edge, order pushed), the same order and faster.
    let mut order: Vec<(u64, u32)> = ends
        .iter()
        .enumerate()
        .map(|(i, ((a, b), _))| ((u64::from(*a) << 32) | u64::from(*b), i as u32))
        .collect();
    order.sort_unstable();
    order.dedup_by_key(|o| o.0);
    let ends: Vec<((u32, u32), Vec3)> = order.iter().map(|&(_, i)| ends[i as usize]).collect();
    let id = |key: &(u32, u32)| ends.binary_search_by(|e| e.0.cmp(key)).unwrap_or(0);
    // Union-find over the crossed edges.
    let mut parent: Vec<usize> = (0..ends.len()).collect();
    fn find(p: &mut [usize], mut x: usize) -> usize {
        while p[x] != x {
            p[x] = p[p[x]];
            x = p[x];
        }
        x
    }
    for (s, _) in &segments {
        let (ra, rb) = (find(&mut parent, id(&s[0])), find(&mut parent, id(&s[1])));
        if ra != rb {
            parent[ra] = rb;
        }
    }
    // Pieces by root, in the order their roots first appear.
    let mut slot = vec![usize::MAX; ends.len()];
    let mut out: Vec<Piece> = Vec::new();
    for (i, end) in ends.iter().enumerate() {
        let r = find(&mut parent, i);
        if slot[r] == usize::MAX {
            slot[r] = out.len();
            out.push(Piece::default());
        }
        out[slot[r]].points.push(end.1);
    }
    for (s, t) in &segments {
        let r = find(&mut parent, id(&s[0]));
        out[slot[r]].triangles.push(*t);
    }
    // Deterministic order: by size, then by first coordinate.
    out.sort_by(|a, b| {
        b.points
            .len()
            .cmp(&a.points.len())
            .then(a.points[0].x.total_cmp(&b.points[0].x))
    });
    out
}

/// Where the smooth surface through the mesh ([`super::smooth::Patch`]) crosses `plane` over
/// `triangles` (a piece's, from [`section`]): several points per triangle, as many as its
/// subdivision gives. `normals` are the surface's vertex normals.
pub fn smooth_crossings(
    surface: &Surface,
    normals: &[Vec3],
    triangles: &[u32],
    plane: &Plane,
) -> Vec<Vec3> {
    let mut out = Vec::new();
    for &ti in triangles {
        let t = surface.triangles[ti as usize];
        let p = t.map(|i| surface.positions[i as usize]);
        let n = t.map(|i| normals.get(i as usize).copied().unwrap_or_else(Vec3::zeros));
        let k = match surface.subdivisions {
            Some(k) => k.get(ti as usize).map_or(1, |&k| k as usize),
            None => subdivisions(&p, &n),
        };
        let before = out.len();
        if k > 1 {
            Patch::new(p, n).crossings(k, |q| plane.distance(q), &mut out);
        }
        if out.len() == before {
            // Flat enough, or the patch bulges off the plane where the flat triangle crosses
            // it: the flat crossing points.
            let d = p.map(|q| plane.distance(&q));
            for k in 0..3 {
                let (a, b) = (k, (k + 1) % 3);
                if (d[a] < 0.0) != (d[b] < 0.0) {
                    out.push(p[a] + (p[b] - p[a]) * (d[a] / (d[a] - d[b])));
                }
            }
        }
    }
    out
}

/// Perimeter of the 2D convex hull of `points`.
pub fn hull_perimeter(points: &[[Real; 2]]) -> Real {
    closed_length(&convex_hull(points))
}

fn cross(o: &[Real; 2], a: &[Real; 2], b: &[Real; 2]) -> Real {
    (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
}

/// The 2D convex hull of `points`, counter-clockwise and closed (the first point repeated
/// last), by the monotone chain.
pub(super) fn convex_hull(points: &[[Real; 2]]) -> Vec<[Real; 2]> {
    let mut p: Vec<[Real; 2]> = points.to_vec();
    // Points that compare equal by `total_cmp` are the same bits: an unstable sort gives the
    // same order as a stable one.
    p.sort_unstable_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    p.dedup();
    if p.len() < 2 {
        return p;
    }
    let mut hull: Vec<[Real; 2]> = Vec::with_capacity(p.len() * 2);
    for q in &p {
        while hull.len() >= 2 && cross(&hull[hull.len() - 2], &hull[hull.len() - 1], q) <= 0.0 {
            hull.pop();
        }
        hull.push(*q);
    }
    // The upper chain may only pop its own points.
    let lower = hull.len() + 1;
    for q in p.iter().rev().skip(1) {
        while hull.len() >= lower && cross(&hull[hull.len() - 2], &hull[hull.len() - 1], q) <= 0.0 {
            hull.pop();
        }
        hull.push(*q);
    }
    hull
}

/// True when `c` lies inside the closed counter-clockwise hull `hull` (from [`convex_hull`]).
pub(super) fn inside_hull(hull: &[[Real; 2]], c: [Real; 2]) -> bool {
    hull.len() >= 4 && hull.windows(2).all(|w| cross(&w[0], &w[1], &c) >= 0.0)
}

/// Perimeter of a closed polygon (a hull from [`convex_hull`]).
pub(super) fn closed_length(hull: &[[Real; 2]]) -> Real {
    hull.windows(2)
        .map(|w| ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2)).sqrt())
        .sum()
}

/// Two unit vectors spanning `plane`.
pub(super) fn plane_axes(plane: &Plane) -> (Vec3, Vec3) {
    let n = plane.normal;
    let u = if n.x.abs() < 0.9 {
        Vec3::x()
    } else {
        Vec3::y()
    };
    let u = (u - n * n.dot(&u)).normalize();
    (u, n.cross(&u))
}

/// The tape-measure girth of a section piece: the perimeter of its convex hull in `plane`.
pub fn girth(piece: &[Vec3], plane: &Plane) -> Real {
    hull_perimeter(&in_plane(piece, plane))
}

/// `points` in 2D coordinates of `plane` (along [`plane_axes`], from its point).
pub(super) fn in_plane(points: &[Vec3], plane: &Plane) -> Vec<[Real; 2]> {
    let (u, v) = plane_axes(plane);
    points
        .iter()
        .map(|p| {
            let d = p - plane.point;
            [d.dot(&u), d.dot(&v)]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn square_and_circle_perimeters() {
        let sq = [
            [0.0, 0.0],
            [1.0, 0.0],
            [1.0, 1.0],
            [0.0, 1.0],
            [0.5, 0.5],
            [0.2, 0.7],
        ];
        assert_relative_eq!(hull_perimeter(&sq), 4.0, epsilon = 1e-12);
        let c: Vec<[f64; 2]> = (0..1000)
            .map(|i| {
                let a = i as f64 / 1000.0 * std::f64::consts::TAU;
                [a.cos(), a.sin()]
            })
            .collect();
        assert_relative_eq!(hull_perimeter(&c), std::f64::consts::TAU, epsilon = 1e-4);
    }
}
