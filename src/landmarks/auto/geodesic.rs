//! Distances along the surface: Dijkstra over the edge graph, shortest paths, and the
//! farthest-point picks that find a body's extremities.

use super::surface::Surface;
use crate::geom::Real;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// Distances from a source over the edge graph, with the shortest-path tree.
#[derive(Debug, Clone)]
pub struct Field {
    /// Distance of every vertex from the source (infinite off the body).
    pub dist: Vec<Real>,
    /// Previous vertex on a shortest path from the source (`u32::MAX` at the source and off
    /// the body).
    pub parent: Vec<u32>,
    /// The source vertex.
    pub source: u32,
}

#[derive(PartialEq)]
struct Item(Real, u32);
impl Eq for Item {}
impl PartialOrd for Item {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Item {
    // Smallest distance first out of the max-heap.
    fn cmp(&self, o: &Self) -> Ordering {
        o.0.total_cmp(&self.0).then(o.1.cmp(&self.1))
    }
}

impl Field {
    /// Dijkstra from `source`.
    ///
    /// # Performance
    /// O(E log V): about 2 ms on a 13k-vertex body.
    pub fn from(s: &Surface, source: u32) -> Field {
        let n = s.positions.len();
        let mut dist = vec![Real::INFINITY; n];
        let mut parent = vec![u32::MAX; n];
        let mut heap = BinaryHeap::with_capacity(n / 4);
        dist[source as usize] = 0.0;
        heap.push(Item(0.0, source));
        while let Some(Item(d, v)) = heap.pop() {
            let vi = v as usize;
            if d > dist[vi] {
                continue;
            }
            let (a, b) = (s.offsets[vi] as usize, s.offsets[vi + 1] as usize);
            for k in a..b {
                let u = s.neighbors[k] as usize;
                let nd = d + s.lengths[k];
                if nd < dist[u] {
                    dist[u] = nd;
                    parent[u] = v;
                    heap.push(Item(nd, u as u32));
                }
            }
        }
        Field {
            dist,
            parent,
            source,
        }
    }

    /// The shortest path from the source to `v` (source first), empty when unreachable.
    pub fn path_to(&self, v: u32) -> Vec<u32> {
        if !self.dist[v as usize].is_finite() {
            return Vec::new();
        }
        let mut path = vec![v];
        let mut c = v;
        while self.parent[c as usize] != u32::MAX {
            c = self.parent[c as usize];
            path.push(c);
        }
        path.reverse();
        path
    }

    /// The reachable vertex farthest from the source.
    pub fn farthest(&self) -> u32 {
        farthest_of(&self.dist)
    }
}

/// The index of the largest finite value.
pub fn farthest_of(d: &[Real]) -> u32 {
    let mut best = (Real::NEG_INFINITY, 0u32);
    for (i, &x) in d.iter().enumerate() {
        if x.is_finite() && x > best.0 {
            best = (x, i as u32);
        }
    }
    best.1
}

/// Farthest-point picks: starting from the distances of `seed`, each pick is the vertex
/// farthest from the seed and all earlier picks. Returns the picks' fields and, for each pick,
/// its distance to the nearest earlier pick or the seed (how much of an extremity it is).
pub fn farthest_points(s: &Surface, seed: &Field, count: usize) -> Vec<(Field, Real)> {
    let mut nearest = seed.dist.clone();
    let mut out: Vec<(Field, Real)> = Vec::with_capacity(count);
    for _ in 0..count {
        let v = farthest_of(&nearest);
        let gap = nearest[v as usize];
        let f = Field::from(s, v);
        for (m, d) in nearest.iter_mut().zip(&f.dist) {
            *m = m.min(*d);
        }
        out.push((f, gap));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::super::fixtures::Build;
    use super::*;
    use crate::geom::Vec3;

    /// A flat `n` x `n` grid of unit squares (two triangles each) in the XY plane, and a
    /// separate triangle far off (a loose prop: not part of the body).
    fn grid(n: u32) -> Surface {
        let mut b = Build::default();
        b.grid(n);
        b.loose(Vec3::new(50.0, 0.0, 0.0));
        Surface::new(&b.mesh()).unwrap()
    }

    #[test]
    fn distances_follow_the_edges_and_paths_lead_back_to_the_source() {
        let s = grid(10);
        let f = Field::from(&s, 0);
        // Along a row the edges are straight; across the grid the diagonals are edges too.
        assert!((f.dist[10] - 10.0).abs() < 1e-12);
        assert!((f.dist[(10 * 11 + 10) as usize] - 10.0 * 2f64.sqrt()).abs() < 1e-9);
        let path = f.path_to(10);
        assert_eq!((path[0], *path.last().unwrap(), path.len()), (0, 10, 11));
        // The loose triangle is off the body: unreachable, no path.
        let off = 11 * 11;
        assert!(f.dist[off].is_infinite());
        assert!(f.path_to(off as u32).is_empty());
    }

    #[test]
    fn farthest_points_pick_the_corners_in_turn() {
        let s = grid(10);
        let seed = Field::from(&s, 0);
        // From the corner (0, 0): first the opposite corner, then the two others.
        let picks = farthest_points(&s, &seed, 3);
        let corner = |v: u32| (v % 11, v / 11);
        assert_eq!(corner(picks[0].0.source), (10, 10));
        let mut rest = [corner(picks[1].0.source), corner(picks[2].0.source)];
        rest.sort();
        assert_eq!(rest, [(0, 10), (10, 0)]);
        // Each pick's gap is its distance to the nearest earlier pick or the seed.
        assert!((picks[0].1 - 10.0 * 2f64.sqrt()).abs() < 1e-9);
        assert!((picks[1].1 - 10.0).abs() < 1e-9);
        assert_eq!(farthest_of(&[1.0, Real::INFINITY, 3.0, 2.0]), 2);
    }
}
