//! The primitives of the body's field: round cones and ellipsoids, and the smooth minimum
//! that joins them.

use crate::geom::{Aabb, Mat3, Real, Vec3};

/// One primitive of the union.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Prim {
    /// A cone with spherical caps: radius `ra` at `a`, `rb` at `b`.
    RoundCone {
        /// First end.
        a: Vec3,
        /// Second end.
        b: Vec3,
        /// Radius at `a`.
        ra: Real,
        /// Radius at `b`.
        rb: Real,
    },
    /// An ellipsoid: `frame` rows are its unit axes, `radii` the semi-axes along them.
    Ellipsoid {
        /// Centre.
        c: Vec3,
        /// World-to-local rotation (rows: the local axes in world coordinates).
        frame: Mat3,
        /// Semi-axes.
        radii: Vec3,
    },
}

impl Prim {
    /// Signed distance (exact for round cones, the usual first-order estimate for ellipsoids).
    #[inline]
    pub fn distance(&self, p: &Vec3) -> Real {
        match *self {
            Prim::RoundCone { a, b, ra, rb } => round_cone(p, &a, &b, ra, rb),
            Prim::Ellipsoid { c, frame, radii } => {
                let q = frame * (p - c);
                let k0 = q.component_div(&radii).norm();
                let k1 = q.component_div(&radii.component_mul(&radii)).norm();
                if k1 <= 1e-300 {
                    -radii.min()
                } else {
                    k0 * (k0 - 1.0) / k1
                }
            }
        }
    }

    /// A box holding the primitive.
    pub fn bounds(&self) -> Aabb {
        match *self {
            Prim::RoundCone { a, b, ra, rb } => {
                let mut bx = Aabb::empty();
                bx.grow(&(a - Vec3::repeat(ra)));
                bx.grow(&(a + Vec3::repeat(ra)));
                bx.grow(&(b - Vec3::repeat(rb)));
                bx.grow(&(b + Vec3::repeat(rb)));
                bx
            }
            Prim::Ellipsoid { c, frame, radii } => {
                // Half-extent along world axis i: |R^T e_i| scaled per local axis.
                let mut e = Vec3::zeros();
                for i in 0..3 {
                    e[i] = (0..3)
                        .map(|k| (frame[(k, i)] * radii[k]).powi(2))
                        .sum::<Real>()
                        .sqrt();
                }
                Aabb {
                    min: c - e,
                    max: c + e,
                }
            }
        }
    }
}

/// Exact signed distance to a round cone (I. Quilez's closed form).
fn round_cone(p: &Vec3, a: &Vec3, b: &Vec3, r1: Real, r2: Real) -> Real {
    let ba = b - a;
    let l2 = ba.norm_squared();
    let rr = r1 - r2;
    let a2 = l2 - rr * rr;
    let il2 = 1.0 / l2;
    let pa = p - a;
    let y = pa.dot(&ba);
    let z = y - l2;
    let x2 = (pa * l2 - ba * y).norm_squared();
    let y2 = y * y * l2;
    let z2 = z * z * l2;
    let k = rr.signum() * rr * rr * x2;
    if z.signum() * a2 * z2 > k {
        return (x2 + z2).sqrt() * il2 - r2;
    }
    if y.signum() * a2 * y2 < k {
        return (x2 + y2).sqrt() * il2 - r1;
    }
    ((x2 * a2 * il2).sqrt() + y * rr) * il2 - r1
}

/// Polynomial smooth minimum with blend radius `k`.
#[inline]
pub fn smin(a: Real, b: Real, k: Real) -> Real {
    let h = (k - (a - b).abs()).max(0.0) / k;
    a.min(b) - h * h * k * 0.25
}

/// An ellipsoid elongated along `dir` (radii: across, along, across), scaled across by `bulge`.
pub(super) fn along(c: Vec3, dir: Vec3, radii: Vec3, bulge: Real) -> Prim {
    let helper = if dir.x.abs() < 0.9 {
        Vec3::x()
    } else {
        Vec3::z()
    };
    let u = dir.cross(&helper).normalize();
    let w = dir.cross(&u);
    Prim::Ellipsoid {
        c,
        frame: Mat3::from_rows(&[u.transpose(), dir.transpose(), w.transpose()]),
        radii: Vec3::new(radii.x * bulge, radii.y, radii.z * bulge),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn primitives_measure_distance() {
        let c = Prim::RoundCone {
            a: Vec3::zeros(),
            b: Vec3::new(0.0, 1.0, 0.0),
            ra: 0.2,
            rb: 0.1,
        };
        assert!((c.distance(&Vec3::new(0.0, -0.5, 0.0)) - 0.3).abs() < 1e-12);
        assert!((c.distance(&Vec3::new(0.0, 1.5, 0.0)) - 0.4).abs() < 1e-12);
        assert!(c.distance(&Vec3::new(0.0, 0.5, 0.0)) < 0.0);
        let e = Prim::Ellipsoid {
            c: Vec3::zeros(),
            frame: Mat3::identity(),
            radii: Vec3::new(1.0, 2.0, 3.0),
        };
        assert!(e.distance(&Vec3::new(1.0, 0.0, 0.0)).abs() < 1e-12);
        assert!(e.distance(&Vec3::new(0.0, 0.0, 3.5)) > 0.4);
        assert!(smin(0.0, 0.0, 0.1) < 0.0);
        assert_eq!(smin(0.0, 1.0, 0.1), 0.0);
    }
}
