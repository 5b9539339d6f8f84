//! Landmarks and contours on a generated body: points found on its own surface from the
//! joints, and plane sections around limbs and torso.

mod section;

pub use section::{ContourPlane, Crossing, MAX_OFFSET, contour_planes, section, spread};

use super::body::*;
use crate::geom::{Real, Vec3};

/// A point on a triangle mesh: a triangle and barycentric weights of its corners.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfacePoint {
    /// Triangle index.
    pub tri: u32,
    /// Weights of the triangle's three corners (sum 1).
    pub bary: [Real; 3],
}

impl SurfacePoint {
    /// The point on the mesh with vertex `positions` (any pose of the same topology).
    pub fn at(&self, positions: &[Vec3], tris: &[[u32; 3]]) -> Vec3 {
        let t = tris[self.tri as usize];
        (0..3)
            .map(|k| positions[t[k] as usize] * self.bary[k])
            .sum()
    }

    /// The corner with the largest weight.
    pub fn nearest_corner(&self, tris: &[[u32; 3]]) -> u32 {
        let t = tris[self.tri as usize];
        let k = (0..3)
            .max_by(|&a, &b| self.bary[a].total_cmp(&self.bary[b]).then(b.cmp(&a)))
            .unwrap_or(0);
        t[k]
    }
}

/// Closest point to `p` on triangle `(a, b, c)`, as barycentric weights (Ericson, Real-Time
/// Collision Detection, 5.1.5).
pub fn closest_on_triangle(p: &Vec3, a: &Vec3, b: &Vec3, c: &Vec3) -> [Real; 3] {
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(&ap), ac.dot(&ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return [1.0, 0.0, 0.0];
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(&bp), ac.dot(&bp));
    if d3 >= 0.0 && d4 <= d3 {
        return [0.0, 1.0, 0.0];
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return [1.0 - v, v, 0.0];
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(&cp), ac.dot(&cp));
    if d6 >= 0.0 && d5 <= d6 {
        return [0.0, 0.0, 1.0];
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return [1.0 - w, 0.0, w];
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return [0.0, 1.0 - w, w];
    }
    let denom = 1.0 / (va + vb + vc);
    let (v, w) = (vb * denom, vc * denom);
    [1.0 - v - w, v, w]
}

/// The point of the mesh nearest to `q`.
///
/// # Performance
/// O(F): a scan over the triangles (22 landmarks on 10k triangles take well under 1 ms).
pub fn closest_point(positions: &[Vec3], tris: &[[u32; 3]], q: &Vec3) -> SurfacePoint {
    let mut best = (
        Real::INFINITY,
        SurfacePoint {
            tri: 0,
            bary: [1.0, 0.0, 0.0],
        },
    );
    for (i, t) in tris.iter().enumerate() {
        let [a, b, c] = t.map(|k| positions[k as usize]);
        let bary = closest_on_triangle(q, &a, &b, &c);
        let p = a * bary[0] + b * bary[1] + c * bary[2];
        let d = (p - q).norm_squared();
        if d < best.0 {
            best = (
                d,
                SurfacePoint {
                    tri: i as u32,
                    bary,
                },
            );
        }
    }
    best.1
}

/// The first surface point hit by the ray `origin + t dir`, t > 0 (Moeller-Trumbore).
pub fn ray_hit(
    positions: &[Vec3],
    tris: &[[u32; 3]],
    origin: &Vec3,
    dir: &Vec3,
) -> Option<SurfacePoint> {
    let mut best: Option<(Real, SurfacePoint)> = None;
    for (i, t) in tris.iter().enumerate() {
        let [a, b, c] = t.map(|k| positions[k as usize]);
        let (e1, e2) = (b - a, c - a);
        let pv = dir.cross(&e2);
        let det = e1.dot(&pv);
        if det.abs() < 1e-18 {
            continue;
        }
        let inv = 1.0 / det;
        let tv = origin - a;
        let u = tv.dot(&pv) * inv;
        if !(0.0..=1.0).contains(&u) {
            continue;
        }
        let qv = tv.cross(&e1);
        let v = dir.dot(&qv) * inv;
        if v < 0.0 || u + v > 1.0 {
            continue;
        }
        let dist = e2.dot(&qv) * inv;
        if dist > 0.0 && best.is_none_or(|(d, _)| dist < d) {
            best = Some((
                dist,
                SurfacePoint {
                    tri: i as u32,
                    bary: [1.0 - u - v, u, v],
                },
            ));
        }
    }
    best.map(|b| b.1)
}

