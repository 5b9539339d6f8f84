//! The smooth surface a coarse mesh stands for, where a tape is cut.
//!
//! A plane cuts a triangle mesh along its edges, which are chords of the body: between two
//! vertices on the skin the edge runs inside it. On a dense mesh that costs little; on a
//! 1.2k-vertex body, whose calf is a ring of eight vertices, the section is 1.7 cm short of the
//! same body's dense section (measured on the 24 MakeHuman bodies in both topologies). A
//! tailor's tape goes around the skin, not the chords, so each triangle a tape crosses is
//! replaced by a PN triangle (Vlachos et al. 2001, "Curved PN Triangles"): the cubic patch
//! through its three vertices that leaves each of them along its normal, the same curve along
//! an edge from both sides, flat where the normals agree with the face. Its edge handles are
//! lengthened so that an edge between two normals of a circle follows the circle.

use crate::geom::{Real, Vec3};

/// Most subdivisions of a triangle's edge where its patch is evaluated: a chord of a patch a
/// sixth the triangle's size sags a thirty-sixth as much.
pub const MAX_SUBDIVISIONS: usize = 6;

/// How far (m) a subdivided chord may sag from the patch: [`subdivisions`] picks the fewest
/// that keep under it, so a dense mesh, whose edges already follow the skin, costs little more
/// than its flat section.
const SAG: Real = 2e-4;

/// The subdivisions a triangle `p` with vertex normals `n` needs: an edge of length `L` between
/// normals `theta` radians apart sags about `L theta / 8` from its arc, and `k` subdivisions
/// divide that by `k^2`. 1 means the flat triangle is close enough.
pub fn subdivisions(p: &[Vec3; 3], n: &[Vec3; 3]) -> usize {
    let sag = (0..3)
        .map(|k| {
            let (a, b) = (k, (k + 1) % 3);
            (p[b] - p[a]).norm() * (n[b] - n[a]).norm() / 8.0
        })
        .fold(0.0, Real::max);
    ((sag / SAG).sqrt().ceil() as usize).clamp(1, MAX_SUBDIVISIONS)
}

/// A cubic Bézier triangle: control points `b300 b030 b003 b210 b120 b021 b012 b102 b201 b111`.
#[derive(Debug, Clone, Copy)]
pub struct Patch([Vec3; 10]);

impl Patch {
    /// The PN patch of the triangle `p` with vertex normals `n` (unit, or zero where unknown:
    /// a zero normal leaves the patch flat along that vertex's edges).
    pub fn new(p: [Vec3; 3], n: [Vec3; 3]) -> Patch {
        // The control point after `a` towards `b`: along the edge projected into `a`'s tangent
        // plane, as far as makes the edge a circular arc when both normals say it is one
        // (PN's own third of the projected edge undershoots: a 45 degree arc's midpoint ends
        // 0.85% inside the circle instead of 7.6% for the chord; this length keeps it on it).
        let edge = |a: usize, b: usize| {
            let d = p[b] - p[a];
            let t = d - n[a] * d.dot(&n[a]);
            let (len, tl) = (d.norm(), t.norm());
            if tl < 1e-12 || len < 1e-12 {
                return p[a] + d / 3.0;
            }
            let cos_b = (tl / len).min(1.0);
            p[a] + t * (2.0 * len / (3.0 * (1.0 + cos_b)) / tl)
        };
        let (b210, b120) = (edge(0, 1), edge(1, 0));
        let (b021, b012) = (edge(1, 2), edge(2, 1));
        let (b102, b201) = (edge(2, 0), edge(0, 2));
        let e = (b210 + b120 + b021 + b012 + b102 + b201) / 6.0;
        let v = (p[0] + p[1] + p[2]) / 3.0;
        let b111 = e + (e - v) * 0.5;
        Patch([p[0], p[1], p[2], b210, b120, b021, b012, b102, b201, b111])
    }

    /// The point at barycentric coordinates `(u, v, w)` (weights of the three vertices).
    pub fn at(&self, u: Real, v: Real, w: Real) -> Vec3 {
        let b = &self.0;
        b[0] * (u * u * u)
            + b[1] * (v * v * v)
            + b[2] * (w * w * w)
            + b[3] * (3.0 * u * u * v)
            + b[4] * (3.0 * u * v * v)
            + b[5] * (3.0 * v * v * w)
            + b[6] * (3.0 * v * w * w)
            + b[7] * (3.0 * u * w * w)
            + b[8] * (3.0 * u * u * w)
            + b[9] * (6.0 * u * v * w)
    }

