//! Level rings of a surface distance: the closed curves where the geodesic distance from an
//! extremity takes one value. Along a limb they go around it, roughly across its axis; where
//! the limb joins the torso the ring suddenly spans both.

use super::body::MAX_STEPS;
use super::geodesic::Field;
use super::surface::Surface;
use crate::geom::{Mat3, Real, Vec3};
use std::collections::HashMap;

/// One level ring: the loop of the level set that the shortest path to the body's centre
/// crosses.
#[derive(Debug, Clone)]
pub struct Ring {
    /// The distance value.
    pub level: Real,
    /// Where the ring crosses the mesh edges (unordered).
    pub points: Vec<Vec3>,
    /// Length-weighted centroid of the ring's segments.
    pub centroid: Vec3,
    /// Total length of the ring's segments.
    pub perimeter: Real,
    /// Unit normal of the ring's least-squares plane (sign: along increasing distance).
    pub normal: Vec3,
}

/// The rings of `field` at `step, 2 step, ...` up to `max_level`, each the loop crossed by
/// `path` (vertices from the field's source outward, distances increasing). A level the path
/// does not cross gives no ring.
///
/// # Performance
/// O(F + crossings): one pass over the triangles for all levels.
pub fn rings(s: &Surface, field: &Field, path: &[u32], step: Real, max_level: Real) -> Vec<Ring> {
    let d = &field.dist;
    // At most MAX_STEPS levels, so a tiny or zero step cannot make the loops below endless.
    let levels = (max_level / step).floor().min(MAX_STEPS as Real) as i64;
    if levels < 1 || step.is_nan() || step <= 0.0 {
        return Vec::new();
    }
    let mut index: HashMap<(u32, u32, u32), u32> = HashMap::new();
    let mut points: Vec<Vec3> = Vec::new();
    let mut links: Vec<(u32, u32)> = Vec::new();
    let mut point_at = |k: u32, a: u32, b: u32, points: &mut Vec<Vec3>| -> u32 {
        let key = (k, a.min(b), a.max(b));
        *index.entry(key).or_insert_with(|| {
            let (da, db) = (d[a as usize], d[b as usize]);
            let l = k as Real * step;
            let t = ((l - da) / (db - da)).clamp(0.0, 1.0);
            let (pa, pb) = (s.positions[a as usize], s.positions[b as usize]);
            points.push(pa + (pb - pa) * t);
            (points.len() - 1) as u32
        })
    };
    for t in &s.triangles {
        let dv = t.map(|i| d[i as usize]);
        let lo = dv.iter().copied().fold(Real::INFINITY, Real::min);
        let hi = dv.iter().copied().fold(Real::NEG_INFINITY, Real::max);
        if !hi.is_finite() {
            continue;
        }
        // Levels l with lo < l <= hi cross the triangle (a vertex below l, another at or above).
        let k0 = ((lo / step).floor() as i64 + 1).max(1);
        let k1 = ((hi / step).floor() as i64).min(levels);
        for k in k0..=k1 {
            let l = k as Real * step;
            let mut ends = [0u32; 2];
            let mut m = 0;
            for e in 0..3 {
                let (a, b) = (e, (e + 1) % 3);
                if (dv[a] < l) != (dv[b] < l) && m < 2 {
                    ends[m] = point_at(k as u32, t[a], t[b], &mut points);
                    m += 1;
                }
            }
            if m == 2 {
                links.push((ends[0], ends[1]));
            }
        }
    }
    let mut parent: Vec<u32> = (0..points.len() as u32).collect();
    fn find(p: &mut [u32], mut x: u32) -> u32 {
        while p[x as usize] != x {
            p[x as usize] = p[p[x as usize] as usize];
            x = p[x as usize];
        }
        x
    }
    for &(a, b) in &links {
        let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
        if ra != rb {
            parent[ra as usize] = rb;
        }
    }
    // The loop each level's path crossing belongs to.
    let mut wanted: HashMap<u32, usize> = HashMap::new();
    let mut order: Vec<(Real, u32)> = Vec::new();
    for w in path.windows(2) {
        let (a, b) = (w[0], w[1]);
        let (da, db) = (d[a as usize], d[b as usize]);
        let k0 = ((da / step).floor() as i64 + 1).max(1);
        let k1 = ((db / step).floor() as i64).min(levels);
        for k in k0..=k1 {
            if let Some(&p) = index.get(&(k as u32, a.min(b), a.max(b))) {
                let r = find(&mut parent, p);
                if let std::collections::hash_map::Entry::Vacant(e) = wanted.entry(r) {
                    e.insert(order.len());
                    order.push((k as Real * step, r));
                }
            }
        }
    }
    let mut members: Vec<Vec<u32>> = vec![Vec::new(); order.len()];
    for i in 0..points.len() as u32 {
        let r = find(&mut parent, i);
        if let Some(&slot) = wanted.get(&r) {
            members[slot].push(i);
        }
    }
    let mut seg: Vec<(Vec3, Real)> = vec![(Vec3::zeros(), 0.0); order.len()];
    for &(a, b) in &links {
        let r = find(&mut parent, a);
        if let Some(&slot) = wanted.get(&r) {
            let (pa, pb) = (points[a as usize], points[b as usize]);
            let len = (pb - pa).norm();
            seg[slot].0 += (pa + pb) * (0.5 * len);
            seg[slot].1 += len;
        }
    }
    let mut out = Vec::with_capacity(order.len());
    for (slot, &(level, _)) in order.iter().enumerate() {
        let pts: Vec<Vec3> = members[slot].iter().map(|&i| points[i as usize]).collect();
        let (sum, perimeter) = seg[slot];
        if pts.len() < 3 || perimeter <= 0.0 {
            continue;
        }
        let centroid = sum / perimeter;
        let normal = least_spread(&pts, &centroid);
        out.push(Ring {
            level,
            points: pts,
            centroid,
            perimeter,
            normal,
        });
    }
    // Orient normals along increasing distance (from one ring's centroid to the next).
    for i in 0..out.len() {
        let j = if i + 1 < out.len() { i + 1 } else { i };
        let k = if i + 1 < out.len() {
            i
        } else {
            i.saturating_sub(1)
        };
        let dir = out[j].centroid - out[k].centroid;
        if out[i].normal.dot(&dir) < 0.0 {
            out[i].normal = -out[i].normal;
        }
    }
    out
}

