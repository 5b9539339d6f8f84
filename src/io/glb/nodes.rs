//! The node hierarchy of a glTF document: parents, local and world matrices, in linear time.
//!
//! glTF validation does not reject a cycle of `children`, and walking every node's parent
//! chain is quadratic in a deep one, so the hierarchy is built once, parents first, and a
//! cycle is an error naming a node on it.

use crate::error::{Error, Location, Result};
use crate::geom::{Mat4, Real};
use std::path::Path;

/// Parents, matrices and a parents-first order of every node.
pub(super) struct Hierarchy {
    /// The parent of each node.
    pub parent: Vec<Option<usize>>,
    /// Each node's own transform.
    pub local: Vec<Mat4>,
    /// Each node's transform in the scene.
    pub world: Vec<Mat4>,
    /// Every node, each after its parent.
    pub order: Vec<usize>,
}

/// Builds the hierarchy of `nodes` (all nodes of the document, in index order).
///
/// # Errors
/// [`Error::Format`] when the `children` links form a cycle.
pub(super) fn hierarchy(nodes: &[gltf::Node], path: &Path) -> Result<Hierarchy> {
    let n = nodes.len();
    let mut parent = vec![None; n];
    for node in nodes {
        for c in node.children() {
            parent[c.index()] = Some(node.index());
        }
    }
    let local: Vec<Mat4> = nodes.iter().map(|n| matrix(&n.transform())).collect();
    let mut world = vec![Mat4::identity(); n];
    // 0: not seen, 1: on the chain being walked, 2: done.
    let mut state = vec![0u8; n];
    let mut order = Vec::with_capacity(n);
    let mut chain = Vec::new();
    for start in 0..n {
        let mut k = start;
        let mut at_root = false;
        while state[k] == 0 {
            state[k] = 1;
            chain.push(k);
            match parent[k] {
                Some(p) => k = p,
                None => {
                    at_root = true;
                    break;
                }
            }
        }
        // Only the chain being walked is marked 1: reaching it again is a cycle.
        if !at_root && state[k] == 1 {
            return Err(cycle(path, k));
        }
        // Top-most first: each node's parent is done before it.
        while let Some(c) = chain.pop() {
            world[c] = parent[c].map_or(local[c], |p| world[p] * local[c]);
            state[c] = 2;
            order.push(c);
        }
    }
    Ok(Hierarchy {
        parent,
        local,
        world,
        order,
    })
}

fn cycle(path: &Path, node: usize) -> Error {
    Error::format(
        path,
        Location::Pointer(format!("/nodes/{node}/children")),
        "the node hierarchy has a cycle (a node is its own ancestor)",
        "the file is corrupt; export it again",
    )
}

/// For each node, the nearest proper ancestor that is a joint (`joint_of` maps node -> joint).
pub(super) fn joint_ancestors(h: &Hierarchy, joint_of: &[Option<usize>]) -> Vec<Option<usize>> {
    let mut out: Vec<Option<usize>> = vec![None; h.parent.len()];
    for &i in &h.order {
        out[i] = h.parent[i].and_then(|p| {
            if joint_of[p].is_some() {
                Some(p)
            } else {
                out[p]
            }
        });
    }
    out
}

fn matrix(t: &gltf::scene::Transform) -> Mat4 {
    let m = t.clone().matrix();
    Mat4::from_fn(|r, c| m[c][r] as Real)
}