    /// Where the patch crosses a plane (`distance` of a point from it, signed): the crossing
    /// points of the edges of its `k`-fold subdivision (at most [`MAX_SUBDIVISIONS`]),
    /// appended to `out`.
    pub fn crossings(&self, k: usize, distance: impl Fn(&Vec3) -> Real, out: &mut Vec<Vec3>) {
        const N: usize = (MAX_SUBDIVISIONS + 1) * (MAX_SUBDIVISIONS + 2) / 2;
        let k = k.clamp(1, MAX_SUBDIVISIONS);
        let idx = |i: usize, j: usize| i * (k + 1) - i * (i.saturating_sub(1)) / 2 + j;
        let mut grid = [(Vec3::zeros(), 0.0); N];
        for i in 0..=k {
            for j in 0..=k - i {
                let (u, v) = (i as Real / k as Real, j as Real / k as Real);
                let q = self.at(u, v, 1.0 - u - v);
                grid[idx(i, j)] = (q, distance(&q));
            }
        }
        let mut edge = |a: usize, b: usize| {
            let ((pa, da), (pb, db)) = (grid[a], grid[b]);
            if (da < 0.0) != (db < 0.0) {
                out.push(pa + (pb - pa) * (da / (da - db)));
            }
        };
        // Every edge of the subdivision once: along u, along v, and the diagonals.
        for i in 0..=k {
            for j in 0..=k - i {
                if i + j < k {
                    edge(idx(i, j), idx(i + 1, j));
                    edge(idx(i, j), idx(i, j + 1));
                    edge(idx(i + 1, j), idx(i, j + 1));
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flat_normals_give_the_flat_triangle_and_vertices_are_kept() {
        let p = [Vec3::zeros(), Vec3::x(), Vec3::y()];
        let n = [Vec3::z(); 3];
        let t = Patch::new(p, n);
        for (k, q) in p.iter().enumerate() {
            let mut b = [0.0; 3];
            b[k] = 1.0;
            assert!((t.at(b[0], b[1], b[2]) - q).norm() < 1e-12);
        }
        let mid = t.at(1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0);
        assert!((mid - Vec3::new(1.0 / 3.0, 1.0 / 3.0, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn an_edge_between_normals_of_a_circle_follows_the_circle() {
        // Two points 45 degrees apart on the unit circle with its normals: the patch's edge
        // midpoint lies on the circle within 0.01%, the chord's 7.6% inside.
        let a = std::f64::consts::FRAC_PI_4;
        let (p, q) = (Vec3::new(1.0, 0.0, 0.0), Vec3::new(a.cos(), a.sin(), 0.0));
        let far = Vec3::new(0.5, 0.2, 1.0);
        let t = Patch::new([p, q, far], [p, q, Vec3::zeros()]);
        let mid = t.at(0.5, 0.5, 0.0);
        assert!((mid.xy().norm() - 1.0).abs() < 1e-4, "{}", mid.xy().norm());
        assert!(((p + q) * 0.5).norm() < 0.93);
    }

    #[test]
    fn flat_or_fine_triangles_are_not_subdivided_coarse_curved_ones_are() {
        let p = [
            Vec3::zeros(),
            Vec3::new(0.04, 0.0, 0.0),
            Vec3::new(0.0, 0.04, 0.0),
        ];
        assert_eq!(subdivisions(&p, &[Vec3::z(); 3]), 1);
        // A 4 cm triangle whose normals are 40 degrees apart, as on a coarse limb.
        let bent = [
            Vec3::z(),
            Vec3::new(0.64, 0.0, 0.77),
            Vec3::new(0.0, 0.64, 0.77),
        ];
        assert!(subdivisions(&p, &bent) >= 4);
        // A 5 mm triangle whose normals are 2 degrees apart.
        let small = p.map(|q| q * 0.125);
        let (s, c) = 2f64.to_radians().sin_cos();
        let gentle = [Vec3::z(), Vec3::new(s, 0.0, c), Vec3::new(0.0, s, c)];
        assert_eq!(subdivisions(&small, &gentle), 1);
    }

    #[test]
    fn crossings_lie_on_the_plane_and_every_edge_is_seen_once() {
        let p = [
            Vec3::zeros(),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        ];
        let t = Patch::new(p, [Vec3::z(); 3]);
        let mut out = Vec::new();
        // x = 0.3 crosses the subdivision between its columns: one crossing per row the line
        // meets, on the two outer edges too.
        t.crossings(MAX_SUBDIVISIONS, |q| q.x - 0.3, &mut out);
        assert!(!out.is_empty());
        for q in &out {
            assert!((q.x - 0.3).abs() < 1e-12);
        }
        let mut ys: Vec<f64> = out.iter().map(|q| q.y).collect();
        ys.sort_by(f64::total_cmp);
        ys.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
        assert_eq!(ys.len(), out.len(), "a crossing was found twice: {ys:?}");
        assert!(ys[0].abs() < 1e-12 && (ys[ys.len() - 1] - 0.7).abs() < 1e-12);
    }
}