/// The direction of least spread of `pts` about `c` (unit; +Y when undetermined).
pub fn least_spread(pts: &[Vec3], c: &Vec3) -> Vec3 {
    let mut cov = Mat3::zeros();
    for p in pts {
        let d = p - c;
        cov += d * d.transpose();
    }
    let e = cov.symmetric_eigen();
    let i = (0..3)
        .min_by(|&a, &b| e.eigenvalues[a].total_cmp(&e.eigenvalues[b]))
        .unwrap_or(0);
    e.eigenvectors
        .column(i)
        .into_owned()
        .try_normalize(1e-12)
        .unwrap_or(Vec3::y())
}

#[cfg(test)]
mod tests {
    use super::super::fixtures::Build;
    use super::*;
    use std::f64::consts::TAU;

    /// A tube of radius 0.1, 1 m tall (24 sides, 20 rows), closed at the bottom by a fan
    /// around a centre vertex (the last one): an extremity, whose surface distance rises
    /// level by level up the tube.
    fn finger() -> (Surface, u32) {
        let mut b = Build::default();
        let base = b.tube(Vec3::zeros(), [0.1, 0.1], 1.0, 24, 20);
        let tip = b.cap(base, 24, 0, Vec3::zeros(), true);
        (Surface::new(&b.mesh()).unwrap(), tip)
    }

    #[test]
    fn the_rings_of_a_tubes_distance_go_around_it_level_by_level() {
        let (s, tip) = finger();
        let f = Field::from(&s, tip);
        let path = f.path_to(20 * 24);
        let rings = rings(&s, &f, &path, 0.1, 0.95);
        // Levels 0.1 (the cap's own ring, inside the rim) to 0.9 (0.8 up the side).
        assert_eq!(rings.len(), 9);
        let side = 2.0 * 24.0 * 0.1 * (std::f64::consts::PI / 24.0).sin();
        for r in &rings[1..] {
            // Along the side every vertex is the radius plus its height from the tip.
            assert!((r.centroid.y - (r.level - 0.1)).abs() < 1e-9, "{r:?}");
            assert!(r.centroid.x.abs() < 1e-9 && r.centroid.z.abs() < 1e-9);
            assert!((r.perimeter - side).abs() < 1e-9, "{}", r.perimeter);
            assert!((r.normal - Vec3::y()).norm() < 1e-9, "{:?}", r.normal);
        }
    }

    #[test]
    fn a_bad_step_gives_no_rings_and_a_flat_circle_faces_its_axis() {
        let (s, tip) = finger();
        let f = Field::from(&s, tip);
        let path = f.path_to(20 * 24);
        for step in [0.0, -0.1, Real::NAN, 2.0] {
            assert!(rings(&s, &f, &path, step, 0.95).is_empty(), "{step}");
        }
        let circle: Vec<Vec3> = (0..8)
            .map(|i| {
                let a = i as Real / 8.0 * TAU;
                Vec3::new(a.cos(), 0.0, a.sin())
            })
            .collect();
        assert!(least_spread(&circle, &Vec3::zeros()).y.abs() > 1.0 - 1e-9);
        assert_eq!(least_spread(&[], &Vec3::zeros()).norm(), 1.0);
    }
}
