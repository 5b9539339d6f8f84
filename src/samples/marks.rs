//! Landmarks and contours on a generated body: points found on its own surface from the
//! joints, and plane sections around limbs and torso.

use super::body::*;
use crate::geom::{Real, Vec3};
use std::collections::HashMap;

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

/// Where a contour's plane is, in terms of the rest layout: through `point` (moving with
/// bone `bone`), normal to the sum of the listed bone directions (each moving with its bone).
#[derive(Debug, Clone, PartialEq)]
pub struct ContourPlane {
    /// Contour name.
    pub name: &'static str,
    /// The bone the plane point moves with.
    pub bone: usize,
    /// The plane point at rest.
    pub point: Vec3,
    /// (bone, rest direction) pairs whose posed directions add up to the normal.
    pub axes: Vec<(usize, Vec3)>,
}

/// The planes of the standard contours (in [`crate::landmarks::CONTOUR_NAMES`] order).
pub fn contour_planes(l: &Layout) -> Vec<ContourPlane> {
    let hd = &l.heads;
    let h = l.params.stature_m;
    let at = |b: usize, t: Real| hd[b] + (l.ends[b] - hd[b]) * t;
    let plane = |name, b: usize, t: Real| ContourPlane {
        name,
        bone: b,
        point: at(b, t),
        axes: vec![(b, l.dir(b))],
    };
    let joint = |name, parent: usize, child: usize| ContourPlane {
        name,
        bone: child,
        point: hd[child],
        axes: vec![(parent, l.dir(parent)), (child, l.dir(child))],
    };
    let mut out = vec![
        plane("neck", NECK, 0.45),
        plane("chest", SPINE_03, 0.12),
        plane("waist", SPINE_01, 0.6),
        ContourPlane {
            name: "hips",
            bone: PELVIS,
            point: Vec3::new(0.0, hd[THIGH_L].y - 0.008 * h, hd[PELVIS].z),
            axes: vec![(PELVIS, Vec3::y())],
        },
    ];
    for side in 0..2 {
        let [ua, la, th, ca] = if side == 0 {
            [UPPERARM_L, LOWERARM_L, THIGH_L, CALF_L]
        } else {
            [UPPERARM_R, LOWERARM_R, THIGH_R, CALF_R]
        };
        let n = |s: &'static str, o: &'static str| if side == 0 { s } else { o };
        out.extend([
            plane(n("l_upper_arm", "r_upper_arm"), ua, 0.4),
            joint(n("l_elbow", "r_elbow"), ua, la),
            plane(n("l_forearm", "r_forearm"), la, 0.35),
            plane(n("l_wrist", "r_wrist"), la, 0.93),
            plane(n("l_thigh", "r_thigh"), th, 0.33),
            plane(n("l_mid_thigh", "r_mid_thigh"), th, 0.5),
            joint(n("l_knee", "r_knee"), th, ca),
            plane(n("l_calf", "r_calf"), ca, 0.3),
            plane(n("l_ankle", "r_ankle"), ca, 0.9),
        ]);
    }
    out
}

/// How far (m) a contour's centroid may lie from its plane point: a limb's own section is
/// centred within a few centimetres of its bone; one around two limbs is not.
pub const MAX_OFFSET: Real = 0.06;

/// A crossed mesh edge (its two vertices, smaller first) and where the plane crosses it.
pub type Crossing = ((u32, u32), Vec3);

/// The plane section of the mesh nearest to `center`: the crossed edges (vertex pairs) and
/// their crossing points, ordered by angle around the section's centroid.
///
/// # Errors
/// A message when the plane misses the mesh, or the nearest section's centroid is more than
/// `max_offset` from `center` (the section joins two limbs, or misses the intended one).
pub fn section(
    positions: &[Vec3],
    tris: &[[u32; 3]],
    center: &Vec3,
    normal: &Vec3,
    max_offset: Real,
) -> Result<Vec<Crossing>, String> {
    let s: Vec<Real> = positions.iter().map(|p| (p - center).dot(normal)).collect();
    let below = |v: u32| s[v as usize] < 0.0;
    let mut edge_id: HashMap<(u32, u32), u32> = HashMap::new();
    let mut edges: Vec<Crossing> = Vec::new();
    let mut parent: Vec<u32> = Vec::new();
    fn find(p: &mut [u32], mut x: u32) -> u32 {
        while p[x as usize] != x {
            p[x as usize] = p[p[x as usize] as usize];
            x = p[x as usize];
        }
        x
    }
    for t in tris {
        let mut ids = [0u32; 2];
        let mut n = 0;
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            if below(a) == below(b) {
                continue;
            }
            let key = (a.min(b), a.max(b));
            let id = *edge_id.entry(key).or_insert_with(|| {
                let (sa, sb) = (s[key.0 as usize], s[key.1 as usize]);
                let (pa, pb) = (positions[key.0 as usize], positions[key.1 as usize]);
                edges.push((key, pa + (pb - pa) * (sa / (sa - sb))));
                parent.push(parent.len() as u32);
                (edges.len() - 1) as u32
            });
            if n < 2 {
                ids[n] = id;
            }
            n += 1;
        }
        if n == 2 {
            let (r0, r1) = (find(&mut parent, ids[0]), find(&mut parent, ids[1]));
            if r0 != r1 {
                parent[r1 as usize] = r0;
            }
        }
    }
    if edges.is_empty() {
        return Err("the plane misses the surface".into());
    }
    let mut groups: Vec<(u32, Vec<usize>)> = Vec::new();
    for i in 0..edges.len() {
        let r = find(&mut parent, i as u32);
        match groups.iter_mut().find(|g| g.0 == r) {
            Some(g) => g.1.push(i),
            None => groups.push((r, vec![i])),
        }
    }
    let centroid = |g: &[usize]| g.iter().map(|&i| edges[i].1).sum::<Vec3>() / g.len() as Real;
    let best = groups
        .iter()
        .min_by(|a, b| {
            let da = (centroid(&a.1) - center).norm();
            let db = (centroid(&b.1) - center).norm();
            da.total_cmp(&db)
        })
        .map(|g| g.1.clone())
        .unwrap_or_default();
    let c = centroid(&best);
    if (c - center).norm() > max_offset {
        return Err(format!(
            "the nearest section is centred {:.3} m from the plane point (more than {max_offset} m): it goes round more than one limb",
            (c - center).norm()
        ));
    }
    let helper = if normal.x.abs() < 0.9 {
        Vec3::x()
    } else {
        Vec3::z()
    };
    let u = normal.cross(&helper).normalize();
    let w = normal.cross(&u);
    let mut out: Vec<(Real, Crossing)> = best
        .iter()
        .map(|&i| {
            let d = edges[i].1 - c;
            (d.dot(&w).atan2(d.dot(&u)), edges[i])
        })
        .collect();
    out.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.0.cmp(&b.1.0)));
    Ok(out.into_iter().map(|x| x.1).collect())
}

/// At most `n` members of `items`, evenly spaced in their order.
pub fn spread<T: Clone>(items: &[T], n: usize) -> Vec<T> {
    if items.len() <= n {
        return items.to_vec();
    }
    (0..n).map(|k| items[k * items.len() / n].clone()).collect()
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
        assert_eq!(spread(&[1, 2, 3, 4], 2), vec![1, 3]);
    }
}
