//! The body as a signed distance field: a smooth union of round cones and ellipsoids hung on
//! the joints of a [`Layout`].

use super::body::*;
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

/// A primitive, the bone it belongs to (for skin weights) and how softly it joins the rest.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Part {
    /// The primitive.
    pub prim: Prim,
    /// Owning bone (joint index).
    pub bone: usize,
    /// Smooth-union blend radius (m).
    pub blend: Real,
    /// `prim.bounds()` grown by `blend`: outside it the part cannot change the field.
    pub reach: Aabb,
}

/// The body's field: the smooth union of its parts, in a fixed order.
#[derive(Debug, Clone, PartialEq)]
pub struct BodyShape {
    /// The parts, in union order.
    pub parts: Vec<Part>,
    /// A box holding the whole body.
    pub bounds: Aabb,
}

impl BodyShape {
    /// The shape of the body laid out as `l`.
    pub fn new(l: &Layout) -> BodyShape {
        let p = &l.params;
        let h = p.stature_m;
        let (g, m) = (p.girth, p.muscle);
        let hd = &l.heads;
        let v = Vec3::new;
        let mut parts = Vec::with_capacity(40);
        let mut add = |prim: Prim, bone: usize, blend: Real| {
            let mut reach = prim.bounds();
            reach.min -= Vec3::repeat(blend);
            reach.max += Vec3::repeat(blend);
            parts.push(Part {
                prim,
                bone,
                blend,
                reach,
            });
        };
        let k = 0.012 * h;
        // The torso's ellipsoids join softly: a hard join shows as rings round the waist.
        let kt = 0.034 * h;
        let ell = |c: Vec3, radii: Vec3| Prim::Ellipsoid {
            c,
            frame: Mat3::identity(),
            radii,
        };
        let cone = |a: Vec3, b: Vec3, ra: Real, rb: Real| Prim::RoundCone { a, b, ra, rb };
        let hip_y = hd[THIGH_L].y;
        // Torso, bottom up.
        add(
            ell(
                v(0.0, hip_y + 0.024 * h, -0.008 * h),
                v(
                    0.088 * h * p.hips * g.powf(0.6),
                    0.074 * h,
                    0.060 * h * g.powf(0.8),
                ),
            ),
            PELVIS,
            kt,
        );
        for s in [1.0, -1.0] {
            add(
                ell(
                    v(s * 0.046 * h * p.hips, hip_y + 0.002 * h, -0.036 * h),
                    Vec3::repeat(0.048 * h * g.powf(0.7)),
                ),
                // The glutes move with the thigh (as in game rigs): the pelvis-to-thigh seam
                // then lies on the flat of the hip instead of in the buttock crease.
                if s > 0.0 { THIGH_L } else { THIGH_R },
                kt,
            );
        }
        let s1 = hd[SPINE_01];
        add(
            ell(
                v(0.0, s1.y + 0.02 * h, -0.004 * h),
                v(0.076 * h * g, 0.090 * h, 0.053 * h * g),
            ),
            SPINE_01,
            kt,
        );
        let belly = p.belly;
        add(
            ell(
                v(0.0, s1.y + 0.006 * h, 0.012 * h + 0.028 * h * belly * g),
                v(0.068 * h, 0.062 * h, 0.046 * h) * (0.75 + 0.45 * belly) * g,
            ),
            SPINE_01,
            kt * 1.3,
        );
        let s2 = hd[SPINE_02];
        add(
            ell(
                v(0.0, s2.y + 0.02 * h, -0.004 * h),
                v(0.080 * h * g * p.chest, 0.085 * h, 0.054 * h * g),
            ),
            SPINE_02,
            kt,
        );
        let s3 = hd[SPINE_03];
        add(
            ell(
                v(0.0, s3.y + 0.028 * h, 0.004 * h),
                v(
                    0.090 * h * p.chest * (0.5 + 0.5 * p.shoulders) * g.powf(0.5),
                    0.088 * h,
                    0.060 * h * p.chest * g.powf(0.6),
                ),
            ),
            SPINE_03,
            kt,
        );
        // Shoulders, arms, mittens.
        let a = A_POSE_ARM_DEG.to_radians();
        for (side, s) in [(0usize, 1.0), (1, -1.0)] {
            let (cl, ua, la, ha) = if side == 0 {
                (CLAVICLE_L, UPPERARM_L, LOWERARM_L, HAND_L)
            } else {
                (CLAVICLE_R, UPPERARM_R, LOWERARM_R, HAND_R)
            };
            let shoulder = hd[ua];
            add(
                cone(
                    v(s * 0.02 * h, hd[NECK].y - 0.012 * h, -0.006 * h),
                    shoulder + v(0.0, 0.004 * h, 0.0),
                    0.036 * h * g.powf(0.5),
                    0.029 * h * m.powf(0.5),
                ),
                cl,
                k,
            );
            let du = l.dir(ua);
            add(
                ell(
                    shoulder + du * 0.018 * h,
                    Vec3::repeat(0.031 * h * m.powf(0.6) * g.powf(0.4)),
                ),
                ua,
                k,
            );
            add(
                cone(
                    shoulder,
                    hd[la],
                    0.029 * h * g.powf(0.7),
                    0.022 * h * g.powf(0.5),
                ),
                ua,
                k,
            );
            add(
                along(
                    shoulder + (hd[la] - shoulder) * 0.5,
                    du,
                    v(0.020, 0.070, 0.020) * h,
                    m * g.powf(0.5),
                ),
                ua,
                k,
            );
            let df = l.dir(la);
            add(
                cone(hd[la], hd[ha], 0.022 * h * g.powf(0.5), 0.0150 * h),
                la,
                k,
            );
            add(
                along(
                    hd[la] + (hd[ha] - hd[la]) * 0.3,
                    df,
                    v(0.0195, 0.050, 0.0195) * h,
                    m * g.powf(0.4),
                ),
                la,
                k,
            );
            // The mitten: flat across the palm normal, which in the A-pose points up and out.
            let dh = l.dir(ha);
            let hand_len = (l.ends[ha] - hd[ha]).norm();
            let up = v(s * a.sin(), a.cos(), 0.0);
            let thick = (up - dh * up.dot(&dh)).normalize();
            let mut wide = dh.cross(&thick);
            if wide.z < 0.0 {
                wide = -wide;
            }
            let frame = Mat3::from_rows(&[wide.transpose(), dh.transpose(), thick.transpose()]);
            add(
                Prim::Ellipsoid {
                    c: hd[ha] + dh * 0.46 * hand_len,
                    frame,
                    radii: v(0.026 * h, 0.5 * hand_len, 0.0115 * h),
                },
                ha,
                0.006 * h,
            );
            let base = hd[ha] + dh * 0.18 * hand_len + wide * 0.016 * h;
            add(
                cone(
                    base,
                    base + dh * 0.32 * hand_len + wide * 0.024 * h,
                    0.0078 * h,
                    0.0068 * h,
                ),
                ha,
                0.005 * h,
            );
        }
        // Neck and head.
        add(
            cone(
                hd[NECK] - v(0.0, 0.02 * h, 0.0),
                hd[HEAD] + v(0.0, 0.012 * h, 0.004 * h),
                0.034 * h * g.powf(0.5),
                0.030 * h * g.powf(0.3),
            ),
            NECK,
            k,
        );
        let hs = p.head * h;
        let hy = hd[HEAD].y;
        add(
            ell(
                v(0.0, hy + 0.062 * hs, -0.004 * hs),
                v(0.046, 0.060, 0.056) * hs,
            ),
            HEAD,
            k,
        );
        add(
            ell(
                v(0.0, hy + 0.022 * hs, 0.024 * hs),
                v(0.037 * p.jaw, 0.036, 0.042) * hs,
            ),
            HEAD,
            k,
        );
        add(
            ell(
                v(0.0, hy + 0.054 * hs, 0.058 * hs),
                v(0.008, 0.014, 0.011) * hs,
            ),
            HEAD,
            0.004 * h,
        );
        // Legs and feet.
        for side in 0..2 {
            let (th, ca, fo, ba) = if side == 0 {
                (THIGH_L, CALF_L, FOOT_L, BALL_L)
            } else {
                (THIGH_R, CALF_R, FOOT_R, BALL_R)
            };
            add(
                cone(
                    hd[th],
                    hd[ca],
                    0.046 * h * g.powf(0.6) * m.powf(0.3),
                    0.033 * h * g.powf(0.5),
                ),
                th,
                k,
            );
            let dc = l.dir(ca);
            add(
                cone(
                    hd[ca],
                    hd[fo],
                    0.032 * h * g.powf(0.5),
                    0.019 * h * g.powf(0.3),
                ),
                ca,
                k,
            );
            add(
                along(
                    hd[ca] + (hd[fo] - hd[ca]) * 0.3 - v(0.0, 0.0, 0.008 * h),
                    dc,
                    v(0.031, 0.080, 0.031) * h,
                    m * g.powf(0.6),
                ),
                ca,
                k,
            );
            add(ell(hd[fo], Vec3::repeat(0.020 * h)), fo, 0.008 * h);
            let heel = l.heels[side];
            let ball = hd[ba];
            let mut fwd = ball - heel;
            fwd.y = 0.0;
            let fwd = fwd.normalize();
            let side_axis = Vec3::y().cross(&fwd);
            let frame = Mat3::from_rows(&[
                side_axis.transpose(),
                Vec3::y().transpose(),
                fwd.transpose(),
            ]);
            let mid = (heel + ball) * 0.5;
            add(
                Prim::Ellipsoid {
                    c: v(mid.x, 0.024 * h, mid.z),
                    frame,
                    radii: v(
                        0.029 * h * g.powf(0.3),
                        0.024 * h,
                        0.5 * (ball - heel).norm() + 0.008 * h,
                    ),
                },
                fo,
                0.008 * h,
            );
            let tip = l.toe_tips[side];
            let tc = (ball + tip) * 0.5;
            add(
                Prim::Ellipsoid {
                    c: v(tc.x, 0.013 * h, tc.z),
                    frame,
                    radii: v(0.028 * h, 0.013 * h, 0.5 * (tip - ball).norm() + 0.01 * h),
                },
                ba,
                0.008 * h,
            );
        }
        let mut bounds = Aabb::empty();
        for pt in &parts {
            bounds.grow(&pt.reach.min);
            bounds.grow(&pt.reach.max);
        }
        BodyShape { parts, bounds }
    }

