//! Plane sections of the detector's surface, split into connected pieces, with the triangles
//! binned along one direction so that many parallel or nearly parallel cuts stay cheap.

use super::body::MAX_STEPS;
use super::surface::Surface;
use crate::geom::{Real, Vec3};
use crate::landmarks::Plane;
use crate::measure::section::girth;
use std::collections::HashMap;

/// One connected piece of a section.
#[derive(Debug, Clone)]
pub struct Piece {
    /// Where mesh edges cross the plane, in order along the piece.
    pub points: Vec<Vec3>,
    /// True when the piece is a closed loop (the last point joins the first).
    pub closed: bool,
    /// Mean of the points.
    pub centroid: Vec3,
    /// Tape-measure girth: perimeter of the convex hull in the plane.
    pub girth: Real,
}

impl Piece {
    fn new(points: Vec<Vec3>, closed: bool, plane: &Plane) -> Piece {
        let centroid = points.iter().sum::<Vec3>() / points.len().max(1) as Real;
        let girth = girth(&points, plane);
        Piece {
            points,
            closed,
            centroid,
            girth,
        }
    }

    /// Length along the piece (including the closing segment of a loop).
    pub fn length(&self) -> Real {
        let open: Real = self.points.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
        match (self.closed, self.points.first(), self.points.last()) {
            (true, Some(a), Some(b)) => open + (a - b).norm(),
            _ => open,
        }
    }

    /// `n` points evenly spaced along the piece (on the surface: every segment of a section
    /// lies in a triangle).
    pub fn resample(&self, n: usize) -> Vec<Vec3> {
        let mut pts = self.points.clone();
        if self.closed
            && let Some(&first) = pts.first()
        {
            pts.push(first);
        }
        let total: Real = pts.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
        if pts.len() < 2 || total <= 0.0 || n == 0 {
            return self.points.iter().take(n).copied().collect();
        }
        let count = if self.closed { n } else { n.max(2) - 1 };
        let step = total / count as Real;
        let mut out = Vec::with_capacity(n);
        let (mut i, mut run) = (0usize, 0.0);
        for k in 0..n {
            let target = k as Real * step;
            while i + 2 < pts.len() && run + (pts[i + 1] - pts[i]).norm() < target {
                run += (pts[i + 1] - pts[i]).norm();
                i += 1;
            }
            let seg = (pts[i + 1] - pts[i]).norm();
            let f = if seg > 0.0 {
                ((target - run) / seg).clamp(0.0, 1.0)
            } else {
                0.0
            };
            out.push(pts[i] + (pts[i + 1] - pts[i]) * f);
        }
        out
    }

    /// The smallest distance from `p` to one of the piece's points.
    pub fn distance(&self, p: &Vec3) -> Real {
        self.points
            .iter()
            .map(|q| (q - p).norm_squared())
            .fold(Real::INFINITY, Real::min)
            .sqrt()
    }

    /// True when the closed piece winds around `p` (which lies in or near the piece's plane):
    /// the angles subtended by its segments, seen from `p` in the piece's plane, add up to a
    /// full turn.
    pub fn encloses(&self, p: &Vec3) -> bool {
        let n = match Plane::fit(&self.points) {
            Some(pl) => pl.normal,
            None => return false,
        };
        let m = self.points.len();
        let mut turn = 0.0;
        for i in 0..m {
            let a = self.points[i] - p;
            let b = self.points[(i + 1) % m] - p;
            turn += a.cross(&b).dot(&n).atan2(a.dot(&b));
        }
        turn.abs() > std::f64::consts::PI
    }

    /// Largest distance of a point from the centroid.
    pub fn radius(&self) -> Real {
        self.points
            .iter()
            .map(|q| (q - self.centroid).norm_squared())
            .fold(0.0, Real::max)
            .sqrt()
    }
}

/// Triangles binned by their extent along one axis.
#[derive(Debug, Clone)]
pub struct Slicer {
    axis: Vec3,
    lo: Real,
    step: Real,
    bins: Vec<Vec<u32>>,
}

