//! Quadric-error edge collapse (Garland and Heckbert 1997) that keeps a closed surface closed:
//! a collapse is refused when it would break the link condition (making the surface
//! non-manifold), flip or crush a triangle.

use crate::geom::{Real, Vec3};
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// A symmetric 4x4 quadric, upper triangle row by row.
type Quadric = [Real; 10];

fn plane_quadric(n: &Vec3, d: Real, w: Real) -> Quadric {
    let (a, b, c) = (n.x, n.y, n.z);
    [
        a * a * w,
        a * b * w,
        a * c * w,
        a * d * w,
        b * b * w,
        b * c * w,
        b * d * w,
        c * c * w,
        c * d * w,
        d * d * w,
    ]
}

fn add(q: &mut Quadric, r: &Quadric) {
    for i in 0..10 {
        q[i] += r[i];
    }
}

fn error(q: &Quadric, p: &Vec3) -> Real {
    let (x, y, z) = (p.x, p.y, p.z);
    q[0] * x * x
        + 2.0 * q[1] * x * y
        + 2.0 * q[2] * x * z
        + 2.0 * q[3] * x
        + q[4] * y * y
        + 2.0 * q[5] * y * z
        + 2.0 * q[6] * y
        + q[7] * z * z
        + 2.0 * q[8] * z
        + q[9]
}

/// The point minimizing `q`, when the system is well conditioned.
fn optimum(q: &Quadric) -> Option<Vec3> {
    let m = crate::geom::Mat3::new(q[0], q[1], q[2], q[1], q[4], q[5], q[2], q[5], q[7]);
    let scale = m.norm();
    if m.determinant().abs() <= 1e-9 * scale * scale * scale {
        return None;
    }
    m.try_inverse()
        .map(|inv| -(inv * Vec3::new(q[3], q[6], q[8])))
}

#[derive(PartialEq)]
struct Candidate {
    cost: Real,
    a: u32,
    b: u32,
    stamp: (u32, u32),
    target: Vec3,
}

impl Eq for Candidate {}

impl Ord for Candidate {
    // Cheapest first (BinaryHeap is a max-heap), ties by vertex ids: a total, deterministic order.
    fn cmp(&self, o: &Self) -> Ordering {
        o.cost
            .total_cmp(&self.cost)
            .then(o.a.cmp(&self.a))
            .then(o.b.cmp(&self.b))
    }
}

impl PartialOrd for Candidate {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

struct State {
    pos: Vec<Vec3>,
    quad: Vec<Quadric>,
    stamp: Vec<u32>,
    alive: Vec<bool>,
    faces: Vec<[u32; 3]>,
    face_alive: Vec<bool>,
    vf: Vec<Vec<u32>>,
}

impl State {
    fn neighbors(&self, v: u32) -> Vec<u32> {
        let mut n: Vec<u32> = self.vf[v as usize]
            .iter()
            .flat_map(|&f| self.faces[f as usize])
            .filter(|&u| u != v)
            .collect();
        n.sort_unstable();
        n.dedup();
        n
    }

    fn candidate(&self, a: u32, b: u32) -> Candidate {
        let mut q = self.quad[a as usize];
        add(&mut q, &self.quad[b as usize]);
        let (pa, pb) = (self.pos[a as usize], self.pos[b as usize]);
        let mut best = (error(&q, &pa), pa);
        for p in [pb, (pa + pb) * 0.5].into_iter().chain(optimum(&q)) {
            // An optimum far from the edge is a symptom of a flat quadric: keep to the edge.
            if (p - (pa + pb) * 0.5).norm() > (pa - pb).norm() {
                continue;
            }
            let e = error(&q, &p);
            if e < best.0 {
                best = (e, p);
            }
        }
        Candidate {
            cost: best.0.max(0.0),
            a,
            b,
            stamp: (self.stamp[a as usize], self.stamp[b as usize]),
            target: best.1,
        }
    }

    /// Whether collapsing `b` into `a` at `p` keeps the surface manifold and well shaped.
    fn allowed(&self, a: u32, b: u32, p: &Vec3, min_quality: Real, max_edge: Real) -> bool {
        let (na, nb) = (self.neighbors(a), self.neighbors(b));
        let common = na.iter().filter(|v| nb.binary_search(v).is_ok()).count();
        if common != 2 || na.len() + nb.len() <= 6 {
            return false;
        }
        for &v in &[a, b] {
            for &f in &self.vf[v as usize] {
                let t = self.faces[f as usize];
                if t.contains(&a) && t.contains(&b) {
                    continue;
                }
                let old = t.map(|k| self.pos[k as usize]);
                let new = t.map(|k| {
                    if k == a || k == b {
                        *p
                    } else {
                        self.pos[k as usize]
                    }
                });
                let n0 = (old[1] - old[0]).cross(&(old[2] - old[0]));
                let n1 = (new[1] - new[0]).cross(&(new[2] - new[0]));
                let l1 = n1.norm();
                if l1 <= 1e-18 || n0.dot(&n1) <= 0.2 * n0.norm() * l1 {
                    return false;
                }
                let sq = [
                    (new[1] - new[0]).norm_squared(),
                    (new[2] - new[1]).norm_squared(),
                    (new[0] - new[2]).norm_squared(),
                ];
                if sq.iter().any(|&e| e > max_edge * max_edge) {
                    return false;
                }
                let e2 = sq[0] + sq[1] + sq[2];
                // 2 sqrt(3) area / sum of squared edges: 1 for an equilateral triangle.
                if 2.0 * 3f64.sqrt() * l1 / e2 < min_quality {
                    return false;
                }
            }
        }
        true
    }

