//! Correcting landmarks by hand: what a workstation needs to select, move, rename, add and
//! delete landmarks and contours, and to pick a vertex under the mouse or near a typed point.
//!
//! A typical session: [`pick_vertex`] with the ray under the mouse (or [`nearest_vertex`] to
//! a typed point), then [`Landmarks::set_landmark`] with [`Anchor::Vertex`], then
//! [`crate::io::sidecar::write`] to save.

use crate::bvh::Bvh;
use crate::error::{Error, Result};
use crate::geom::{Real, Vec3};
use crate::landmarks::{Anchor, Contour, Landmarks};
use crate::mesh::Mesh;

/// The vertex of `mesh` nearest to `p` (`None` for a mesh without vertices).
///
/// # Performance
/// O(V), a scan: about 20 us for 13k vertices; use [`pick_vertex`] with a tree for many
/// queries on the same mesh.
pub fn nearest_vertex(mesh: &Mesh, p: &Vec3) -> Option<u32> {
    crate::geom::nearest_index(&mesh.positions, p).map(|i| i as u32)
}

/// The vertex under a ray (from the camera through the mouse): the corner, of the first
/// triangle the ray `origin + t dir` hits, nearest to the hit. `bvh` must be built over
/// `mesh` ([`Bvh::from_mesh`]). `None` when the ray misses.
pub fn pick_vertex(bvh: &Bvh, mesh: &Mesh, origin: &Vec3, dir: &Vec3) -> Option<u32> {
    let hit = bvh.ray(origin, dir)?;
    let t = mesh.triangles.get(hit.triangle as usize)?;
    let at = origin + dir * hit.t;
    t.iter()
        .copied()
        .filter(|&v| (v as usize) < mesh.positions.len())
        .min_by(|&a, &b| {
            let da = (mesh.positions[a as usize] - at).norm_squared();
            let db = (mesh.positions[b as usize] - at).norm_squared();
            da.total_cmp(&db)
        })
}

/// The landmark whose position on `positions` is nearest to `p` and its distance: selecting
/// a landmark by clicking near it.
pub fn nearest_landmark(lm: &Landmarks, positions: &[Vec3], p: &Vec3) -> Option<(String, Real)> {
    lm.resolve(positions)
        .into_iter()
        .map(|(n, q)| (n, (q - p).norm()))
        .min_by(|a, b| a.1.total_cmp(&b.1))
}

fn unknown(kind: &str, name: &str, names: Vec<&String>) -> Error {
    let list: Vec<&str> = names.iter().map(|s| s.as_str()).collect();
    Error::invalid(
        format!("{kind} {name:?}"),
        format!("there is no {kind} of that name"),
        format!("use one of: {}", list.join(", ")),
    )
}

fn taken(kind: &str, name: &str) -> Error {
    Error::invalid(
        format!("{kind} {name:?}"),
        format!("a {kind} of that name exists already"),
        "delete it first, or choose another name",
    )
}

fn check_name(kind: &str, name: &str) -> Result<()> {
    if name.trim().is_empty() || name.chars().any(char::is_control) {
        return Err(Error::invalid(
            format!("{kind} name {name:?}"),
            "names must be non-empty printable text",
            "use names like `l_elbow` (see the standard names in the README)",
        ));
    }
    Ok(())
}

impl Landmarks {
    /// Adds landmark `name` or moves it to `anchor`; returns where it was before.
    ///
    /// # Errors
    /// [`Error::Invalid`] for an empty or unprintable name.
    pub fn set_landmark(&mut self, name: &str, anchor: Anchor) -> Result<Option<Anchor>> {
        check_name("landmark", name)?;
        Ok(self.landmarks.insert(name.to_string(), anchor))
    }

    /// Moves landmark `name` to the vertex of `mesh` nearest to `p` and returns that vertex.
    ///
    /// # Errors
    /// [`Error::Invalid`] when there is no such landmark or the mesh has no vertex.
    pub fn move_landmark_near(&mut self, name: &str, mesh: &Mesh, p: &Vec3) -> Result<u32> {
        if !self.landmarks.contains_key(name) {
            return Err(unknown("landmark", name, self.landmarks.keys().collect()));
        }
        let v = nearest_vertex(mesh, p).ok_or_else(|| {
            Error::invalid("move landmark", "the mesh has no vertices", "load a mesh")
        })?;
        self.landmarks.insert(name.to_string(), Anchor::Vertex(v));
        Ok(v)
    }

    /// Renames landmark `from` to `to`.
    ///
    /// # Errors
    /// [`Error::Invalid`] when `from` does not exist, `to` exists, or `to` is not a name.
    pub fn rename_landmark(&mut self, from: &str, to: &str) -> Result<()> {
        check_name("landmark", to)?;
        if from == to {
            return Ok(());
        }
        if self.landmarks.contains_key(to) {
            return Err(taken("landmark", to));
        }
        let a = self
            .landmarks
            .remove(from)
            .ok_or_else(|| unknown("landmark", from, self.landmarks.keys().collect()))?;
        self.landmarks.insert(to.to_string(), a);
        rename_key(&mut self.extra, "confidence", from, to);
        Ok(())
    }

    /// Deletes landmark `name` and returns it.
    ///
    /// # Errors
    /// [`Error::Invalid`] when there is no such landmark.
    pub fn remove_landmark(&mut self, name: &str) -> Result<Anchor> {
        let a = self
            .landmarks
            .remove(name)
            .ok_or_else(|| unknown("landmark", name, self.landmarks.keys().collect()))?;
        remove_key(&mut self.extra, "confidence", name);
        Ok(a)
    }