    /// The field at `p` (negative inside).
    pub fn distance(&self, p: &Vec3) -> Real {
        let mut d = Real::INFINITY;
        for part in &self.parts {
            if !contains(&part.reach, p) {
                continue;
            }
            d = union(d, part.prim.distance(p), part.blend);
        }
        if d.is_finite() { d } else { FAR }
    }

    /// The field at `p` using only the parts listed in `subset` (in union order); exact
    /// wherever the other parts are farther than their blend radius.
    #[inline]
    pub fn distance_subset(&self, subset: &[u16], p: &Vec3) -> Real {
        let mut d = Real::INFINITY;
        for &i in subset {
            let part = &self.parts[i as usize];
            d = union(d, part.prim.distance(p), part.blend);
        }
        if d.is_finite() { d } else { FAR }
    }

    /// The gradient of the field by central differences.
    pub fn gradient(&self, p: &Vec3, eps: Real) -> Vec3 {
        let mut g = Vec3::zeros();
        for i in 0..3 {
            let mut e = Vec3::zeros();
            e[i] = eps;
            g[i] = (self.distance(&(p + e)) - self.distance(&(p - e))) / (2.0 * eps);
        }
        g
    }

    /// Moves `p` onto the surface by Newton steps along the gradient, each at most `max_step`;
    /// with `plane_normal`, only within the plane through `p` with that normal.
    pub fn project(&self, p: &Vec3, max_step: Real, plane_normal: Option<&Vec3>) -> Vec3 {
        let mut q = *p;
        for _ in 0..4 {
            let d = self.distance(&q);
            let mut g = self.gradient(&q, 1e-4);
            if let Some(n) = plane_normal {
                g -= n * g.dot(n);
            }
            let g2 = g.norm_squared();
            if g2 < 1e-12 || d.abs() < 1e-7 {
                break;
            }
            let mut step = g * (d / g2);
            let len = step.norm();
            if len > max_step {
                step *= max_step / len;
            }
            q -= step;
        }
        q
    }