    fn collapse(&mut self, a: u32, b: u32, p: Vec3) {
        self.pos[a as usize] = p;
        let qb = self.quad[b as usize];
        add(&mut self.quad[a as usize], &qb);
        let fb = std::mem::take(&mut self.vf[b as usize]);
        for f in fb {
            let t = &mut self.faces[f as usize];
            if t.contains(&a) {
                self.face_alive[f as usize] = false;
                continue;
            }
            for k in t.iter_mut() {
                if *k == b {
                    *k = a;
                }
            }
            self.vf[a as usize].push(f);
        }
        let alive = &self.face_alive;
        self.vf[a as usize].retain(|&f| alive[f as usize]);
        for v in self.neighbors(a) {
            let alive = &self.face_alive;
            self.vf[v as usize].retain(|&f| alive[f as usize]);
        }
        self.alive[b as usize] = false;
        self.stamp[a as usize] += 1;
        self.stamp[b as usize] += 1;
    }
}

/// Least shape quality (`2 sqrt(3) area / sum of squared edges`, 1 for an equilateral
/// triangle) a collapse may leave: long slivers along a limb deform badly at the joints.
const MIN_QUALITY: Real = 0.3;

/// Collapses edges of the closed triangle mesh (`positions`, `triangles`) until at most
/// `target` vertices remain (or no allowed collapse is left), never making an edge longer
/// than `max_edge`. Vertices keep their relative order.
///
/// # Performance
/// O(E log E): one heap entry per edge and per edge touched by a collapse.
pub fn simplify(
    positions: &[Vec3],
    triangles: &[[u32; 3]],
    target: usize,
    max_edge: Real,
) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let n = positions.len();
    let mut st = State {
        pos: positions.to_vec(),
        quad: vec![[0.0; 10]; n],
        stamp: vec![0; n],
        alive: vec![true; n],
        faces: triangles.to_vec(),
        face_alive: vec![true; triangles.len()],
        vf: vec![Vec::new(); n],
    };
    for (f, t) in triangles.iter().enumerate() {
        let p = t.map(|k| positions[k as usize]);
        let c = (p[1] - p[0]).cross(&(p[2] - p[0]));
        let area = 0.5 * c.norm();
        if let Some(nrm) = c.try_normalize(1e-30) {
            let q = plane_quadric(&nrm, -nrm.dot(&p[0]), area);
            for &k in t {
                add(&mut st.quad[k as usize], &q);
            }
        }
        for &k in t {
            st.vf[k as usize].push(f as u32);
        }
    }
    let mut heap = BinaryHeap::new();
    for t in triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            if a < b {
                heap.push(st.candidate(a, b));
            }
        }
    }
    let mut count = n;
    while count > target {
        let Some(c) = heap.pop() else { break };
        let (a, b) = (c.a, c.b);
        if !st.alive[a as usize]
            || !st.alive[b as usize]
            || c.stamp != (st.stamp[a as usize], st.stamp[b as usize])
        {
            continue;
        }
        if !st.allowed(a, b, &c.target, MIN_QUALITY, max_edge) {
            continue;
        }
        st.collapse(a, b, c.target);
        count -= 1;
        for v in st.neighbors(a) {
            let (x, y) = (a.min(v), a.max(v));
            heap.push(st.candidate(x, y));
        }
    }
    let mut remap = vec![u32::MAX; n];
    let mut out_pos = Vec::with_capacity(count);
    for (v, r) in remap.iter_mut().enumerate() {
        if st.alive[v] {
            *r = out_pos.len() as u32;
            out_pos.push(st.pos[v]);
        }
    }
    let out_tris = st
        .faces
        .iter()
        .zip(&st.face_alive)
        .filter(|(_, a)| **a)
        .map(|(t, _)| t.map(|k| remap[k as usize]))
        .collect();
    (out_pos, out_tris)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Mesh;
    use crate::samples::body::{BodyParams, Layout};
    use crate::samples::mesher::{Grid, surface_nets, triangulate};
    use crate::samples::shape::BodyShape;

    #[test]
    fn simplified_body_stays_closed_and_keeps_its_volume() {
        let shape = BodyShape::new(&Layout::new(&BodyParams::reference()));
        let grid = Grid {
            cell: 0.02,
            rotation: crate::geom::Mat3::identity(),
            shift: Vec3::zeros(),
        };
        let (pos, quads) = surface_nets(&shape, &grid);
        let before = Mesh::from_triangles(pos.clone(), triangulate(&quads));
        let (p2, t2) = simplify(&pos, &triangulate(&quads), pos.len() / 3, 0.1);
        let after = Mesh::from_triangles(p2, t2);
        assert!(after.vertex_count() <= pos.len() / 3 + 1);
        assert!(after.edge_topology().is_closed());
        assert_eq!(after.connected_components().1, 1);
        let (v0, v1) = (before.signed_volume(), after.signed_volume());
        assert!((v1 / v0 - 1.0).abs() < 0.03, "volume {v0} -> {v1}");
    }
}
