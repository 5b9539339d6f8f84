//! Landmarks, contours and annotations of a model (the `landmarks/1` sidecar's content).
//!
//! A landmark is a vertex of the model or a free point; a contour is a set of vertices or points
//! lying roughly in one plane around a limb or the torso (their order means nothing);
//! annotations are free named numbers (the artistic parameters). The file format lives in
//! [`crate::io::sidecar`].

pub mod auto;

use crate::error::{Error, Result};
use crate::geom::{Mat3, Real, Vec3};
use std::collections::BTreeMap;

/// The landmark names every humanoid in populace carries (MakeHuman set's README order).
pub const LANDMARK_NAMES: [&str; 22] = [
    "head_top",
    "nape",
    "throat",
    "crotch",
    "l_shoulder",
    "l_elbow",
    "l_wrist",
    "l_hand_tip",
    "l_hip",
    "l_knee",
    "l_ankle",
    "l_heel",
    "l_toe",
    "r_shoulder",
    "r_elbow",
    "r_wrist",
    "r_hand_tip",
    "r_hip",
    "r_knee",
    "r_ankle",
    "r_heel",
    "r_toe",
];

/// The contour names every humanoid in populace carries.
pub const CONTOUR_NAMES: [&str; 22] = [
    "neck",
    "chest",
    "waist",
    "hips",
    "l_upper_arm",
    "l_elbow",
    "l_forearm",
    "l_wrist",
    "l_thigh",
    "l_mid_thigh",
    "l_knee",
    "l_calf",
    "l_ankle",
    "r_upper_arm",
    "r_elbow",
    "r_forearm",
    "r_wrist",
    "r_thigh",
    "r_mid_thigh",
    "r_knee",
    "r_calf",
    "r_ankle",
];

/// Where a landmark is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Anchor {
    /// A vertex of the model (0-based, file order).
    Vertex(u32),
    /// A free point in model space.
    Point(Vec3),
}

/// The members of a contour.
#[derive(Debug, Clone, PartialEq)]
pub enum Contour {
    /// Vertices of the model.
    Vertices(Vec<u32>),
    /// Free points.
    Points(Vec<Vec3>),
}

impl Contour {
    /// Number of members.
    pub fn len(&self) -> usize {
        match self {
            Contour::Vertices(v) => v.len(),
            Contour::Points(p) => p.len(),
        }
    }

    /// True when the contour has no members.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The member positions on a mesh with vertex `positions`.
    pub fn points(&self, positions: &[Vec3]) -> Vec<Vec3> {
        match self {
            Contour::Vertices(v) => v
                .iter()
                .filter_map(|&i| positions.get(i as usize).copied())
                .collect(),
            Contour::Points(p) => p.clone(),
        }
    }
}

impl Anchor {
    /// The landmark's position on a mesh with vertex `positions` (`None` if out of range).
    pub fn point(&self, positions: &[Vec3]) -> Option<Vec3> {
        match *self {
            Anchor::Vertex(i) => positions.get(i as usize).copied(),
            Anchor::Point(p) => Some(p),
        }
    }
}

/// Landmarks, contours and annotations of one model.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Landmarks {
    /// Named landmarks.
    pub landmarks: BTreeMap<String, Anchor>,
    /// Named contours.
    pub contours: BTreeMap<String, Contour>,
    /// Named artistic or intuitive parameters (e.g. `weight`, `muscle`, `orcish`).
    pub annotations: BTreeMap<String, Real>,
    /// Top-level fields of the file that populace does not interpret (`license`, ...), kept so
    /// that rewriting a sidecar loses nothing.
    pub extra: BTreeMap<String, serde_json::Value>,
}

/// A plane through a centroid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plane {
    /// A point on the plane (the centroid of the fitted points).
    pub point: Vec3,
    /// Unit normal.
    pub normal: Vec3,
}

impl Plane {
    /// Signed distance of `p` from the plane.
    pub fn distance(&self, p: &Vec3) -> Real {
        (p - self.point).dot(&self.normal)
    }

    /// The projection of `p` onto the plane.
    pub fn project(&self, p: &Vec3) -> Vec3 {
        p - self.normal * self.distance(p)
    }

    /// The least-squares plane of `points` (normal = direction of least spread).
    /// `None` for fewer than 3 points or collinear points.
    pub fn fit(points: &[Vec3]) -> Option<Plane> {
        if points.len() < 3 {
            return None;
        }
        let c: Vec3 = points.iter().sum::<Vec3>() / points.len() as Real;
        let mut cov = Mat3::zeros();
        for p in points {
            let d = p - c;
            cov += d * d.transpose();
        }
        let eig = cov.symmetric_eigen();
        let mut idx = [0usize, 1, 2];
        idx.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
        // Collinear points: two vanishing eigenvalues leave the normal undetermined.
        if eig.eigenvalues[idx[1]] <= 1e-14 * eig.eigenvalues[idx[2]].max(1e-300) {
            return None;
        }
        let n = eig.eigenvectors.column(idx[0]).into_owned();
        Some(Plane {
            point: c,
            normal: n.normalize(),
        })
    }
}

