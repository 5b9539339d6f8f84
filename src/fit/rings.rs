//! Contour markers that compare like with like.
//!
//! A contour marker pins a limb's or the torso's axis: the centre of the reference's ring
//! against the centre of the example's. That only holds when both contours go all the way
//! round. Sidecars written for a coarse mesh often list a few vertices on one side of the body
//! (the MakeHuman low-poly reference's chest is five vertices across the front of the chest,
//! 12 cm in front of the ring's centre), and comparing that arc's centre with a full ring's
//! pulls the spine and neck off by centimetres and twists them. So when the reference's side
//! is an arc and the example's a ring, the arc is completed into the whole plane section of
//! the reference's mesh, through the arc, square to the ring's plane, and its centre is the
//! section's length-weighted centre. The section is kept as weights of mesh-edge end
//! vertices, so it follows the skinned mesh exactly as a vertex ring does.

use crate::geom::{Real, Vec3};
use crate::landmarks::Plane;
use crate::landmarks::auto::section::{Crossing, edge_loops};

/// Largest gap (radians) between the directions of consecutive contour points seen from their
/// centre, in their plane, for the contour to count as going round (a ring). Five points
/// spread round a limb leave gaps near 72 degrees; an arc along one side leaves one gap of
/// about 180.
const MAX_GAP: Real = 2.4;

/// Fewest points for a contour to be judged a ring or an arc at all.
const MIN_RING_POINTS: usize = 4;

/// The least-squares plane of `points` when they go round their centre; `None` for an arc (or
/// too few points to tell).
pub fn ring_plane(points: &[Vec3]) -> Option<Plane> {
    if points.len() < MIN_RING_POINTS {
        return None;
    }
    let plane = Plane::fit(points)?;
    let u = any_perpendicular(&plane.normal);
    let v = plane.normal.cross(&u);
    let mut angles: Vec<Real> = points
        .iter()
        .map(|p| {
            let d = p - plane.point;
            d.dot(&v).atan2(d.dot(&u))
        })
        .collect();
    angles.sort_by(Real::total_cmp);
    let wrap = angles[0] + std::f64::consts::TAU - angles[angles.len() - 1];
    let gap = angles.windows(2).map(|w| w[1] - w[0]).fold(wrap, Real::max);
    (gap < MAX_GAP).then_some(plane)
}

fn any_perpendicular(n: &Vec3) -> Vec3 {
    let a = if n.x.abs() < 0.9 {
        Vec3::x()
    } else {
        Vec3::y()
    };
    n.cross(&a).normalize()
}

