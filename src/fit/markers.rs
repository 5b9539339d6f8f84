//! Markers: the reference-to-example correspondences that drive skeleton fitting.
//!
//! A marker is a weighted set of reference vertices and a target point on the example. Every
//! landmark present on both models is a marker (one vertex), and so is every contour present on
//! both: the centroid of the reference's ring against the centroid of the example's. Contour
//! centroids lie on the limb's axis, so they pin bone directions that the thesis's landmarks
//! alone (surface points at the joints) leave loose.

use crate::geom::{Real, Vec3};
use crate::landmarks::{Anchor, Landmarks};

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

/// Builds markers from the reference's landmarks (vertex anchors; a point anchor is snapped to
/// the nearest reference vertex) and the example's (resolved to points in `example_positions`).
/// `transform` maps example points into the frame the fit works in.
pub fn build(
    reference: &Landmarks,
    reference_positions: &[Vec3],
    example: &Landmarks,
    example_positions: &[Vec3],
    contour_weight: Real,
    transform: &dyn Fn(&Vec3) -> Vec3,
) -> Vec<Marker> {
    let nearest = |p: &Vec3| {
        reference_positions
            .iter()
            .enumerate()
            .min_by(|a, b| {
                (a.1 - p)
                    .norm_squared()
                    .total_cmp(&(b.1 - p).norm_squared())
            })
            .map_or(0, |(i, _)| i as u32)
    };
    let mut out = Vec::new();
    for (name, a) in &reference.landmarks {
        let Some(t) = example.point(name, example_positions) else {
            continue;
        };
        let v = match a {
            Anchor::Vertex(i) => *i,
            Anchor::Point(p) => nearest(p),
        };
        if v as usize >= reference_positions.len() {
            continue;
        }
        out.push(Marker {
            name: name.clone(),
            verts: vec![(v, 1.0)],
            target: transform(&t),
            weight: 1.0,
            core: CORE.contains(&name.as_str()),
        });
    }
    if contour_weight > 0.0 {
        for (name, c) in &reference.contours {
            let Some(pts) = example.contour_points(name, example_positions) else {
                continue;
            };
            if pts.len() < 3 {
                continue;
            }
            let verts: Vec<u32> = match c {
                crate::landmarks::Contour::Vertices(v) => v.clone(),
                crate::landmarks::Contour::Points(p) => p.iter().map(nearest).collect(),
            };
            let verts: Vec<u32> = verts
                .into_iter()
                .filter(|&v| (v as usize) < reference_positions.len())
                .collect();
            if verts.len() < 3 {
                continue;
            }
            let w = 1.0 / verts.len() as Real;
            let centroid = pts.iter().sum::<Vec3>() / pts.len() as Real;
            out.push(Marker {
                name: format!("contour:{name}"),
                verts: verts.into_iter().map(|v| (v, w)).collect(),
                target: transform(&centroid),
                weight: contour_weight,
                core: false,
            });
        }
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
