//! Triangle meshes: positions, triangles, and the original polygons kept for export.
//!
//! A [`Mesh`] always has `triangles` (what every algorithm reads). When it came from a file with
//! quads or n-gons, `polygons` keeps those faces so an OBJ written back has the artist's quads;
//! `triangles` is then their fan triangulation, in polygon order. Vertex order is never changed
//! by any reader: landmark sidecars and the normalized models refer to vertices by index.

mod normals;
mod topology;
mod validate;

pub use normals::{face_normal, triangle_area, vertex_normals};
pub use topology::{Edge, EdgeTopology};
pub use validate::Validation;

use crate::error::{Error, Result};
use crate::geom::{Aabb, Mat4, Vec3, transform_point, transform_vector};

/// The original faces of a mesh, in compressed-row form: face `i` is
/// `indices[offsets[i]..offsets[i + 1]]`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Polygons {
    /// `face_count() + 1` offsets into `indices`, starting at 0.
    pub offsets: Vec<u32>,
    /// Vertex indices of all faces, one after another.
    pub indices: Vec<u32>,
}

impl Polygons {
    /// An empty set of faces.
    pub fn new() -> Self {
        Polygons {
            offsets: vec![0],
            indices: Vec::new(),
        }
    }

    /// Appends one face.
    pub fn push(&mut self, face: &[u32]) {
        self.indices.extend_from_slice(face);
        self.offsets.push(self.indices.len() as u32);
    }

    /// Number of faces.
    pub fn face_count(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// The vertices of face `i`.
    pub fn face(&self, i: usize) -> &[u32] {
        &self.indices[self.offsets[i] as usize..self.offsets[i + 1] as usize]
    }

    /// Iterates over all faces.
    pub fn iter(&self) -> impl Iterator<Item = &[u32]> + '_ {
        self.offsets
            .windows(2)
            .map(move |w| &self.indices[w[0] as usize..w[1] as usize])
    }

    /// Fan triangulation of every face with at least 3 vertices, in face order.
    pub fn triangulate(&self) -> Vec<[u32; 3]> {
        let mut tris = Vec::with_capacity(self.indices.len());
        for f in self.iter() {
            for k in 1..f.len().saturating_sub(1) {
                tris.push([f[0], f[k], f[k + 1]]);
            }
        }
        tris
    }
}

/// Normals as a file gave them. Dropped as soon as positions change; exports recompute them
/// with [`Mesh::vertex_normals`].
#[derive(Debug, Clone, PartialEq)]
pub enum Normals {
    /// One normal per vertex (glTF `NORMAL`).
    PerVertex(Vec<Vec3>),
    /// A pool of normals and, for each polygon corner (parallel to [`Polygons::indices`]), an
    /// index into it (OBJ `vn` with `f v//vn`).
    PerCorner {
        /// The normal pool.
        values: Vec<Vec3>,
        /// Index into `values` per polygon corner.
        corners: Vec<u32>,
    },
}

/// A named range of faces (an OBJ `g` or `o` statement).
#[derive(Debug, Clone, PartialEq)]
pub struct Group {
    /// The group's name.
    pub name: String,
    /// First face of the group (a polygon index when the mesh has polygons, else a triangle).
    pub first_face: usize,
    /// Number of faces in the group.
    pub face_count: usize,
}

/// A triangle mesh.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Mesh {
    /// Vertex positions in metres, in file order.
    pub positions: Vec<Vec3>,
    /// Triangles, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
    /// The original polygons, when the source had faces other than triangles.
    pub polygons: Option<Polygons>,
    /// Normals as loaded; `None` after any change of positions.
    pub normals: Option<Normals>,
    /// Face groups as loaded.
    pub groups: Vec<Group>,
}

impl Mesh {
    /// A mesh of triangles only.
    pub fn from_triangles(positions: Vec<Vec3>, triangles: Vec<[u32; 3]>) -> Self {
        Mesh {
            positions,
            triangles,
            ..Default::default()
        }
    }

    /// A mesh of polygons (quads, n-gons); `triangles` is their fan triangulation.
    pub fn from_polygons(positions: Vec<Vec3>, polygons: Polygons) -> Self {
        let triangles = polygons.triangulate();
        Mesh {
            positions,
            triangles,
            polygons: Some(polygons),
            ..Default::default()
        }
    }

    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    /// Number of original faces (polygons if kept, else triangles).
    pub fn face_count(&self) -> usize {
        self.polygons
            .as_ref()
            .map_or(self.triangles.len(), Polygons::face_count)
    }

