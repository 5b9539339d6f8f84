//! Contours: the standard planes around limbs and torso, and plane sections of a mesh.

use crate::geom::{Real, Vec3};
use crate::samples::body::*;
use std::collections::HashMap;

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
    fn section_of_a_cube_is_its_waist() {
        let c = crate::mesh::fixtures::cube();
        let cut = section(
            &c.positions,
            &c.triangles,
            &Vec3::new(0.5, 0.5, 0.5),
            &Vec3::z(),
            0.1,
        )
        .unwrap();
        assert!(cut.len() >= 4);
        assert!(cut.iter().all(|(_, p)| (p.z - 0.5).abs() < 1e-12));
        assert!(
            section(
                &c.positions,
                &c.triangles,
                &Vec3::new(0.5, 0.5, 3.0),
                &Vec3::z(),
                0.1
            )
            .is_err()
        );
        assert_eq!(spread(&[1, 2, 3, 4], 2), vec![1, 3]);
    }
}
