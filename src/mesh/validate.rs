//! `Mesh::validate`: the O(V+F) check run after every import.

use super::Mesh;
use crate::error::{Error, Result};
use crate::geom::AREA_EPS;
use std::collections::HashSet;
use std::fmt;

/// What [`Mesh::validate`] found. Out-of-range indices and non-finite coordinates make a mesh
/// unusable; degenerate and duplicate faces are counted and reported but tolerated.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct Validation {
    /// Number of vertices.
    pub vertices: usize,
    /// Number of triangles.
    pub triangles: usize,
    /// Triangles with an index past the last vertex.
    pub out_of_range: usize,
    /// First triangle with an out-of-range index.
    pub first_out_of_range: Option<usize>,
    /// Vertices with a NaN or infinite coordinate.
    pub non_finite: usize,
    /// First vertex with a non-finite coordinate.
    pub first_non_finite: Option<usize>,
    /// Triangles with a repeated index or (near) zero area.
    pub degenerate: usize,
    /// Triangles using the same three vertices as an earlier one.
    pub duplicate: usize,
}

impl Validation {
    /// True when the mesh can be used: every index in range, every coordinate finite, and at
    /// least one vertex and one triangle.
    pub fn is_usable(&self) -> bool {
        self.out_of_range == 0 && self.non_finite == 0 && self.vertices > 0 && self.triangles > 0
    }

    /// True when nothing at all was found.
    pub fn is_clean(&self) -> bool {
        self.is_usable() && self.degenerate == 0 && self.duplicate == 0
    }
}

impl fmt::Display for Validation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.is_clean() {
            return write!(f, "ok");
        }
        let mut parts = Vec::new();
        if self.vertices == 0 {
            parts.push("no vertices".to_string());
        }
        if self.triangles == 0 {
            parts.push("no faces".to_string());
        }
        if self.out_of_range > 0 {
            parts.push(format!(
                "{} faces with indices out of range (first: face {})",
                self.out_of_range,
                self.first_out_of_range.unwrap_or(0)
            ));
        }
        if self.non_finite > 0 {
            parts.push(format!(
                "{} vertices with non-finite coordinates (first: vertex {})",
                self.non_finite,
                self.first_non_finite.unwrap_or(0)
            ));
        }
        if self.degenerate > 0 {
            parts.push(format!("{} degenerate faces", self.degenerate));
        }
        if self.duplicate > 0 {
            parts.push(format!("{} duplicate faces", self.duplicate));
        }
        write!(f, "{}", parts.join(", "))
    }
}

impl Mesh {
    /// Checks indices, coordinates, degenerate and duplicate triangles.
    ///
    /// # Performance
    /// O(V + F): one pass over vertices, one over triangles with a hash set.
    pub fn validate(&self) -> Validation {
        let n = self.positions.len();
        let mut v = Validation {
            vertices: n,
            triangles: self.triangles.len(),
            ..Default::default()
        };
        for (i, p) in self.positions.iter().enumerate() {
            if !(p.x.is_finite() && p.y.is_finite() && p.z.is_finite()) {
                v.non_finite += 1;
                v.first_non_finite.get_or_insert(i);
            }
        }
        let mut seen: HashSet<[u32; 3]> = HashSet::with_capacity(self.triangles.len());
        for (i, t) in self.triangles.iter().enumerate() {
            if t.iter().any(|&k| k as usize >= n) {
                v.out_of_range += 1;
                v.first_out_of_range.get_or_insert(i);
                continue;
            }
            let [a, b, c] = t.map(|k| &self.positions[k as usize]);
            if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
                v.degenerate += 1;
            } else {
                let cr = (b - a).cross(&(c - a));
                // Relative test: the area must be small against the edges' own scale.
                let scale = (b - a).norm_squared().max((c - a).norm_squared());
                if cr.norm_squared() <= AREA_EPS * AREA_EPS + 1e-24 * scale * scale {
                    v.degenerate += 1;
                }
            }
            let mut key = *t;
            key.sort_unstable();
            if !seen.insert(key) {
                v.duplicate += 1;
            }
        }
        v
    }

    /// Runs [`Mesh::validate`] and turns an unusable result into an error naming `source`.
    ///
    /// # Errors
    /// [`Error::Invalid`] when indices are out of range, coordinates are not finite, or the
    /// mesh has no vertices or faces.
    pub fn ensure_usable(&self, source: &str) -> Result<Validation> {
        let v = self.validate();
        if v.is_usable() {
            Ok(v)
        } else {
            Err(Error::invalid(
                source,
                format!("unusable mesh: {v}"),
                "re-export the model from its modelling tool (triangulated or quads, no NaN)",
            ))
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::geom::Vec3;
    use crate::mesh::fixtures::{cube, tetra};

    #[test]
    fn clean_meshes_are_clean() {
        assert!(cube().validate().is_clean());
        assert!(tetra().validate().is_clean());
    }

    #[test]
    fn problems_are_counted() {
        let mut t = tetra();
        t.triangles.push([0, 1, 9]);
        t.triangles.push([0, 0, 1]);
        t.triangles.push([1, 0, 2]);
        t.positions[3] = Vec3::new(f64::NAN, 0.0, 0.0);
        let v = t.validate();
        assert_eq!(v.out_of_range, 1);
        assert_eq!(v.first_out_of_range, Some(4));
        assert_eq!(v.degenerate, 1);
        assert_eq!(v.duplicate, 1);
        assert_eq!(v.non_finite, 1);
        assert!(!v.is_usable());
        assert!(
            t.ensure_usable("t.obj")
                .unwrap_err()
                .to_string()
                .contains("out of range")
        );
    }
}
