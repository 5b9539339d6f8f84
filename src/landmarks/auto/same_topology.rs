//! Landmarks carried by vertex index onto an example that has the topology of a reference or
//! of a body annotated by hand.
//!
//! Bodies exported from one base mesh (MakeHuman's, a studio's own) share its vertices and
//! faces: vertex `i` is the same place on every body, whatever its shape and pose. There the
//! reference's landmarks and contours, given by vertex, are exact on the example, which no
//! detection from the shape can be: the given plane of a 4-6-point contour leans with the
//! body's shape in a way that the shape's coarse measurements do not predict (BENCHMARKS.md,
//! `## Automatic landmarks`).

use super::Detection;
use crate::bvh::Bvh;
use crate::geom::{Real, Vec3};
use crate::landmarks::{Anchor, Contour, Landmarks};
use crate::mesh::Mesh;
use crate::model::Model;
use std::collections::HashSet;

/// Fewest of the reference's edges that must be edges of the example too. A quad mesh
/// triangulated with the other diagonal of every quad still shares two thirds of its edges;
/// two meshes of the same vertex count but unrelated faces share almost none.
const SHARED_EDGES: Real = 0.6;

/// The undirected edges of `triangles`, each as (smaller, larger) vertex index.
fn edges(triangles: &[[u32; 3]]) -> HashSet<(u32, u32)> {
    triangles
        .iter()
        .flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
        .map(|(a, b)| (a.min(b), a.max(b)))
        .collect()
}

/// Whether `mesh` has the topology of `reference`: as many vertices, and at least
/// [`SHARED_EDGES`] of the reference's edges between the same two vertex indices (so that
/// the same base mesh triangulated another way still counts).
///
/// # Performance
/// One pass over both meshes' triangles: about 5 ms for 13k vertices.
pub fn same_topology(reference: &Mesh, mesh: &Mesh) -> bool {
    if reference.positions.len() != mesh.positions.len() || reference.triangles.is_empty() {
        return false;
    }
    let theirs = edges(&mesh.triangles);
    let ours = edges(&reference.triangles);
    let shared = ours.iter().filter(|e| theirs.contains(e)).count();
    shared as Real >= SHARED_EDGES * ours.len() as Real
}

/// Where a point given on the reference lies: its closest point on the reference's surface,
/// as a triangle's three vertex indices and weights.
type Barycentric = ([u32; 3], [Real; 3]);

/// The landmarks and contours of `reference` (a reference, or any body annotated by hand) on
/// `mesh`, which has its topology ([`same_topology`]): those given by vertex keep their
/// vertices; those given as points keep their place on the reference's surface (the same
/// triangle's vertices, with the same weights). Every confidence is 1. `None` when the
/// topologies differ or the reference has no landmarks.
///
/// # Performance
/// [`same_topology`] plus, when the reference has landmarks given as points, a bounding
/// volume tree of the reference: well under 0.1 s for 13k vertices.
pub fn by_index(reference: &Model, mesh: &Mesh) -> Option<Detection> {
    let given = reference.landmarks.as_ref()?;
    if !same_topology(&reference.mesh, mesh) {
        return None;
    }
    let has_points = given
        .landmarks
        .values()
        .any(|a| matches!(a, Anchor::Point(_)))
        || given
            .contours
            .values()
            .any(|c| matches!(c, Contour::Points(_)));
    let tree = if has_points {
        Some(Bvh::from_mesh(&reference.mesh).ok()?)
    } else {
        None
    };
    let on_reference = |p: &Vec3| -> Option<Barycentric> {
        let hit = tree.as_ref()?.closest(p);
        Some((reference.mesh.triangles[hit.triangle as usize], hit.bary))
    };
    let on_mesh = |(t, w): Barycentric| -> Vec3 {
        (0..3).map(|k| mesh.positions[t[k] as usize] * w[k]).sum()
    };
    let mut lm = Landmarks::default();
    for (name, a) in &given.landmarks {
        let carried = match a {
            Anchor::Vertex(v) => Anchor::Vertex(*v),
            Anchor::Point(p) => Anchor::Point(on_mesh(on_reference(p)?)),
        };
        lm.landmarks.insert(name.clone(), carried);
    }
    for (name, c) in &given.contours {
        let carried = match c {
            Contour::Vertices(v) => Contour::Vertices(v.clone()),
            Contour::Points(ps) => Contour::Points(
                ps.iter()
                    .map(|p| on_reference(p).map(on_mesh))
                    .collect::<Option<_>>()?,
            ),
        };
        lm.contours.insert(name.clone(), carried);
    }
    let confidence = lm.landmarks.keys().map(|n| (n.clone(), 1.0)).collect();
    let contour_confidence = lm.contours.keys().map(|n| (n.clone(), 1.0)).collect();
    let point = |name: &str| lm.point(name, &mesh.positions);
    let bounds = crate::geom::Aabb::from_points(&mesh.positions);
    let mut d = Detection {
        front: front(&point),
        height: bounds.extent().y,
        landmarks: lm,
        confidence,
        contour_confidence,
        low: vec![],
        method: "same topology".into(),
    };
    d.annotate(&format!("{} (by vertex index)", reference.name));
    Some(d)
}