impl Slicer {
    /// Bins `triangles` (a subset of the surface's, by index; all when `None`) along unit
    /// `axis` with bins of width `step`.
    pub fn new(s: &Surface, axis: Vec3, step: Real, triangles: Option<&[u32]>) -> Slicer {
        let all: Vec<u32>;
        let ids = match triangles {
            Some(t) => t,
            None => {
                all = (0..s.triangles.len() as u32).collect();
                &all
            }
        };
        let span = |t: u32| {
            let d = s.triangles[t as usize].map(|i| s.positions[i as usize].dot(&axis));
            (d[0].min(d[1]).min(d[2]), d[0].max(d[1]).max(d[2]))
        };
        let lo = ids
            .iter()
            .map(|&t| span(t).0)
            .fold(Real::INFINITY, Real::min);
        let hi = ids
            .iter()
            .map(|&t| span(t).1)
            .fold(Real::NEG_INFINITY, Real::max);
        // At most MAX_STEPS bins: a zero or tiny step makes one wide bin, not endless ones.
        let step = if step > 0.0 && (hi - lo) / step < MAX_STEPS as Real {
            step
        } else {
            ((hi - lo) / MAX_STEPS as Real).max(Real::MIN_POSITIVE)
        };
        let n = if lo.is_finite() && hi.is_finite() {
            (((hi - lo) / step).floor() as usize + 1).min(MAX_STEPS + 1)
        } else {
            0
        };
        let mut bins = vec![Vec::new(); n];
        for &t in ids {
            let (a, b) = span(t);
            let (i0, i1) = (((a - lo) / step) as usize, ((b - lo) / step) as usize);
            for bin in &mut bins[i0.min(n - 1)..=i1.min(n - 1)] {
                bin.push(t);
            }
        }
        Slicer {
            axis,
            lo,
            step,
            bins,
        }
    }

    /// The pieces of the section by `plane`, from the triangles in the bins that `plane`
    /// can meet: all its points within `reach` of `center` (the plane may be tilted from
    /// the binning axis).
    pub fn pieces(&self, s: &Surface, plane: &Plane, center: &Vec3, reach: Real) -> Vec<Piece> {
        if self.bins.is_empty() {
            return Vec::new();
        }
        // Along the binning axis, the plane's points within `reach` of the centre span at most
        // `reach * sin(tilt)` either side of the centre's coordinate.
        let cos = plane.normal.dot(&self.axis).abs().min(1.0);
        let half = reach * (1.0 - cos * cos).sqrt() + self.step;
        let c = center.dot(&self.axis);
        let n = self.bins.len();
        let i0 = (((c - half - self.lo) / self.step).floor().max(0.0) as usize).min(n - 1);
        let i1 = (((c + half - self.lo) / self.step).floor().max(0.0) as usize).min(n - 1);
        let mut ids: Vec<u32> = self.bins[i0..=i1].iter().flatten().copied().collect();
        ids.sort_unstable();
        ids.dedup();
        let tris = ids.into_iter().filter_map(|t| {
            let tri = s.triangles[t as usize];
            let near = tri
                .iter()
                .any(|&i| (s.positions[i as usize] - center).norm_squared() <= reach * reach);
            near.then_some(tri)
        });
        loops(&s.positions, tris, plane)
            .into_iter()
            .filter(|(p, _)| p.len() >= 3)
            .map(|(p, closed)| Piece::new(p, closed, plane))
            .collect()
    }
}

/// Where the mesh edge from vertex `a` to vertex `b` crosses a plane: at `a + (b - a) * t`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Crossing {
    /// The edge's first vertex.
    pub a: u32,
    /// The edge's second vertex.
    pub b: u32,
    /// Fraction of the way from `a` to `b`.
    pub t: Real,
}

impl Crossing {
    /// The crossing point on a mesh with `positions`.
    pub fn point(&self, positions: &[Vec3]) -> Vec3 {
        let (pa, pb) = (positions[self.a as usize], positions[self.b as usize]);
        pa + (pb - pa) * self.t
    }
}

/// The section of `triangles` by `plane` as ordered pieces (points, closed?): every mesh edge
/// crossing the plane gives a point, every triangle crossed joins two of them.
pub fn loops(
    positions: &[Vec3],
    triangles: impl Iterator<Item = [u32; 3]>,
    plane: &Plane,
) -> Vec<(Vec<Vec3>, bool)> {
    edge_loops(positions, triangles, plane)
        .into_iter()
        .map(|(c, closed)| (c.iter().map(|x| x.point(positions)).collect(), closed))
        .collect()
}

