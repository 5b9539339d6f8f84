//! Which parts make a body, hung on the joints of its layout.

use super::prim::{Prim, along};
use super::{BodyShape, Part};
use crate::geom::{Aabb, Mat3, Real, Vec3};
use crate::samples::body::*;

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
}
