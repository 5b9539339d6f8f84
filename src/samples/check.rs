//! The surface checks every generated body passes before it is handed out.

use crate::mesh::Mesh;
use std::collections::HashMap;

/// What is wrong with `mesh` as a body surface, or `None` when it is a clean, closed,
/// consistently oriented 2-manifold in one piece.
///
/// Closed means every edge is shared by exactly two triangles; oriented, that they use it in
/// opposite directions; manifold, that the triangles around every vertex form one fan (no
/// two sheets touching at a point).
///
/// # Performance
/// O(V + F).
pub fn surface_problem(mesh: &Mesh) -> Option<String> {
    let v = mesh.validate();
    if !v.is_clean() {
        return Some(format!("validation: {v}"));
    }
    let topo = mesh.edge_topology();
    if !topo.is_closed() {
        let at = topo
            .face_count
            .iter()
            .position(|&c| c != 2)
            .map(|i| mesh.positions[topo.edges[i].0 as usize])
            .unwrap_or_default();
        return Some(format!(
            "not closed: {} boundary and {} non-manifold edges (one at {:.3}, {:.3}, {:.3})",
            topo.boundary_edges(),
            topo.non_manifold_edges(),
            at.x,
            at.y,
            at.z
        ));
    }
    let mut directed: HashMap<(u32, u32), u32> = HashMap::with_capacity(mesh.triangles.len() * 3);
    for t in &mesh.triangles {
        for k in 0..3 {
            *directed.entry((t[k], t[(k + 1) % 3])).or_insert(0) += 1;
        }
    }
    if directed.values().any(|&c| c != 1) {
        return Some("inconsistent orientation: an edge is used twice in one direction".into());
    }
    let (_, comps) = mesh.connected_components();
    if comps != 1 {
        return Some(format!("{comps} connected components"));
    }
    // Around a manifold vertex the opposite edges of its triangles chain into one cycle.
    let n = mesh.vertex_count();
    let mut link: Vec<Vec<(u32, u32)>> = vec![Vec::new(); n];
    for t in &mesh.triangles {
        for k in 0..3 {
            link[t[k] as usize].push((t[(k + 1) % 3], t[(k + 2) % 3]));
        }
    }
    for (v, edges) in link.iter().enumerate() {
        let Some(&(start, mut cur)) = edges.first() else {
            return Some(format!("vertex {v} is in no triangle"));
        };
        let mut steps = 1;
        while cur != start {
            match edges.iter().find(|e| e.0 == cur) {
                Some(e) => cur = e.1,
                None => return Some(format!("vertex {v}: its triangles do not close a fan")),
            }
            steps += 1;
            if steps > edges.len() {
                break;
            }
        }
        if steps != edges.len() {
            let p = mesh.positions[v];
            return Some(format!(
                "vertex {v} at ({:.3}, {:.3}, {:.3}) is non-manifold: {} triangles in more than one fan",
                p.x,
                p.y,
                p.z,
                edges.len()
            ));
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::fixtures::tetra;

    #[test]
    fn finds_holes_pinches_and_flips() {
        assert_eq!(surface_problem(&tetra()), None);
        let mut open = tetra();
        open.triangles.pop();
        assert!(surface_problem(&open).unwrap().contains("not closed"));
        let mut flipped = tetra();
        flipped.triangles[0].swap(1, 2);
        assert!(surface_problem(&flipped).unwrap().contains("orientation"));
        // Two tetrahedra sharing one vertex: closed, oriented, one component, but pinched.
        let mut two = tetra();
        for p in tetra().positions.iter().skip(1) {
            two.positions.push(-p);
        }
        for t in tetra().triangles {
            two.triangles
                .push(t.map(|k| if k == 0 { 0 } else { k + 3 }));
        }
        // The mirrored copy is inside-out; flip its faces back.
        for t in two.triangles.iter_mut().skip(4) {
            t.swap(1, 2);
        }
        assert!(surface_problem(&two).unwrap().contains("non-manifold"));
    }
}