/// As [`loops`], with each point kept as the mesh edge it lies on, so that the section can
/// follow the mesh when its vertices move (a skinned reference's contour ring).
pub fn edge_loops(
    positions: &[Vec3],
    triangles: impl Iterator<Item = [u32; 3]>,
    plane: &Plane,
) -> Vec<(Vec<Crossing>, bool)> {
    let mut index: HashMap<(u32, u32), usize> = HashMap::new();
    let mut points: Vec<Crossing> = Vec::new();
    let mut links: Vec<[usize; 2]> = Vec::new();
    let link = |a: usize, b: usize, links: &mut Vec<[usize; 2]>| {
        for (x, y) in [(a, b), (b, a)] {
            if links.len() <= x {
                links.resize(x + 1, [usize::MAX; 2]);
            }
            let l = &mut links[x];
            if l[0] == usize::MAX {
                l[0] = y;
            } else if l[1] == usize::MAX {
                l[1] = y;
            }
        }
    };
    for t in triangles {
        let p = t.map(|i| positions[i as usize]);
        let d = p.map(|q| plane.distance(&q));
        let mut ends = [0usize; 2];
        let mut m = 0;
        for k in 0..3 {
            let (a, b) = (k, (k + 1) % 3);
            // Half-open test so a vertex exactly on the plane counts on one side only.
            if (d[a] < 0.0) != (d[b] < 0.0) && m < 2 {
                let key = (t[a].min(t[b]), t[a].max(t[b]));
                ends[m] = *index.entry(key).or_insert_with(|| {
                    let f = d[a] / (d[a] - d[b]);
                    points.push(Crossing {
                        a: t[a],
                        b: t[b],
                        t: f,
                    });
                    points.len() - 1
                });
                m += 1;
            }
        }
        if m == 2 && ends[0] != ends[1] {
            link(ends[0], ends[1], &mut links);
        }
    }
    links.resize(points.len(), [usize::MAX; 2]);
    let mut seen = vec![false; points.len()];
    let mut out = Vec::new();
    // Open chains first (start at an end), then the loops that remain.
    let ends: Vec<usize> = (0..points.len())
        .filter(|&i| links[i][1] == usize::MAX)
        .collect();
    let walk = |start: usize, seen: &mut Vec<bool>| -> (Vec<usize>, bool) {
        let mut chain = vec![start];
        seen[start] = true;
        let (mut prev, mut cur) = (usize::MAX, start);
        loop {
            let next = links[cur]
                .iter()
                .copied()
                .find(|&n| n != usize::MAX && n != prev && !seen[n]);
            match next {
                Some(n) => {
                    seen[n] = true;
                    chain.push(n);
                    prev = cur;
                    cur = n;
                }
                None => {
                    let closed = chain.len() > 2 && links[cur].contains(&start);
                    return (chain, closed);
                }
            }
        }
    };
    for start in ends.into_iter().chain(0..points.len()) {
        if seen[start] {
            continue;
        }
        let (chain, closed) = walk(start, &mut seen);
        out.push((chain.into_iter().map(|i| points[i]).collect(), closed));
    }
    out
}

/// Among `pieces` (of a section by a plane through `p`), the one that goes around `p`: the
/// widest closed piece enclosing it; when none does, the piece passing nearest to it.
pub fn around(pieces: &[Piece], p: &Vec3) -> Option<usize> {
    let enclosing = pieces
        .iter()
        .enumerate()
        .filter(|(_, q)| q.closed && q.encloses(p))
        .max_by(|a, b| a.1.girth.total_cmp(&b.1.girth))
        .map(|(i, _)| i);
    enclosing.or_else(|| {
        pieces
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.distance(p).total_cmp(&b.1.distance(p)))
            .map(|(i, _)| i)
    })
}

#[cfg(test)]
mod tests {
    use super::super::fixtures::Build;
    use super::*;