/// The whole section of a mesh by the plane through the centre of `arc` with `normal`: the
/// connected piece nearest the arc's points, as weights on mesh vertices (summing to 1) whose
/// weighted sum is the piece's length-weighted centre. `None` when the plane misses the mesh.
pub fn complete(
    positions: &[Vec3],
    triangles: &[[u32; 3]],
    arc: &[Vec3],
    normal: &Vec3,
) -> Option<Vec<(u32, Real)>> {
    if arc.is_empty() {
        return None;
    }
    let plane = Plane {
        point: arc.iter().sum::<Vec3>() / arc.len() as Real,
        normal: normal.normalize(),
    };
    let pieces = edge_loops(positions, triangles.iter().copied(), &plane);
    let spread = |piece: &[Crossing]| -> Real {
        let pts: Vec<Vec3> = piece.iter().map(|c| c.point(positions)).collect();
        arc.iter()
            .map(|q| {
                pts.iter()
                    .map(|p| (p - q).norm_squared())
                    .fold(Real::INFINITY, Real::min)
            })
            .sum()
    };
    let (piece, closed) = pieces
        .iter()
        .min_by(|a, b| spread(&a.0).total_cmp(&spread(&b.0)))?;
    if piece.len() < 3 {
        return None;
    }
    // Each segment of the piece gives half its length to each of its two points, so the
    // centre does not lean towards where the mesh is dense.
    let pts: Vec<Vec3> = piece.iter().map(|c| c.point(positions)).collect();
    let n = pts.len();
    let mut w = vec![0.0; n];
    let segments = if *closed { n } else { n - 1 };
    for i in 0..segments {
        let j = (i + 1) % n;
        let l = (pts[j] - pts[i]).norm();
        w[i] += l / 2.0;
        w[j] += l / 2.0;
    }
    let total: Real = w.iter().sum();
    if total <= 0.0 {
        return None;
    }
    let mut out: Vec<(u32, Real)> = Vec::with_capacity(2 * n);
    for (c, wi) in piece.iter().zip(&w) {
        let wi = wi / total;
        out.push((c.a, wi * (1.0 - c.t)));
        out.push((c.b, wi * c.t));
    }
    out.sort_by_key(|e| e.0);
    out.dedup_by(|later, first| {
        if later.0 == first.0 {
            first.1 += later.1;
            true
        } else {
            false
        }
    });
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The weighted sum of `positions` by `weights` (as [`complete`] returns them; the fit
    /// reads a marker's position the same way, `markers::position`).
    fn centre(weights: &[(u32, Real)], positions: &[Vec3]) -> Vec3 {
        weights
            .iter()
            .map(|&(v, w)| positions[v as usize] * w)
            .sum()
    }

    /// A closed cylinder of radius `r` along y from 0 to 1, `k` vertices round, 11 rings.
    fn cylinder(r: Real, k: usize) -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let mut pos = Vec::new();
        for j in 0..=10 {
            for i in 0..k {
                let a = std::f64::consts::TAU * i as Real / k as Real;
                pos.push(Vec3::new(r * a.cos(), j as Real / 10.0, r * a.sin()));
            }
        }
        let mut tris = Vec::new();
        for j in 0..10u32 {
            for i in 0..k as u32 {
                let (a, b) = (j * k as u32 + i, j * k as u32 + (i + 1) % k as u32);
                let (c, d) = (a + k as u32, b + k as u32);
                tris.push([a, b, c]);
                tris.push([b, d, c]);
            }
        }
        (pos, tris)
    }

    #[test]
    fn an_arc_is_not_a_ring_and_a_ring_is() {
        let at = |deg: Real| {
            let a = deg.to_radians();
            Vec3::new(a.cos(), 0.3, a.sin())
        };
        let ring: Vec<Vec3> = (0..10).map(|i| at(36.0 * i as Real)).collect();
        let arc: Vec<Vec3> = (0..10).map(|i| at(60.0 + 6.0 * i as Real)).collect();
        assert!(ring_plane(&ring[..3]).is_none(), "too few points to tell");
        assert!(ring_plane(&ring).is_some());
        assert!(ring_plane(&arc).is_none());
    }

    #[test]
    fn completing_an_arc_finds_the_axis() {
        let (pos, tris) = cylinder(0.1, 24);
        // An arc across the front, tilted a little: its own centre is 8 cm off the axis.
        let arc: Vec<Vec3> = [60.0f64, 75.0, 90.0, 105.0, 120.0]
            .iter()
            .map(|d| {
                let a = d.to_radians();
                Vec3::new(0.1 * a.cos(), 0.42 + 0.01 * a.cos(), 0.1 * a.sin())
            })
            .collect();
        let own = arc.iter().sum::<Vec3>() / 5.0;
        assert!(
            own.z > 0.08,
            "the arc's own centre is off the axis: {own:?}"
        );
        let w = complete(&pos, &tris, &arc, &Vec3::y()).expect("the plane cuts the cylinder");
        let sum: Real = w.iter().map(|e| e.1).sum();
        assert!((sum - 1.0).abs() < 1e-12, "weights sum to {sum}");
        let c = centre(&w, &pos);
        assert!(
            c.x.abs() < 1e-9 && c.z.abs() < 1e-9 && (c.y - own.y).abs() < 1e-9,
            "{c:?}"
        );
        // The weights follow the mesh: move it and the centre moves with it.
        let moved: Vec<Vec3> = pos.iter().map(|p| p + Vec3::new(0.5, 0.0, -0.2)).collect();
        let c2 = centre(&w, &moved);
        assert!((c2 - c - Vec3::new(0.5, 0.0, -0.2)).norm() < 1e-12);
    }

    #[test]
    fn a_plane_that_misses_gives_nothing() {
        let (pos, tris) = cylinder(0.1, 12);
        let far = vec![Vec3::new(0.0, 5.0, 0.0); 3];
        assert!(complete(&pos, &tris, &far, &Vec3::y()).is_none());
    }
}