    /// Bounding box of the vertices.
    pub fn bounds(&self) -> Aabb {
        Aabb::from_points(&self.positions)
    }

    /// Replaces the positions (same count), dropping loaded normals that no longer match.
    ///
    /// # Errors
    /// [`Error::Invalid`] when the count differs from the mesh's vertex count.
    pub fn set_positions(&mut self, positions: Vec<Vec3>) -> Result<()> {
        if positions.len() != self.positions.len() {
            return Err(Error::invalid(
                "set positions",
                format!(
                    "{} positions given for a mesh of {} vertices",
                    positions.len(),
                    self.positions.len()
                ),
                "pass one position per vertex of the mesh",
            ));
        }
        self.positions = positions;
        self.normals = None;
        Ok(())
    }

    /// A copy of this mesh's topology with other positions (same count).
    ///
    /// # Errors
    /// As [`Mesh::set_positions`].
    pub fn with_positions(&self, positions: Vec<Vec3>) -> Result<Mesh> {
        let mut m = Mesh {
            positions: Vec::new(),
            triangles: self.triangles.clone(),
            polygons: self.polygons.clone(),
            normals: None,
            groups: self.groups.clone(),
        };
        m.positions = vec![Vec3::zeros(); self.positions.len()];
        m.set_positions(positions)?;
        Ok(m)
    }

    /// Applies an affine transform to every vertex (and loaded normal).
    pub fn transform(&mut self, m: &Mat4) {
        for p in &mut self.positions {
            *p = transform_point(m, p);
        }
        // Normals transform by the inverse transpose; for the rigid and uniformly scaled
        // transforms used here the linear part, renormalized, is the same thing.
        let fix = |n: &mut Vec3| {
            let t = transform_vector(m, n);
            *n = t.try_normalize(0.0).unwrap_or(t);
        };
        match &mut self.normals {
            Some(Normals::PerVertex(v)) => v.iter_mut().for_each(fix),
            Some(Normals::PerCorner { values, .. }) => values.iter_mut().for_each(fix),
            None => {}
        }
    }

    /// The faces to write to a polygon format: the kept polygons, or the triangles.
    pub fn export_faces(&self) -> Polygons {
        match &self.polygons {
            Some(p) => p.clone(),
            None => {
                let mut p = Polygons::new();
                for t in &self.triangles {
                    p.push(t);
                }
                p
            }
        }
    }
}

#[cfg(test)]
pub(crate) mod fixtures {
    //! Named meshes for tests.
    use super::*;

    /// The unit cube [0,1]^3 as 6 outward quads (8 vertices).
    pub fn cube() -> Mesh {
        let p = |x: f64, y: f64, z: f64| Vec3::new(x, y, z);
        let positions = vec![
            p(0., 0., 0.),
            p(1., 0., 0.),
            p(1., 1., 0.),
            p(0., 1., 0.),
            p(0., 0., 1.),
            p(1., 0., 1.),
            p(1., 1., 1.),
            p(0., 1., 1.),
        ];
        let mut polys = Polygons::new();
        for f in [
            [0, 3, 2, 1],
            [4, 5, 6, 7],
            [0, 1, 5, 4],
            [2, 3, 7, 6],
            [1, 2, 6, 5],
            [0, 4, 7, 3],
        ] {
            polys.push(&f);
        }
        Mesh::from_polygons(positions, polys)
    }

    /// A regular-ish tetrahedron (4 vertices, 4 outward triangles).
    pub fn tetra() -> Mesh {
        Mesh::from_triangles(
            vec![
                Vec3::new(0., 0., 0.),
                Vec3::new(1., 0., 0.),
                Vec3::new(0., 1., 0.),
                Vec3::new(0., 0., 1.),
            ],
            vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
        )
    }
}

#[cfg(test)]
mod tests {
    use super::fixtures::*;
    use super::*;

    #[test]
    fn cube_triangulates_to_twelve() {
        let c = cube();
        assert_eq!(c.triangle_count(), 12);
        assert_eq!(c.face_count(), 6);
        assert_eq!(c.export_faces().face(1), &[4, 5, 6, 7]);
        assert_eq!(c.bounds().extent(), Vec3::new(1., 1., 1.));
    }

    #[test]
    fn set_positions_checks_count_and_drops_normals() {
        let mut t = tetra();
        t.normals = Some(Normals::PerVertex(vec![Vec3::x(); 4]));
        assert!(t.set_positions(vec![Vec3::zeros(); 3]).is_err());
        t.set_positions(vec![Vec3::zeros(); 4]).unwrap();
        assert!(t.normals.is_none());
    }
}