/// The body's front (horizontal unit vector) from where its toes lie past its heels, or
/// +Z when it has neither.
fn front(point: &dyn Fn(&str) -> Option<Vec3>) -> Vec3 {
    let ahead: Vec3 = [("l_toe", "l_heel"), ("r_toe", "r_heel")]
        .iter()
        .filter_map(|(t, h)| Some(point(t)? - point(h)?))
        .sum();
    Vec3::new(ahead.x, 0.0, ahead.z)
        .try_normalize(1e-12)
        .unwrap_or(Vec3::z())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::job::Job;
    use crate::samples::{self, SampleOptions, SampleSet};

    fn set() -> SampleSet {
        samples::generate(&SampleOptions { count: 1, seed: 1 }, &Job::silent()).unwrap()
    }

    fn reference() -> Model {
        set().reference.model
    }

    #[test]
    fn a_posed_copy_of_the_reference_gets_its_landmarks_by_index() {
        let r = reference();
        let mut mesh = r.mesh.clone();
        // Turned a quarter about +Y and scaled: the same vertices, elsewhere.
        for p in &mut mesh.positions {
            *p = Vec3::new(p.z, p.y, -p.x) * 1.7;
        }
        let d = by_index(&r, &mesh).expect("same topology");
        assert_eq!(d.method, "same topology");
        let given = r.landmarks.as_ref().unwrap();
        assert_eq!(d.landmarks.landmarks, given.landmarks);
        assert_eq!(d.landmarks.contours, given.contours);
        assert!(d.confidence.values().all(|&c| c == 1.0));
        assert!(d.low.is_empty());
        // The reference faces +Z; turned as above (+Z goes to +X) it faces +X.
        assert!((d.yaw_degrees() - 90.0).abs() < 5.0, "{}", d.yaw_degrees());
    }

    #[test]
    fn points_keep_their_place_on_the_surface() {
        let mut r = reference();
        let lm = r.landmarks.as_mut().unwrap();
        let v = match lm.landmarks["head_top"] {
            Anchor::Vertex(v) => v as usize,
            Anchor::Point(_) => unreachable!("the sample's landmarks are vertices"),
        };
        let p = r.mesh.positions[v];
        lm.landmarks.insert("head_top".into(), Anchor::Point(p));
        let mut mesh = r.mesh.clone();
        for q in &mut mesh.positions {
            *q += Vec3::new(0.3, 0.0, 0.0);
        }
        let d = by_index(&r, &mesh).unwrap();
        let got = d.landmarks.point("head_top", &mesh.positions).unwrap();
        assert!((got - mesh.positions[v]).norm() < 1e-9, "{got:?}");
    }

    #[test]
    fn another_topology_or_shuffled_faces_are_not_the_same() {
        let set = set();
        let (r, sample) = (set.reference.model, &set.examples[0].model);
        assert!(!same_topology(&r.mesh, &sample.mesh));
        assert!(by_index(&r, &sample.mesh).is_none());
        // Same vertices, faces over other vertex indices.
        let n = r.mesh.positions.len() as u32;
        let mut shuffled = r.mesh.clone();
        for t in &mut shuffled.triangles {
            *t = t.map(|i| (i * 7 + 3) % n);
        }
        assert!(!same_topology(&r.mesh, &shuffled));
        // Reversed faces have the same edges.
        let mut reversed = r.mesh.clone();
        for t in &mut reversed.triangles {
            t.swap(0, 1);
        }
        assert!(same_topology(&r.mesh, &reversed));
    }

    /// A grid of quads, each cut along one diagonal or the other.
    fn grid(other_diagonal: bool) -> Mesh {
        let n = 20u32;
        let positions = (0..n * n)
            .map(|i| Vec3::new(Real::from(i % n), Real::from(i / n), 0.0))
            .collect();
        let mut triangles = vec![];
        for y in 0..n - 1 {
            for x in 0..n - 1 {
                let (a, b, c, d) = (
                    y * n + x,
                    y * n + x + 1,
                    (y + 1) * n + x + 1,
                    (y + 1) * n + x,
                );
                if other_diagonal {
                    triangles.extend([[a, b, d], [b, c, d]]);
                } else {
                    triangles.extend([[a, b, c], [a, c, d]]);
                }
            }
        }
        Mesh::from_triangles(positions, triangles)
    }

    #[test]
    fn the_same_quads_cut_along_the_other_diagonals_are_the_same_topology() {
        assert!(same_topology(&grid(false), &grid(true)));
    }
}
