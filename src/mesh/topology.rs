//! Edges, neighbours, boundaries and connected components.

use super::Mesh;
use std::collections::HashMap;

/// An undirected edge, smaller index first.
pub type Edge = (u32, u32);

/// Edge-face incidence of a triangle mesh.
#[derive(Debug, Clone)]
pub struct EdgeTopology {
    /// Every distinct undirected edge, in first-seen order.
    pub edges: Vec<Edge>,
    /// Number of triangles using each edge (parallel to `edges`).
    pub face_count: Vec<u32>,
}

impl EdgeTopology {
    /// Edges used by exactly one triangle (holes).
    pub fn boundary_edges(&self) -> usize {
        self.face_count.iter().filter(|&&c| c == 1).count()
    }

    /// Edges used by more than two triangles.
    pub fn non_manifold_edges(&self) -> usize {
        self.face_count.iter().filter(|&&c| c > 2).count()
    }

    /// True when every edge is shared by exactly two triangles.
    pub fn is_closed(&self) -> bool {
        self.face_count.iter().all(|&c| c == 2)
    }
}

impl Mesh {
    /// The undirected edges of the triangles and how many triangles use each.
    ///
    /// # Performance
    /// O(F) expected (one hash map insertion per triangle edge).
    pub fn edge_topology(&self) -> EdgeTopology {
        let mut index: HashMap<Edge, u32> = HashMap::with_capacity(self.triangles.len() * 2);
        let mut edges = Vec::with_capacity(self.triangles.len() * 3 / 2);
        let mut face_count = Vec::with_capacity(self.triangles.len() * 3 / 2);
        for t in &self.triangles {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                let e = (a.min(b), a.max(b));
                let i = *index.entry(e).or_insert_with(|| {
                    edges.push(e);
                    face_count.push(0);
                    (edges.len() - 1) as u32
                });
                face_count[i as usize] += 1;
            }
        }
        EdgeTopology { edges, face_count }
    }

    /// The distinct undirected edges of the triangles.
    pub fn edges(&self) -> Vec<Edge> {
        self.edge_topology().edges
    }

    /// For every vertex, its neighbours along triangle edges (sorted, without repeats).
    pub fn vertex_neighbors(&self) -> Vec<Vec<u32>> {
        let mut nb = vec![Vec::new(); self.positions.len()];
        for t in &self.triangles {
            for k in 0..3 {
                let (a, b) = (t[k] as usize, t[(k + 1) % 3] as usize);
                if a < nb.len() && b < nb.len() {
                    nb[a].push(b as u32);
                    nb[b].push(a as u32);
                }
            }
        }
        for n in &mut nb {
            n.sort_unstable();
            n.dedup();
        }
        nb
    }

    /// Label of the connected component of every vertex (through triangle edges; vertices in
    /// no triangle are components of their own), and the number of components.
    pub fn connected_components(&self) -> (Vec<u32>, usize) {
        let n = self.positions.len();
        let mut parent: Vec<u32> = (0..n as u32).collect();
        fn find(p: &mut [u32], mut x: u32) -> u32 {
            while p[x as usize] != x {
                p[x as usize] = p[p[x as usize] as usize];
                x = p[x as usize];
            }
            x
        }
        for t in &self.triangles {
            if t.iter().any(|&i| i as usize >= n) {
                continue;
            }
            let r0 = find(&mut parent, t[0]);
            for &v in &t[1..] {
                let r = find(&mut parent, v);
                if r != r0 {
                    parent[r as usize] = r0;
                }
            }
        }
        let mut label = vec![u32::MAX; n];
        let mut roots: HashMap<u32, u32> = HashMap::new();
        for (v, l) in label.iter_mut().enumerate() {
            let r = find(&mut parent, v as u32);
            let next = roots.len() as u32;
            *l = *roots.entry(r).or_insert(next);
        }
        (label, roots.len())
    }
}

#[cfg(test)]
mod tests {
    use crate::mesh::fixtures::{cube, tetra};

    #[test]
    fn closed_meshes() {
        let t = tetra().edge_topology();
        assert_eq!(t.edges.len(), 6);
        assert!(t.is_closed());
        let c = cube().edge_topology();
        assert_eq!(c.edges.len(), 18); // 12 cube edges + 6 quad diagonals
        assert!(c.is_closed());
    }

    #[test]
    fn open_mesh_has_boundary_and_components() {
        let mut t = tetra();
        t.triangles.pop();
        assert_eq!(t.edge_topology().boundary_edges(), 3);
        t.positions.push(crate::geom::Vec3::zeros());
        assert_eq!(t.connected_components().1, 2);
        assert_eq!(t.vertex_neighbors()[0], vec![1, 2, 3]);
    }
}