/// How a landmark is found on the rest surface.
enum Probe {
    /// The surface point nearest to this point.
    Near(Vec3),
    /// The first surface point along this ray (origin, direction).
    Ray(Vec3, Vec3),
}

/// Finds every standard landmark (in [`crate::landmarks::LANDMARK_NAMES`] order) on the rest
/// surface of the body laid out as `l`.
pub fn find_landmarks(
    l: &Layout,
    positions: &[Vec3],
    tris: &[[u32; 3]],
) -> Vec<(&'static str, SurfacePoint)> {
    let h = l.params.stature_m;
    let hd = &l.heads;
    let v = Vec3::new;
    let neck = |t: Real| hd[NECK] + (hd[HEAD] - hd[NECK]) * t;
    let mut probes: Vec<(&'static str, Probe)> = vec![
        (
            "head_top",
            Probe::Ray(l.head_top + v(0.0, 0.3, 0.0), -Vec3::y()),
        ),
        ("nape", Probe::Near(neck(0.5) - v(0.0, 0.0, 0.15))),
        ("throat", Probe::Near(neck(0.3) + v(0.0, 0.0, 0.10))),
        (
            "crotch",
            Probe::Ray(v(0.0, 0.25 * h, hd[PELVIS].z), Vec3::y()),
        ),
    ];
    let a = A_POSE_ARM_DEG.to_radians();
    for (side, s) in [(0usize, 1.0), (1, -1.0)] {
        let [ua, la, ha, th, ca, fo] = if side == 0 {
            [UPPERARM_L, LOWERARM_L, HAND_L, THIGH_L, CALF_L, FOOT_L]
        } else {
            [UPPERARM_R, LOWERARM_R, HAND_R, THIGH_R, CALF_R, FOOT_R]
        };
        let names: [&'static str; 9] = if side == 0 {
            [
                "l_shoulder",
                "l_elbow",
                "l_wrist",
                "l_hand_tip",
                "l_hip",
                "l_knee",
                "l_ankle",
                "l_heel",
                "l_toe",
            ]
        } else {
            [
                "r_shoulder",
                "r_elbow",
                "r_wrist",
                "r_hand_tip",
                "r_hip",
                "r_knee",
                "r_ankle",
                "r_heel",
                "r_toe",
            ]
        };
        let back_of_hand = v(s * a.sin(), a.cos(), 0.0);
        let targets = [
            Probe::Near(hd[ua] + v(0.0, 0.12, 0.0)),
            Probe::Near(hd[la] - v(0.0, 0.0, 0.12)),
            Probe::Near(hd[ha] + back_of_hand * 0.1),
            Probe::Near(l.hand_tips[side] + l.dir(ha) * 0.06),
            Probe::Near(hd[th] + v(s * 0.2, 0.0, 0.0)),
            Probe::Near(hd[ca] + v(0.0, 0.0, 0.12)),
            Probe::Near(hd[fo] + v(s * 0.1, 0.0, 0.0)),
            Probe::Near(l.heels[side] + v(0.0, 0.01 * h, -0.1)),
            Probe::Near(l.toe_tips[side] + v(0.0, 0.0, 0.08)),
        ];
        probes.extend(names.into_iter().zip(targets));
    }
    probes
        .into_iter()
        .map(|(name, probe)| {
            let sp = match probe {
                Probe::Near(q) => closest_point(positions, tris, &q),
                Probe::Ray(o, d) => ray_hit(positions, tris, &o, &d)
                    .unwrap_or_else(|| closest_point(positions, tris, &o)),
            };
            (name, sp)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closest_point_regions() {
        let (a, b, c) = (Vec3::zeros(), Vec3::x(), Vec3::y());
        assert_eq!(
            closest_on_triangle(&Vec3::new(-1.0, -1.0, 0.0), &a, &b, &c),
            [1.0, 0.0, 0.0]
        );
        let w = closest_on_triangle(&Vec3::new(0.25, 0.25, 3.0), &a, &b, &c);
        assert!((w[1] - 0.25).abs() < 1e-12 && (w[2] - 0.25).abs() < 1e-12);
        let w = closest_on_triangle(&Vec3::new(0.5, -2.0, 0.0), &a, &b, &c);
        assert!((w[1] - 0.5).abs() < 1e-12 && w[2] == 0.0);
        let hit = ray_hit(
            &[a, b, c],
            &[[0, 1, 2]],
            &Vec3::new(0.2, 0.2, 1.0),
            &-Vec3::z(),
        );
        assert!(hit.is_some());
    }
}