    /// Two open vertical tubes of radius `r`, 1 m tall, centred at x = -0.3 and x = +0.3 (a
    /// body's legs, 24 sides, 20 rows each).
    fn legs(r: Real) -> Surface {
        let mut b = Build::default();
        let left = b.tube(Vec3::new(-0.3, 0.0, 0.0), [r, r], 1.0, 24, 20);
        let right = b.tube(Vec3::new(0.3, 0.0, 0.0), [r, r], 1.0, 24, 20);
        // Joined by one thin triangle at the top (one body: the largest piece is kept).
        let (a, c) = (Build::ring(left, 24, 12, 20), Build::ring(right, 24, 0, 20));
        b.triangles.push([a, c, c + 1]);
        Surface::new(&b.mesh()).unwrap()
    }

    fn level(y: Real) -> Plane {
        Plane {
            point: Vec3::new(0.0, y, 0.0),
            normal: Vec3::y(),
        }
    }

    #[test]
    fn a_level_cut_gives_one_closed_piece_per_tube_with_its_girth() {
        let s = legs(0.1);
        let slicer = Slicer::new(&s, Vec3::y(), 0.05, None);
        let pieces = slicer.pieces(&s, &level(0.52), &Vec3::new(0.0, 0.52, 0.0), 1.0);
        assert_eq!(pieces.len(), 2);
        // The hull of a 24-gon inscribed in the circle: 2 n r sin(pi / n).
        let hull = 2.0 * 24.0 * 0.1 * (std::f64::consts::PI / 24.0).sin();
        for p in &pieces {
            assert!(p.closed);
            assert!((p.girth - hull).abs() < 1e-6, "{}", p.girth);
            assert!((p.length() - hull).abs() < 1e-6);
            assert!((p.centroid.x.abs() - 0.3).abs() < 1e-3 && (p.radius() - 0.1).abs() < 1e-3);
        }
        // Out of reach, or above the body: nothing.
        let far = slicer.pieces(&s, &level(0.52), &Vec3::new(3.0, 0.52, 0.0), 0.5);
        assert!(far.is_empty());
        assert!(
            slicer
                .pieces(&s, &level(1.5), &Vec3::new(0.0, 1.5, 0.0), 1.0)
                .is_empty()
        );
    }

    #[test]
    fn the_piece_around_a_point_is_the_one_enclosing_it_else_the_nearest() {
        let s = legs(0.1);
        let slicer = Slicer::new(&s, Vec3::y(), 0.05, None);
        let pieces = slicer.pieces(&s, &level(0.3), &Vec3::new(0.0, 0.3, 0.0), 1.0);
        let left = Vec3::new(0.3, 0.3, 0.0);
        let k = around(&pieces, &left).unwrap();
        assert!(pieces[k].encloses(&left) && pieces[k].centroid.x > 0.0);
        // Between the tubes no piece encloses the point: the nearer one is taken.
        let k = around(&pieces, &Vec3::new(-0.05, 0.3, 0.0)).unwrap();
        assert!(!pieces[k].encloses(&Vec3::new(-0.05, 0.3, 0.0)) && pieces[k].centroid.x < 0.0);
        assert_eq!(around(&[], &left), None);
    }

    #[test]
    fn a_tilted_cut_is_found_from_the_bins_it_crosses_and_resampled_evenly() {
        let s = legs(0.1);
        let slicer = Slicer::new(&s, Vec3::y(), 0.05, None);
        let tilt: Real = 0.4;
        let plane = Plane {
            point: Vec3::new(0.3, 0.5, 0.0),
            normal: Vec3::new(tilt.sin(), tilt.cos(), 0.0),
        };
        let pieces = slicer.pieces(&s, &plane, &plane.point, 0.2);
        let k = around(&pieces, &plane.point).unwrap();
        let p = &pieces[k];
        // An ellipse: the tube's radius across, r / cos(tilt) along the tilt.
        assert!(
            p.closed && p.radius() > 0.1 / tilt.cos() - 2e-3,
            "{}",
            p.radius()
        );
        let ring = p.resample(12);
        assert_eq!(ring.len(), 12);
        let gaps: Vec<Real> = (0..12)
            .map(|i| (ring[(i + 1) % 12] - ring[i]).norm())
            .collect();
        let mean = gaps.iter().sum::<Real>() / 12.0;
        assert!(
            gaps.iter().all(|g| (g - mean).abs() < 0.25 * mean),
            "{gaps:?}"
        );
        assert!(ring.iter().all(|q| plane.distance(q).abs() < 1e-9));
    }
}