impl Landmarks {
    /// Checks vertex indices against a mesh of `vertex_count` vertices and contour sizes.
    ///
    /// # Errors
    /// [`Error::Invalid`] naming the landmark or contour (its JSON pointer) and the bad index.
    pub fn check(&self, vertex_count: usize) -> Result<()> {
        for (name, a) in &self.landmarks {
            if let Anchor::Vertex(i) = a
                && *i as usize >= vertex_count
            {
                return Err(Error::invalid(
                    format!("/landmarks/{name}/vertex"),
                    format!("vertex {i} is beyond the mesh's {vertex_count} vertices"),
                    "the sidecar belongs to another mesh or topology; regenerate it with `populace landmarks`",
                ));
            }
        }
        for (name, c) in &self.contours {
            if c.len() < 3 {
                return Err(Error::invalid(
                    format!("/contours/{name}"),
                    format!(
                        "contour has {} members; a contour needs at least 3",
                        c.len()
                    ),
                    "add members around the limb or remove the contour",
                ));
            }
            if let Contour::Vertices(v) = c
                && let Some(i) = v.iter().find(|&&i| i as usize >= vertex_count)
            {
                return Err(Error::invalid(
                    format!("/contours/{name}/vertices"),
                    format!("vertex {i} is beyond the mesh's {vertex_count} vertices"),
                    "the sidecar belongs to another mesh or topology; regenerate it",
                ));
            }
        }
        Ok(())
    }

    /// Positions of all landmarks on `positions`, by name.
    pub fn resolve(&self, positions: &[Vec3]) -> BTreeMap<String, Vec3> {
        self.landmarks
            .iter()
            .filter_map(|(n, a)| a.point(positions).map(|p| (n.clone(), p)))
            .collect()
    }

    /// The landmark named `name` on `positions`.
    pub fn point(&self, name: &str, positions: &[Vec3]) -> Option<Vec3> {
        self.landmarks.get(name).and_then(|a| a.point(positions))
    }

    /// Members of contour `name` on `positions`.
    pub fn contour_points(&self, name: &str, positions: &[Vec3]) -> Option<Vec<Vec3>> {
        self.contours.get(name).map(|c| c.points(positions))
    }

    /// The same landmarks with every vertex anchor turned into its point on `positions`, for
    /// carrying landmarks to a mesh of another topology.
    pub fn to_points(&self, positions: &[Vec3]) -> Landmarks {
        Landmarks {
            landmarks: self
                .landmarks
                .iter()
                .filter_map(|(n, a)| a.point(positions).map(|p| (n.clone(), Anchor::Point(p))))
                .collect(),
            contours: self
                .contours
                .iter()
                .map(|(n, c)| (n.clone(), Contour::Points(c.points(positions))))
                .collect(),
            annotations: self.annotations.clone(),
            extra: self.extra.clone(),
        }
    }

    /// The same landmarks with every vertex index `i` renamed `f(i)` (a contour keeps each
    /// vertex once), for moving between a file's split vertices and the welded surface.
    pub fn map_vertices(&self, f: impl Fn(u32) -> u32) -> Landmarks {
        let landmarks = self
            .landmarks
            .iter()
            .map(|(n, a)| {
                let a = match *a {
                    Anchor::Vertex(i) => Anchor::Vertex(f(i)),
                    p => p,
                };
                (n.clone(), a)
            })
            .collect();
        let contours = self
            .contours
            .iter()
            .map(|(n, c)| {
                let c = match c {
                    Contour::Vertices(v) => {
                        let mut seen = std::collections::HashSet::new();
                        Contour::Vertices(
                            v.iter()
                                .map(|&i| f(i))
                                .filter(|i| seen.insert(*i))
                                .collect(),
                        )
                    }
                    p => p.clone(),
                };
                (n.clone(), c)
            })
            .collect();
        Landmarks {
            landmarks,
            contours,
            annotations: self.annotations.clone(),
            extra: self.extra.clone(),
        }
    }

    /// Standard landmark and contour names missing here.
    pub fn missing_standard(&self) -> Vec<&'static str> {
        LANDMARK_NAMES
            .iter()
            .filter(|n| !self.landmarks.contains_key(**n))
            .chain(
                CONTOUR_NAMES
                    .iter()
                    .filter(|n| !self.contours.contains_key(**n)),
            )
            .copied()
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn plane_fit_of_a_ring() {
        let pts: Vec<Vec3> = (0..12)
            .map(|i| {
                let a = i as f64 * std::f64::consts::FRAC_PI_6;
                Vec3::new(a.cos(), 2.0, a.sin())
            })
            .collect();
        let p = Plane::fit(&pts).unwrap();
        assert_relative_eq!(p.normal.y.abs(), 1.0, epsilon = 1e-9);
        assert_relative_eq!(p.point.y, 2.0, epsilon = 1e-12);
        assert!(Plane::fit(&pts[..2]).is_none());
        let line: Vec<Vec3> = (0..5).map(|i| Vec3::new(i as f64, 0.0, 0.0)).collect();
        assert!(Plane::fit(&line).is_none());
    }

    #[test]
    fn check_names_the_pointer() {
        let mut l = Landmarks::default();
        l.landmarks.insert("head_top".into(), Anchor::Vertex(10));
        assert!(l.check(11).is_ok());
        let e = l.check(10).unwrap_err().to_string();
        assert!(e.contains("/landmarks/head_top/vertex"), "{e}");
        l.contours
            .insert("waist".into(), Contour::Vertices(vec![1, 2]));
        assert!(l.check(11).unwrap_err().to_string().contains("at least 3"));
        assert_eq!(l.missing_standard().len(), 42);
    }
}
