//! Face and vertex normals.

use super::Mesh;
use crate::geom::{Real, Vec3};

/// Area of the triangle `a b c`.
#[inline]
pub fn triangle_area(a: &Vec3, b: &Vec3, c: &Vec3) -> Real {
    0.5 * (b - a).cross(&(c - a)).norm()
}

/// Unit normal of the triangle `a b c` (counter-clockwise), or zero when degenerate.
#[inline]
pub fn face_normal(a: &Vec3, b: &Vec3, c: &Vec3) -> Vec3 {
    let n = (b - a).cross(&(c - a));
    n.try_normalize(0.0).unwrap_or_else(Vec3::zeros)
}

/// Area-weighted unit vertex normals of `positions` over `triangles` (zero for vertices in no
/// non-degenerate triangle; triangles naming a vertex out of range are skipped).
///
/// # Performance
/// O(V + F), one pass over the triangles.
pub fn vertex_normals(positions: &[Vec3], triangles: &[[u32; 3]]) -> Vec<Vec3> {
    let mut n = vec![Vec3::zeros(); positions.len()];
    for t in triangles {
        let [a, b, c] = t.map(|i| i as usize);
        if a >= n.len() || b >= n.len() || c >= n.len() {
            continue;
        }
        // The unnormalized cross product is twice the area times the unit normal.
        let w = (positions[b] - positions[a]).cross(&(positions[c] - positions[a]));
        n[a] += w;
        n[b] += w;
        n[c] += w;
    }
    for v in &mut n {
        *v = v.try_normalize(0.0).unwrap_or_else(Vec3::zeros);
    }
    n
}

impl Mesh {
    /// Area-weighted vertex normals computed from the current positions (unit length; zero for
    /// vertices in no non-degenerate triangle).
    ///
    /// # Performance
    /// O(V + F), one pass over the triangles.
    pub fn vertex_normals(&self) -> Vec<Vec3> {
        vertex_normals(&self.positions, &self.triangles)
    }

    /// Unit normal of every triangle (zero for degenerate ones).
    pub fn face_normals(&self) -> Vec<Vec3> {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| &self.positions[i as usize]);
                face_normal(a, b, c)
            })
            .collect()
    }

    /// Total surface area.
    pub fn area(&self) -> Real {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| &self.positions[i as usize]);
                triangle_area(a, b, c)
            })
            .sum()
    }

    /// Signed enclosed volume (positive for a closed, outward-oriented surface).
    pub fn signed_volume(&self) -> Real {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| &self.positions[i as usize]);
                a.dot(&b.cross(c)) / 6.0
            })
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use crate::mesh::fixtures::{cube, tetra};
    use approx::assert_relative_eq;

    #[test]
    fn cube_area_volume_normals() {
        let c = cube();
        assert_relative_eq!(c.area(), 6.0, epsilon = 1e-12);
        assert_relative_eq!(c.signed_volume(), 1.0, epsilon = 1e-12);
        let n = c.vertex_normals();
        // Corner 6 = (1,1,1): its normal points out along the diagonal.
        assert!(n[6].x > 0.3 && n[6].y > 0.3 && n[6].z > 0.3);
        assert_relative_eq!(n[6].norm(), 1.0, epsilon = 1e-12);
    }

    #[test]
    fn tetra_volume() {
        assert_relative_eq!(tetra().signed_volume(), 1.0 / 6.0, epsilon = 1e-12);
    }
}