    /// The smallest part distance of every bone at `p` (`FAR` for bones without parts).
    pub fn bone_distances(&self, p: &Vec3, out: &mut [Real; BONE_COUNT]) {
        out.fill(FAR);
        for part in &self.parts {
            let d = part.prim.distance(p);
            if d < out[part.bone] {
                out[part.bone] = d;
            }
        }
    }
}

/// The field's value far from the body.
pub const FAR: Real = 1.0;

#[inline]
fn union(d: Real, e: Real, k: Real) -> Real {
    if d.is_infinite() { e } else { smin(d, e, k) }
}

#[inline]
fn contains(b: &Aabb, p: &Vec3) -> bool {
    p.x >= b.min.x
        && p.y >= b.min.y
        && p.z >= b.min.z
        && p.x <= b.max.x
        && p.y <= b.max.y
        && p.z <= b.max.z
}

/// An ellipsoid elongated along `dir` (radii: across, along, across), scaled across by `bulge`.
fn along(c: Vec3, dir: Vec3, radii: Vec3, bulge: Real) -> Prim {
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

    #[test]
    fn body_is_inside_at_joints_and_outside_between_legs() {
        let l = Layout::new(&BodyParams::reference());
        let s = BodyShape::new(&l);
        for b in [PELVIS, SPINE_02, HEAD, CALF_L, LOWERARM_R, HAND_L] {
            assert!(s.distance(&l.heads[b]) < 0.0, "{}", BONES[b].0);
        }
        let between_knees = (l.heads[CALF_L] + l.heads[CALF_R]) * 0.5;
        assert!(s.distance(&between_knees) > 0.0);
        let p = s.project(&(l.head_top + Vec3::new(0.0, 0.02, 0.0)), 0.05, None);
        assert!(s.distance(&p).abs() < 1e-5);
    }
}
