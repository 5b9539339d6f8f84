//! The first step of skeleton fitting: a similarity transform (rotation, uniform scale,
//! translation) of the reference's landmarks onto the example's (weighted Umeyama 1991), so
//! examples that are turned, offset or of another size still fit.

use crate::geom::{Mat3, Mat4, Real, Vec3};

/// `x' = scale * rotation * x + translation`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Similarity {
    /// Uniform scale.
    pub scale: Real,
    /// Proper rotation.
    pub rotation: Mat3,
    /// Translation.
    pub translation: Vec3,
}

impl Default for Similarity {
    fn default() -> Self {
        Similarity {
            scale: 1.0,
            rotation: Mat3::identity(),
            translation: Vec3::zeros(),
        }
    }
}

impl Similarity {
    /// Applies the transform to a point.
    pub fn apply(&self, p: &Vec3) -> Vec3 {
        self.rotation * p * self.scale + self.translation
    }

    /// The rigid part only (`rotation * x + translation`), inverted: maps the example's frame
    /// into the reference's, leaving size alone.
    pub fn rigid_inverse(&self, p: &Vec3) -> Vec3 {
        self.rotation.transpose() * (p - self.translation)
    }

    /// As a 4x4 matrix.
    pub fn matrix(&self) -> Mat4 {
        let mut m = Mat4::identity();
        m.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(self.rotation * self.scale));
        m.fixed_view_mut::<3, 1>(0, 3).copy_from(&self.translation);
        m
    }

    /// Rotation angle about +Y implied by the rotation (the "turned about Y" of an example), in degrees.
    pub fn yaw_degrees(&self) -> Real {
        let f = self.rotation * Vec3::z();
        f.x.atan2(f.z).to_degrees()
    }
}

/// The weighted least-squares similarity mapping `src[i]` onto `dst[i]` (never a reflection).
/// `None` with fewer than 3 pairs or when the points are degenerate (collinear).
pub fn fit(src: &[Vec3], dst: &[Vec3], weights: &[Real]) -> Option<Similarity> {
    let n = src.len().min(dst.len());
    if n < 3 {
        return None;
    }
    let w = |i: usize| weights.get(i).copied().unwrap_or(1.0).max(0.0);
    let wsum: Real = (0..n).map(w).sum();
    if wsum <= 0.0 {
        return None;
    }
    let ms: Vec3 = (0..n).map(|i| src[i] * w(i)).sum::<Vec3>() / wsum;
    let md: Vec3 = (0..n).map(|i| dst[i] * w(i)).sum::<Vec3>() / wsum;
    let mut cov = Mat3::zeros();
    let mut var_s = 0.0;
    for i in 0..n {
        let (a, b) = (src[i] - ms, dst[i] - md);
        cov += b * a.transpose() * w(i);
        var_s += a.norm_squared() * w(i);
    }
    if var_s <= 1e-18 {
        return None;
    }
    let svd = cov.svd(true, true);
    let (u, vt) = (svd.u?, svd.v_t?);
    let mut s = Mat3::identity();
    if (u * vt).determinant() < 0.0 {
        s[(2, 2)] = -1.0;
    }
    let rotation = u * s * vt;
    let sv = svd.singular_values;
    let trace = sv[0] * s[(0, 0)] + sv[1] * s[(1, 1)] + sv[2] * s[(2, 2)];
    if sv[1] <= 1e-12 * sv[0].max(1e-300) {
        return None;
    }
    let scale = trace / var_s;
    Some(Similarity {
        scale,
        rotation,
        translation: md - rotation * ms * scale,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn recovers_a_known_similarity() {
        let src: Vec<Vec3> = (0..8)
            .map(|i| Vec3::new((i as f64).sin(), (i as f64 * 0.7).cos(), i as f64 * 0.1))
            .collect();
        let truth = Similarity {
            scale: 1.3,
            rotation: *crate::geom::Quat::from_euler_angles(0.1, 0.8, -0.2)
                .to_rotation_matrix()
                .matrix(),
            translation: Vec3::new(0.5, -1.0, 2.0),
        };
        let dst: Vec<Vec3> = src.iter().map(|p| truth.apply(p)).collect();
        let s = fit(&src, &dst, &[]).unwrap();
        assert_relative_eq!(s.scale, 1.3, epsilon = 1e-9);
        assert_relative_eq!(s.rotation, truth.rotation, epsilon = 1e-9);
        assert_relative_eq!(s.translation, truth.translation, epsilon = 1e-9);
        assert_relative_eq!(s.rigid_inverse(&dst[3]), src[3] * 1.3, epsilon = 1e-9);
        assert!(fit(&src[..2], &dst[..2], &[]).is_none());
    }

    #[test]
    fn yaw_of_a_turn_about_y() {
        let s = Similarity {
            rotation: *crate::geom::Quat::from_axis_angle(&Vec3::y_axis(), 0.5)
                .to_rotation_matrix()
                .matrix(),
            ..Default::default()
        };
        assert_relative_eq!(s.yaw_degrees(), 0.5f64.to_degrees(), epsilon = 1e-9);
    }
}
