//! Exact closest point on one triangle or segment, and the ray-triangle test.

use crate::geom::{Real, Vec3};

/// A triangle counts as degenerate (a sliver, a segment or a point) when the sine of its angle at
/// the first corner is below `1e-7`, i.e. `|ab x ac|^2 <= SLIVER * |ab|^2 |ac|^2`. Its closest
/// point is then taken on its edges, which is off by at most `1e-7` of its longest edge.
pub const SLIVER: Real = 1e-14;

/// Barycentric tolerance of [`ray_triangle`], so a ray through a shared edge hits one of the
/// two triangles despite rounding.
const RAY_BARY_EPS: Real = 1e-10;

/// `n / d` clamped to `[0, 1]`, and 0 when `d` is not positive (a zero-length edge).
#[inline(always)]
fn ratio(n: Real, d: Real) -> Real {
    if d > 0.0 {
        (n / d).clamp(0.0, 1.0)
    } else {
        0.0
    }
}

/// The closest point on the segment `a b` to `p`, and its parameter `t` (`point = a + t (b - a)`).
/// A zero-length segment gives `a` and `t = 0`.
#[inline]
pub fn closest_on_segment(p: &Vec3, a: &Vec3, b: &Vec3) -> (Vec3, Real) {
    let ab = b - a;
    let t = ratio(ab.dot(&(p - a)), ab.norm_squared());
    (a + ab * t, t)
}

/// The closest point on the triangle `a b c` to `p` and its barycentric coordinates
/// `[wa, wb, wc]` (non-negative, summing to 1, `point = wa a + wb b + wc c`).
///
/// Exact in every Voronoi region (face, the three edges, the three corners): the region tests
/// of Ericson, *Real-Time Collision Detection* 5.1.5, with every division guarded. Degenerate
/// triangles (see [`SLIVER`]: zero-length edges, collinear or coincident corners) never divide
/// by zero: their closest point is the closest point on their three edges.
///
/// # Performance
/// About 60 flops and no square root.
#[inline]
pub fn closest_on_triangle(p: &Vec3, a: &Vec3, b: &Vec3, c: &Vec3) -> (Vec3, [Real; 3]) {
    if is_degenerate(a, b, c) {
        closest_on_edges(p, a, b, c)
    } else {
        closest_on_proper_triangle(p, a, b, c)
    }
}

/// [`closest_on_triangle`] for a triangle known not to be degenerate (the tree keeps that flag
/// per triangle, so its inner loop skips the test): Ericson's edge-region tests assume edges
/// of non-zero length.
#[inline]
pub(super) fn closest_on_proper_triangle(
    p: &Vec3,
    a: &Vec3,
    b: &Vec3,
    c: &Vec3,
) -> (Vec3, [Real; 3]) {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(&ap);
    let d2 = ac.dot(&ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return (*a, [1.0, 0.0, 0.0]);
    }
    let bp = p - b;
    let d3 = ab.dot(&bp);
    let d4 = ac.dot(&bp);
    if d3 >= 0.0 && d4 <= d3 {
        return (*b, [0.0, 1.0, 0.0]);
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = ratio(d1, d1 - d3);
        return (a + ab * v, [1.0 - v, v, 0.0]);
    }
    let cp = p - c;
    let d5 = ab.dot(&cp);
    let d6 = ac.dot(&cp);
    if d6 >= 0.0 && d5 <= d6 {
        return (*c, [0.0, 0.0, 1.0]);
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = ratio(d2, d2 - d6);
        return (a + ac * w, [1.0 - w, 0.0, w]);
    }
    let va = d3 * d6 - d5 * d4;
    let e = d4 - d3;
    let f = d5 - d6;
    if va <= 0.0 && e >= 0.0 && f >= 0.0 {
        let w = ratio(e, e + f);
        return (b + (c - b) * w, [0.0, 1.0 - w, w]);
    }
    // va + vb + vc = |ab x ac|^2: the face region only exists for a proper triangle; rounding
    // in a sliver can land here with meaningless signs, so those go to the edges.
    let sum = va + vb + vc;
    if va >= 0.0 && vb >= 0.0 && vc >= 0.0 && sum > SLIVER * ab.norm_squared() * ac.norm_squared() {
        let v = vb / sum;
        let w = vc / sum;
        return (a + ab * v + ac * w, [1.0 - v - w, v, w]);
    }
    closest_on_edges(p, a, b, c)
}

