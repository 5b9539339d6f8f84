//! Geometry aliases and tolerances shared by every module.
//!
//! Everything numeric in populace is `f64`: the thesis's data matrix B, the fitting energies and
//! the skinning all run in double precision so round trips hold to 1e-6 m. Rendering converts to
//! `f32` at its own boundary.

use nalgebra as na;

/// Scalar type of all geometry.
pub type Real = f64;
/// A 3-vector (position, direction, displacement).
pub type Vec3 = na::Vector3<Real>;
/// A 4-vector (homogeneous coordinates, quaternion components).
pub type Vec4 = na::Vector4<Real>;
/// A 3x3 matrix (rotations, scales, covariance of small point sets).
pub type Mat3 = na::Matrix3<Real>;
/// A 4x4 affine transform in column-vector convention (`p' = M * p`).
pub type Mat4 = na::Matrix4<Real>;
/// A unit quaternion.
pub type Quat = na::UnitQuaternion<Real>;

/// Distances below this (metres) are treated as zero: degenerate edges, coincident points.
pub const LENGTH_EPS: Real = 1e-12;
/// Areas below this (square metres) mark a degenerate triangle.
pub const AREA_EPS: Real = 1e-16;

/// Transforms a point by an affine 4x4 matrix.
#[inline]
pub fn transform_point(m: &Mat4, p: &Vec3) -> Vec3 {
    Vec3::new(
        m[(0, 0)] * p.x + m[(0, 1)] * p.y + m[(0, 2)] * p.z + m[(0, 3)],
        m[(1, 0)] * p.x + m[(1, 1)] * p.y + m[(1, 2)] * p.z + m[(1, 3)],
        m[(2, 0)] * p.x + m[(2, 1)] * p.y + m[(2, 2)] * p.z + m[(2, 3)],
    )
}

/// Transforms a direction (no translation) by an affine 4x4 matrix.
#[inline]
pub fn transform_vector(m: &Mat4, v: &Vec3) -> Vec3 {
    m.fixed_view::<3, 3>(0, 0) * v
}

/// The translation part of an affine matrix.
#[inline]
pub fn translation_of(m: &Mat4) -> Vec3 {
    Vec3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)])
}

/// Index of the point of `points` nearest to `p` (a linear scan; `None` when empty).
pub fn nearest_index(points: &[Vec3], p: &Vec3) -> Option<usize> {
    points
        .iter()
        .enumerate()
        .min_by(|a, b| {
            (a.1 - p)
                .norm_squared()
                .total_cmp(&(b.1 - p).norm_squared())
        })
        .map(|(i, _)| i)
}

/// An axis-aligned bounding box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    /// Smallest corner.
    pub min: Vec3,
    /// Largest corner.
    pub max: Vec3,
}

impl Aabb {
    /// The empty box (min = +inf, max = -inf); growing it by any point makes it valid.
    pub fn empty() -> Self {
        Aabb {
            min: Vec3::repeat(Real::INFINITY),
            max: Vec3::repeat(Real::NEG_INFINITY),
        }
    }

    /// The smallest box holding all `points` (empty if there are none).
    pub fn from_points<'a>(points: impl IntoIterator<Item = &'a Vec3>) -> Self {
        let mut b = Aabb::empty();
        for p in points {
            b.grow(p);
        }
        b
    }

    /// Extends the box to hold `p`.
    #[inline]
    pub fn grow(&mut self, p: &Vec3) {
        self.min = self.min.inf(p);
        self.max = self.max.sup(p);
    }

    /// True when no point was ever added.
    pub fn is_empty(&self) -> bool {
        self.min.x > self.max.x
    }

    /// Size along each axis.
    pub fn extent(&self) -> Vec3 {
        if self.is_empty() {
            Vec3::zeros()
        } else {
            self.max - self.min
        }
    }

    /// Centre of the box.
    pub fn center(&self) -> Vec3 {
        (self.min + self.max) * 0.5
    }

    /// Length of the diagonal.
    pub fn diagonal(&self) -> Real {
        self.extent().norm()
    }
}

/// The rotation matrix of the thesis's eq. 3.18, `R_x(θx) R_y(θy) R_z(θz)`.
pub fn euler_xyz(theta_x: Real, theta_y: Real, theta_z: Real) -> Mat3 {
    let (sx, cx) = theta_x.sin_cos();
    let (sy, cy) = theta_y.sin_cos();
    let (sz, cz) = theta_z.sin_cos();
    Mat3::new(
        cy * cz,
        -cy * sz,
        sy,
        sx * sy * cz + cx * sz,
        -sx * sy * sz + cx * cz,
        -sx * cy,
        -cx * sy * cz + sx * sz,
        cx * sy * sz + sx * cz,
        cx * cy,
    )
}

/// The thesis's bone scaling (eq. 3.15) as a matrix: stretch by `s` along the unit direction `d`,
/// leaving the plane orthogonal to `d` untouched: `I + (s - 1) d d^T`.
pub fn stretch_along(d: &Vec3, s: Real) -> Mat3 {
    Mat3::identity() + d * d.transpose() * (s - 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn euler_matches_product_of_axis_rotations() {
        let (a, b, c) = (0.3, -0.7, 1.1);
        let rx = na::Rotation3::from_axis_angle(&Vec3::x_axis(), a);
        let ry = na::Rotation3::from_axis_angle(&Vec3::y_axis(), b);
        let rz = na::Rotation3::from_axis_angle(&Vec3::z_axis(), c);
        let expect = (rx * ry * rz).into_inner();
        assert_relative_eq!(euler_xyz(a, b, c), expect, epsilon = 1e-12);
    }

    #[test]
    fn stretch_scales_only_along_direction() {
        let d = Vec3::new(1.0, 2.0, 2.0) / 3.0;
        let m = stretch_along(&d, 1.5);
        assert_relative_eq!(m * d, d * 1.5, epsilon = 1e-12);
        let ortho = Vec3::new(2.0, -1.0, 0.0);
        assert_relative_eq!(m * ortho, ortho, epsilon = 1e-12);
    }

    #[test]
    fn aabb_of_points() {
        let pts = [Vec3::new(1.0, -2.0, 0.5), Vec3::new(-1.0, 3.0, 0.0)];
        let b = Aabb::from_points(&pts);
        assert_eq!(b.min, Vec3::new(-1.0, -2.0, 0.0));
        assert_eq!(b.max, Vec3::new(1.0, 3.0, 0.5));
        assert!(Aabb::empty().is_empty());
    }
}
