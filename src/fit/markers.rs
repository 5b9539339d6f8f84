//! Markers: the reference-to-example correspondences that drive skeleton fitting.
//!
//! A marker is a weighted set of reference vertices and a target point on the example. Every
//! landmark present on both models is a marker (one vertex), and so is every contour present on
//! both: the centre of the reference's ring against the centre of the example's. Contour
//! centres lie on the limb's axis, so they pin bone directions that the thesis's landmarks
//! alone (surface points at the joints) leave loose. A contour given as an arc on one side and
//! a ring on the other is completed first ([`super::rings`]).

use super::rings;
use crate::geom::{Mat3, Real, Vec3};
use crate::landmarks::{Anchor, Landmarks, Plane};

/// One correspondence.
#[derive(Debug, Clone, PartialEq)]
pub struct Marker {
    /// Landmark or contour name (`contour:` prefix for contours).
    pub name: String,
    /// Reference vertices and their weights (summing to 1).
    pub verts: Vec<(u32, Real)>,
    /// Where the marker is on the example.
    pub target: Vec3,
    /// Weight of this marker's error.
    pub weight: Real,
    /// True for the landmarks that define the torso (used for the similarity fit).
    pub core: bool,
}

impl Marker {
    /// An unnamed, non-core marker on one vertex: the surface markers of the pose refit.
    pub fn vertex(v: u32, target: Vec3, weight: Real) -> Marker {
        Marker {
            name: String::new(),
            verts: vec![(v, 1.0)],
            target,
            weight,
            core: false,
        }
    }

    /// Where `rig` (bind-space `rest`) puts this marker under the skinning matrices `skin`.
    pub fn skinned(
        &self,
        rig: &crate::rig::Rig,
        rest: &[Vec3],
        skin: &[crate::geom::Mat4],
    ) -> Vec3 {
        let mut p = Vec3::zeros();
        for &(v, w) in &self.verts {
            let (js, ws) = rig.skin.influences(v as usize);
            let r = &rest[v as usize];
            let mut q = Vec3::zeros();
            for (&j, &wj) in js.iter().zip(ws) {
                q += crate::geom::transform_point(&skin[j as usize], r) * wj;
            }
            p += q * w;
        }
        p
    }
}

/// Landmarks of the torso: their layout hardly changes with arm and leg poses.
const CORE: [&str; 8] = [
    "head_top",
    "nape",
    "throat",
    "crotch",
    "l_shoulder",
    "r_shoulder",
    "l_hip",
    "r_hip",
];

fn nearest(positions: &[Vec3], p: &Vec3) -> u32 {
    crate::geom::nearest_index(positions, p).map_or(0, |i| i as u32)
}

/// Builds a marker for every landmark on both models: the reference's (a vertex anchor, or a
/// point anchor snapped to the nearest reference vertex) against the example's (resolved to a
/// point in `example_positions`, in the example's frame).
pub fn landmarks(
    reference: &Landmarks,
    reference_positions: &[Vec3],
    example: &Landmarks,
    example_positions: &[Vec3],
) -> Vec<Marker> {
    let mut out = Vec::new();
    for (name, a) in &reference.landmarks {
        let Some(t) = example.point(name, example_positions) else {
            continue;
        };
        let v = match a {
            Anchor::Vertex(i) => *i,
            Anchor::Point(p) => nearest(reference_positions, p),
        };
        if v as usize >= reference_positions.len() {
            continue;
        }
        out.push(Marker {
            name: name.clone(),
            verts: vec![(v, 1.0)],
            target: t,
            weight: 1.0,
            core: CORE.contains(&name.as_str()),
        });
    }
    out
}

/// The reference's side of a contour pairing: its contours and the mesh they lie on, whose
/// triangles complete an arc into a section.
pub struct Side<'a> {
    /// The contours.
    pub landmarks: &'a Landmarks,
    /// The mesh's vertex positions.
    pub positions: &'a [Vec3],
    /// The mesh's triangles.
    pub triangles: &'a [[u32; 3]],
}

/// Builds a marker for every contour on both models, with `weight`: the centre of the
/// reference's ring against the centre of the example's (`example`: its contours and vertex
/// positions; the target is in the example's frame).
/// `to_example` rotates reference-frame directions into the example's frame. When the
/// reference lists only an arc where the example has a ring, the arc is completed on the
/// reference's mesh ([`rings::complete`]) square to the example ring's plane. (The bone the
/// arc's vertices follow gives no better plane: at the ankle that bone is the foot, at the
/// hips the pelvis, whose head-to-tail directions cross the contour.) An arc on the
/// example's side is kept as it is: the reference ring's plane is a rest-pose plane turned by
/// the similarity only, and square to it the section cut a posed example's torso obliquely
/// (`reference.glb` onto four `examples-low` bodies went from 24.7 to 28.4 mm).
pub fn contours(
    reference: &Side<'_>,
    example: (&Landmarks, &[Vec3]),
    to_example: &Mat3,
    weight: Real,
) -> Vec<Marker> {
    let (example_landmarks, example_positions) = example;
    let mut out = Vec::new();
    for (name, c) in &reference.landmarks.contours {
        let Some(pts) = example_landmarks.contour_points(name, example_positions) else {
            continue;
        };
        if pts.len() < 3 {
            continue;
        }
        let verts: Vec<u32> = match c {
            crate::landmarks::Contour::Vertices(v) => v.clone(),
            crate::landmarks::Contour::Points(p) => {
                p.iter().map(|q| nearest(reference.positions, q)).collect()
            }
        };
        let verts: Vec<u32> = verts
            .into_iter()
            .filter(|&v| (v as usize) < reference.positions.len())
            .collect();
        if verts.len() < 3 {
            continue;
        }
        let ref_pts: Vec<Vec3> = verts
            .iter()
            .map(|&v| reference.positions[v as usize])
            .collect();
        let w = 1.0 / verts.len() as Real;
        let mut ref_verts: Vec<(u32, Real)> = verts.iter().map(|&v| (v, w)).collect();
        let target = pts.iter().sum::<Vec3>() / pts.len() as Real;
        let ring = |p: &[Vec3]| rings::ring_plane(p).map(|pl: Plane| pl.normal);
        if let (None, Some(n)) = (ring(&ref_pts), ring(&pts)) {
            let n = to_example.transpose() * n;
            if let Some(v) = rings::complete(reference.positions, reference.triangles, &ref_pts, &n)
            {
                ref_verts = v;
            }
        }
        out.push(Marker {
            name: format!("contour:{name}"),
            verts: ref_verts,
            target,
            weight,
            core: false,
        });
    }
    out
}

/// The marker's position on a mesh with `positions`.
pub fn position(m: &Marker, positions: &[Vec3]) -> Vec3 {
    m.verts
        .iter()
        .map(|&(v, w)| positions[v as usize] * w)
        .sum()
}