/// The closest point on the three edges of `a b c` (the exact answer for a degenerate triangle).
#[inline(never)]
pub(super) fn closest_on_edges(p: &Vec3, a: &Vec3, b: &Vec3, c: &Vec3) -> (Vec3, [Real; 3]) {
    let (qab, tab) = closest_on_segment(p, a, b);
    let (qbc, tbc) = closest_on_segment(p, b, c);
    let (qca, tca) = closest_on_segment(p, c, a);
    let dab = (p - qab).norm_squared();
    let dbc = (p - qbc).norm_squared();
    let dca = (p - qca).norm_squared();
    if dab <= dbc && dab <= dca {
        (qab, [1.0 - tab, tab, 0.0])
    } else if dbc <= dca {
        (qbc, [0.0, 1.0 - tbc, tbc])
    } else {
        (qca, [tca, 0.0, 1.0 - tca])
    }
}

/// Whether `a b c` is degenerate in the sense of [`SLIVER`].
#[inline]
pub fn is_degenerate(a: &Vec3, b: &Vec3, c: &Vec3) -> bool {
    let ab = b - a;
    let ac = c - a;
    let n2 = ab.cross(&ac).norm_squared();
    n2.is_nan() || n2 <= SLIVER * ab.norm_squared() * ac.norm_squared()
}