    /// Adds contour `name` or replaces its members; returns the old members.
    ///
    /// # Errors
    /// [`Error::Invalid`] for a bad name or fewer than 3 members.
    pub fn set_contour(&mut self, name: &str, contour: Contour) -> Result<Option<Contour>> {
        check_name("contour", name)?;
        if contour.len() < 3 {
            return Err(Error::invalid(
                format!("contour {name:?}"),
                format!("{} members; a contour needs at least 3", contour.len()),
                "give at least 3 vertices or points around the limb",
            ));
        }
        Ok(self.contours.insert(name.to_string(), contour))
    }

    /// Renames contour `from` to `to`.
    ///
    /// # Errors
    /// As [`Landmarks::rename_landmark`].
    pub fn rename_contour(&mut self, from: &str, to: &str) -> Result<()> {
        check_name("contour", to)?;
        if from == to {
            return Ok(());
        }
        if self.contours.contains_key(to) {
            return Err(taken("contour", to));
        }
        let c = self
            .contours
            .remove(from)
            .ok_or_else(|| unknown("contour", from, self.contours.keys().collect()))?;
        self.contours.insert(to.to_string(), c);
        rename_key(&mut self.extra, "contour_confidence", from, to);
        Ok(())
    }

    /// Deletes contour `name` and returns it.
    ///
    /// # Errors
    /// [`Error::Invalid`] when there is no such contour.
    pub fn remove_contour(&mut self, name: &str) -> Result<Contour> {
        let c = self
            .contours
            .remove(name)
            .ok_or_else(|| unknown("contour", name, self.contours.keys().collect()))?;
        remove_key(&mut self.extra, "contour_confidence", name);
        Ok(c)
    }
}

/// Renames `from` to `to` inside the object `extra[field]`, if present (a landmark's
/// confidence follows it).
fn rename_key(
    extra: &mut std::collections::BTreeMap<String, serde_json::Value>,
    field: &str,
    from: &str,
    to: &str,
) {
    if let Some(serde_json::Value::Object(m)) = extra.get_mut(field)
        && let Some(v) = m.remove(from)
    {
        m.insert(to.to_string(), v);
    }
}

/// Removes `name` from the object `extra[field]`, if present.
fn remove_key(
    extra: &mut std::collections::BTreeMap<String, serde_json::Value>,
    field: &str,
    name: &str,
) {
    if let Some(serde_json::Value::Object(m)) = extra.get_mut(field) {
        m.remove(name);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::fixtures::cube;

    #[test]
    fn pick_and_nearest_vertex_on_a_cube() {
        let m = cube();
        let bvh = Bvh::from_mesh(&m).unwrap();
        // Straight down onto the top face near corner (1, 1, 1).
        let v = pick_vertex(&bvh, &m, &Vec3::new(0.9, 3.0, 0.8), &-Vec3::y()).unwrap();
        assert_eq!(m.positions[v as usize], Vec3::new(1.0, 1.0, 1.0));
        assert!(pick_vertex(&bvh, &m, &Vec3::new(5.0, 3.0, 5.0), &-Vec3::y()).is_none());
        assert_eq!(nearest_vertex(&m, &Vec3::new(-0.2, 0.1, 0.1)), Some(0));
        assert_eq!(nearest_vertex(&Mesh::default(), &Vec3::zeros()), None);
    }

    #[test]
    fn rename_add_delete_keep_confidences_in_step() {
        let m = cube();
        let mut lm = Landmarks::default();
        lm.set_landmark("head_top", Anchor::Vertex(6)).unwrap();
        lm.extra
            .insert("confidence".into(), serde_json::json!({"head_top": 0.4}));
        lm.rename_landmark("head_top", "crown").unwrap();
        assert!(lm.landmarks.contains_key("crown"));
        assert_eq!(lm.extra["confidence"]["crown"], 0.4);
        assert!(
            lm.rename_landmark("nope", "x")
                .unwrap_err()
                .to_string()
                .contains("crown")
        );
        lm.set_landmark("l_knee", Anchor::Vertex(0)).unwrap();
        assert!(lm.rename_landmark("crown", "l_knee").is_err());
        assert_eq!(
            lm.move_landmark_near("l_knee", &m, &Vec3::new(1.1, 0.0, 0.0))
                .unwrap(),
            1
        );
        assert_eq!(lm.remove_landmark("crown").unwrap(), Anchor::Vertex(6));
        assert!(lm.extra["confidence"].get("crown").is_none());
        assert!(lm.set_landmark("", Anchor::Vertex(0)).is_err());
        assert!(
            lm.set_contour("waist", Contour::Vertices(vec![0, 1]))
                .is_err()
        );
        lm.set_contour("waist", Contour::Vertices(vec![0, 1, 2]))
            .unwrap();
        lm.rename_contour("waist", "belly").unwrap();
        assert_eq!(lm.remove_contour("belly").unwrap().len(), 3);
        assert!(lm.remove_contour("belly").is_err());
        let (n, d) = nearest_landmark(&lm, &m.positions, &Vec3::new(1.0, 0.1, 0.0)).unwrap();
        assert_eq!(n, "l_knee");
        assert!((d - 0.1).abs() < 1e-12);
    }
}
