//! Shading normals with a crease angle ("auto smooth"): a corner's normal averages only the
//! faces around its vertex that bend less than the crease angle from its own face, so a
//! cube keeps sharp edges while a body shades smooth.

use crate::geom::{Real, Vec3};
use rayon::prelude::*;

/// Face and vertex normals of a mesh, and what is needed for per-corner normals.
pub(crate) struct ShadingNormals {
    /// Unit normal per triangle (zero when degenerate or out of range).
    face: Vec<Vec3>,
    /// Area-weighted (unnormalized) normal per triangle.
    weighted: Vec<Vec3>,
    /// Area-weighted unit normal per vertex.
    vertex: Vec<Vec3>,
    /// Vertices no two of whose faces bend more than the crease angle: every corner there
    /// averages all the faces, which is `vertex`.
    smooth: Vec<bool>,
    /// Triangles around each vertex (compressed rows), for the vertices that are not smooth.
    offsets: Vec<u32>,
    incident: Vec<u32>,
    cos_crease: Real,
}

impl ShadingNormals {
    pub fn new(positions: &[Vec3], triangles: &[[u32; 3]], crease: Real) -> Self {
        let n = positions.len();
        let valid = |t: &[u32; 3]| t.iter().all(|&i| (i as usize) < n);
        let weighted: Vec<Vec3> = triangles
            .par_iter()
            .with_min_len(4096)
            .map(|t| {
                if !valid(t) {
                    return Vec3::zeros();
                }
                let [a, b, c] = t.map(|i| positions[i as usize]);
                let w = (b - a).cross(&(c - a));
                if w.iter().all(|x| x.is_finite()) {
                    w
                } else {
                    Vec3::zeros()
                }
            })
            .collect();
        let face: Vec<Vec3> = weighted
            .par_iter()
            .with_min_len(4096)
            .map(|w| w.try_normalize(0.0).unwrap_or_else(Vec3::zeros))
            .collect();
        let mut vertex = vec![Vec3::zeros(); n];
        let mut offsets = vec![0u32; n + 1];
        for (t, w) in triangles.iter().zip(&weighted) {
            if valid(t) {
                for &i in t {
                    vertex[i as usize] += w;
                    offsets[i as usize + 1] += 1;
                }
            }
        }
        for i in 0..n {
            offsets[i + 1] += offsets[i];
        }
        let mut next = offsets.clone();
        let mut incident = vec![0u32; offsets[n] as usize];
        for (k, t) in triangles.iter().enumerate() {
            if valid(t) {
                for &i in t {
                    let slot = &mut next[i as usize];
                    incident[*slot as usize] = k as u32;
                    *slot += 1;
                }
            }
        }
        vertex
            .par_iter_mut()
            .with_min_len(4096)
            .for_each(|v| *v = v.try_normalize(0.0).unwrap_or_else(Vec3::zeros));
        let cos_crease = crease.cos();
        let cos_half = (crease * 0.5).cos();
        let smooth: Vec<bool> = (0..n)
            .into_par_iter()
            .with_min_len(1024)
            .map(|v| {
                let faces = incident[offsets[v] as usize..offsets[v + 1] as usize]
                    .iter()
                    .map(|&t| face[t as usize])
                    .filter(|f| *f != Vec3::zeros());
                // Within half the crease of the vertex normal: any two faces are within the
                // crease. Otherwise test the pairs: smooth when no two faces bend more.
                if faces.clone().all(|f| vertex[v].dot(&f) >= cos_half) {
                    return true;
                }
                let fs: Vec<Vec3> = faces.collect();
                fs.iter()
                    .enumerate()
                    .all(|(i, a)| fs[i + 1..].iter().all(|b| a.dot(b) >= cos_crease))
            })
            .collect();
        ShadingNormals {
            face,
            weighted,
            vertex,
            smooth,
            offsets,
            incident,
            cos_crease,
        }
    }

    /// The unit normal of triangle `t`.
    pub fn face(&self, t: usize) -> Vec3 {
        self.face[t]
    }

    /// The vertex normal of `v` when it is smooth (the same in all its triangles).
    #[inline]
    pub fn smooth_normal(&self, v: usize) -> Option<Vec3> {
        self.smooth[v].then(|| self.vertex[v])
    }

    /// The shading normal of vertex `v` in triangle `t`.
    pub fn corner(&self, t: usize, v: usize) -> Vec3 {
        let f = self.face[t];
        if self.smooth[v] {
            return self.vertex[v];
        }
        let mut acc = Vec3::zeros();
        for &o in &self.incident[self.offsets[v] as usize..self.offsets[v + 1] as usize] {
            if self.face[o as usize].dot(&f) >= self.cos_crease {
                acc += self.weighted[o as usize];
            }
        }
        acc.try_normalize(0.0).unwrap_or(f)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::fixtures::cube;
    use approx::assert_relative_eq;

    #[test]
    fn a_cube_keeps_its_faces_and_a_gentle_fold_smooths() {
        let c = cube();
        let n = ShadingNormals::new(&c.positions, &c.triangles, 40f64.to_radians());
        for (t, tri) in c.triangles.iter().enumerate() {
            for &v in tri {
                assert_relative_eq!(n.corner(t, v as usize), n.face(t), epsilon = 1e-12);
            }
        }
        // Two triangles folded by 20°: the shared corners average both faces.
        let a = 10f64.to_radians();
        let pos = vec![
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(-a.cos(), 0.5, a.sin()),
            Vec3::new(a.cos(), 0.5, a.sin()),
        ];
        let tris = [[0, 1, 2], [1, 0, 3]];
        let n = ShadingNormals::new(&pos, &tris, 40f64.to_radians());
        let shared = n.corner(0, 0);
        assert_relative_eq!(shared, n.corner(1, 0), epsilon = 1e-12);
        assert!(shared.dot(&n.face(0)) < 0.9999);
    }
}