/// Where the ray `origin + t dir` crosses the triangle `a b c` (either side): `(t, [wa, wb, wc])`,
/// for any sign of `t`; `None` when it misses, runs parallel to the plane, or the triangle is
/// degenerate. Möller-Trumbore, with a `1e-10` barycentric tolerance so that a ray through an
/// edge shared by two triangles is not lost between them.
#[inline]
pub fn ray_triangle(
    origin: &Vec3,
    dir: &Vec3,
    a: &Vec3,
    b: &Vec3,
    c: &Vec3,
) -> Option<(Real, [Real; 3])> {
    let e1 = b - a;
    let e2 = c - a;
    let pvec = dir.cross(&e2);
    let det = e1.dot(&pvec);
    // det = -dir . (e1 x e2): compare it with the sizes involved, not with an absolute epsilon.
    let scale = dir.norm_squared() * e1.cross(&e2).norm_squared();
    let det2 = det * det;
    if det2.is_nan() || det2 <= SLIVER * scale || is_degenerate(a, b, c) {
        return None;
    }
    let inv = 1.0 / det;
    let tvec = origin - a;
    let u = tvec.dot(&pvec) * inv;
    if !(-RAY_BARY_EPS..=1.0 + RAY_BARY_EPS).contains(&u) {
        return None;
    }
    let qvec = tvec.cross(&e1);
    let v = dir.dot(&qvec) * inv;
    if v < -RAY_BARY_EPS || u + v > 1.0 + RAY_BARY_EPS {
        return None;
    }
    let t = e2.dot(&qvec) * inv;
    Some((t, [1.0 - u - v, u, v]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// An independent oracle: project onto the plane; inside (by signed areas) keep it, else the
    /// best of the three segments.
    fn oracle(p: &Vec3, a: &Vec3, b: &Vec3, c: &Vec3) -> Real {
        let n = (b - a).cross(&(c - a));
        let mut best = Real::INFINITY;
        if n.norm_squared() > 1e-20 {
            let n = n.normalize();
            let q = p - n * n.dot(&(p - a));
            let s1 = (b - a).cross(&(q - a)).dot(&n);
            let s2 = (c - b).cross(&(q - b)).dot(&n);
            let s3 = (a - c).cross(&(q - c)).dot(&n);
            if s1 >= 0.0 && s2 >= 0.0 && s3 >= 0.0 {
                best = (p - q).norm_squared();
            }
        }
        for (u, v) in [(a, b), (b, c), (c, a)] {
            best = best.min((p - closest_on_segment(p, u, v).0).norm_squared());
        }
        best
    }

    fn rand_vec(rng: &mut ChaCha8Rng, s: Real) -> Vec3 {
        Vec3::new(
            rng.random_range(-s..s),
            rng.random_range(-s..s),
            rng.random_range(-s..s),
        )
    }

    fn check(p: &Vec3, a: &Vec3, b: &Vec3, c: &Vec3) {
        let (q, w) = closest_on_triangle(p, a, b, c);
        assert!(
            w.iter().all(|x| (-1e-12..=1.0 + 1e-12).contains(x)),
            "{w:?}"
        );
        assert_relative_eq!(w[0] + w[1] + w[2], 1.0, epsilon = 1e-12);
        assert_relative_eq!(q, a * w[0] + b * w[1] + c * w[2], epsilon = 1e-9);
        let got = (p - q).norm_squared();
        let want = oracle(p, a, b, c);
        assert!(
            (got - want).abs() <= 1e-9 * (1.0 + want),
            "p {p:?} tri {a:?} {b:?} {c:?}: got {got}, want {want}"
        );
    }

    #[test]
    fn matches_oracle_in_every_region() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for _ in 0..20_000 {
            let (a, b, c) = (
                rand_vec(&mut rng, 1.0),
                rand_vec(&mut rng, 1.0),
                rand_vec(&mut rng, 1.0),
            );
            check(&rand_vec(&mut rng, 3.0), &a, &b, &c);
        }
    }

    #[test]
    fn regions_give_expected_coordinates() {
        let (a, b, c) = (Vec3::zeros(), Vec3::x(), Vec3::y());
        let (q, w) = closest_on_triangle(&Vec3::new(0.25, 0.25, 2.0), &a, &b, &c);
        assert_relative_eq!(q, Vec3::new(0.25, 0.25, 0.0));
        assert_relative_eq!(w[1], 0.25);
        assert_eq!(
            closest_on_triangle(&Vec3::new(-1.0, -1.0, 0.0), &a, &b, &c).1,
            [1.0, 0.0, 0.0]
        );
        assert_eq!(
            closest_on_triangle(&Vec3::new(3.0, -1.0, 1.0), &a, &b, &c).1,
            [0.0, 1.0, 0.0]
        );
        assert_eq!(
            closest_on_triangle(&Vec3::new(-0.1, 5.0, 0.0), &a, &b, &c).1,
            [0.0, 0.0, 1.0]
        );
        let (q, w) = closest_on_triangle(&Vec3::new(1.0, 1.0, 0.0), &a, &b, &c);
        assert_relative_eq!(q, Vec3::new(0.5, 0.5, 0.0));
        assert_relative_eq!(w[0], 0.0);
        let (q, _) = closest_on_triangle(&Vec3::new(0.5, -2.0, 1.0), &a, &b, &c);
        assert_relative_eq!(q, Vec3::new(0.5, 0.0, 0.0));
    }

    #[test]
    fn degenerate_triangles_are_exact_and_finite() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for _ in 0..5_000 {
            let a = rand_vec(&mut rng, 1.0);
            let d = rand_vec(&mut rng, 1.0);
            let p = rand_vec(&mut rng, 2.0);
            let t = rng.random_range(-2.0..2.0);
            // Collinear, two coincident corners, all three coincident.
            for (b, c) in [(a + d, a + d * t), (a, a + d), (a + d, a + d), (a, a)] {
                let (q, w) = closest_on_triangle(&p, &a, &b, &c);
                assert!(q.iter().all(|x| x.is_finite()) && w.iter().all(|x| x.is_finite()));
                check(&p, &a, &b, &c);
                check(&p, &c, &a, &b);
            }
        }
    }

    #[test]
    fn points_on_the_triangle_have_zero_distance() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..2_000 {
            let (a, b, c) = (
                rand_vec(&mut rng, 1.0),
                rand_vec(&mut rng, 1.0),
                rand_vec(&mut rng, 1.0),
            );
            let (u, v): (Real, Real) = (rng.random(), rng.random());
            let (u, v) = if u + v > 1.0 {
                (1.0 - u, 1.0 - v)
            } else {
                (u, v)
            };
            let p = a + (b - a) * u + (c - a) * v;
            let (q, _) = closest_on_triangle(&p, &a, &b, &c);
            assert!((p - q).norm() < 1e-12, "{}", (p - q).norm());
        }
    }

    #[test]
    fn ray_hits_inside_misses_outside() {
        let (a, b, c) = (Vec3::zeros(), Vec3::x(), Vec3::y());
        let (t, w) = ray_triangle(&Vec3::new(0.2, 0.3, 2.0), &-Vec3::z(), &a, &b, &c).unwrap();
        assert_relative_eq!(t, 2.0);
        assert_relative_eq!(w[1], 0.2);
        assert_relative_eq!(w[2], 0.3);
        let (t, _) = ray_triangle(&Vec3::new(0.2, 0.3, 2.0), &Vec3::z(), &a, &b, &c).unwrap();
        assert_relative_eq!(t, -2.0);
        assert!(ray_triangle(&Vec3::new(0.8, 0.8, 1.0), &-Vec3::z(), &a, &b, &c).is_none());
        assert!(ray_triangle(&Vec3::new(0.2, 0.2, 1.0), &Vec3::x(), &a, &b, &c).is_none());
        let flat = Vec3::new(2.0, 0.0, 0.0);
        assert!(ray_triangle(&Vec3::new(0.5, 0.0, 1.0), &-Vec3::z(), &a, &b, &flat).is_none());
        assert!(is_degenerate(&a, &b, &flat) && !is_degenerate(&a, &b, &c));
    }
}
