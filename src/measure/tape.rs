//! The tape measure: which piece of a cross-section a contour's tape goes around, and taking
//! the tape off a place where the plane cuts two body parts as one (a thigh plane passing
//! above the crotch goes around both legs).

use super::section::{Piece, closed_length, convex_hull, in_plane, inside_hull, plane_axes};
use crate::geom::{Real, Vec3};
use crate::landmarks::Plane;

/// Where the smooth surface through the mesh crosses a plane over one piece of its section.
pub type SmoothCrossings<'a> = dyn Fn(&Plane, &Piece) -> Vec<Vec3> + 'a;

/// How much farther (m) than the nearest piece another piece may pass from a contour and
/// still be the one the tape goes around.
const PIECE_SLACK: Real = 0.015;

/// How near (m) another contour's centre must be to the plane for the tape to be checked
/// against it: the half-width of the band of triangles a reference's girth cuts.
const REACH: Real = 0.08;

/// Shifts (m) of the plane along its normal tried, each way, to take a tape off a joint; the
/// band of triangles a reference's girth cuts is 8 cm either side of its plane.
const SHIFTS: [Real; 5] = [0.0025, 0.005, 0.01, 0.02, 0.04];

/// Halvings of the last shift bracket: the tape ends within 0.04 m / 2^8 = 0.16 mm of where the
/// parts separate, so the girth changes continuously as a body moves through the joint.
const BISECTIONS: usize = 8;

/// One contour's tape.
pub(super) struct Tape<'a> {
    /// The contour's points.
    pub points: &'a [Vec3],
    /// The plane the girth is taken in.
    pub plane: Plane,
    /// The body axis the contour goes around (two points), when known.
    pub axis: Option<(Vec3, Vec3)>,
    /// Centres of the other contours, those of body parts not joined to this one: the tape
    /// must not go around any of them that lies within [`REACH`] of its plane (the other leg).
    pub others: Vec<Vec3>,
}

impl Tape<'_> {
    /// The girth (m): the perimeter of the convex hull of the piece the tape goes around.
    ///
    /// When that piece also goes around another contour's centre, the plane has cut through a joint
    /// where two parts meet: the tape moves along the plane's normal, the shortest way, to
    /// where the parts separate (as a tailor measures a thigh just below the crotch). With no
    /// such place within the band, the girth is taken where the contour is.
    ///
    /// `pieces` cuts the body with a plane (the mesh's own section, for finding the piece and
    /// where the parts separate); `smooth` gives the points where the smooth surface through
    /// the mesh crosses the plane over one of those pieces, whose hull is the girth. Without
    /// it, the girth is the hull of the flat section.
    pub fn girth(
        &self,
        pieces: impl Fn(&Plane) -> Vec<Piece>,
        smooth: Option<&SmoothCrossings<'_>>,
    ) -> Option<Real> {
        // The section at the contour's own plane is where most tapes stay: cut it once.
        let here = pieces(&self.plane);
        let flat = |p: &Plane| -> Vec<Vec<Vec3>> {
            if *p == self.plane {
                here.iter().map(|q| q.points.clone()).collect()
            } else {
                pieces(p).into_iter().map(|q| q.points).collect()
            }
        };
        let shift = self.shift(&flat);
        let Some(smooth) = smooth else {
            return self.at(shift, &flat).0;
        };
        let plane = Plane {
            point: self.plane.point + self.plane.normal * shift,
            normal: self.plane.normal,
        };
        let ps = if shift == 0.0 { here } else { pieces(&plane) };
        let points: Vec<Vec3> = self
            .points
            .iter()
            .map(|p| p + plane.normal * shift)
            .collect();
        let inside = self.axis.and_then(|(a, b)| crossing(a, b, &plane));
        let i = choose_index(&ps, &points, &plane, inside.as_ref())?;
        let around = smooth(&plane, &ps[i]);
        Some(closed_length(&convex_hull(&in_plane(&around, &plane))))
    }

    /// How far along the plane's normal the tape must move to go around this part alone (0
    /// when it does where it is, or when no place within the band does).
    fn shift(&self, pieces: &impl Fn(&Plane) -> Vec<Vec<Vec3>>) -> Real {
        // With no other part to keep out (a torso's tape), nothing can be merged.
        if self.others.is_empty() {
            return 0.0;
        }
        let (_, merged) = self.at(0.0, pieces);
        if !merged {
            return 0.0;
        }
        let mut inner = 0.0;
        for step in SHIFTS {
            for dir in [1.0, -1.0] {
                let (gs, m) = self.at(dir * step, pieces);
                if m || gs.is_none() {
                    continue;
                }
                // The parts separate between `a` (joined) and `b` (apart).
                let (mut a, mut b) = (dir * inner, dir * step);
                for _ in 0..BISECTIONS {
                    let mid = 0.5 * (a + b);
                    match self.at(mid, pieces) {
                        (Some(_), false) => b = mid,
                        _ => a = mid,
                    }
                }
                return b;
            }
            inner = step;
        }
        0.0
    }

    /// The girth with the plane shifted by `s` along its normal, and whether the tape then
    /// goes around another contour too.
    fn at(&self, s: Real, pieces: &impl Fn(&Plane) -> Vec<Vec<Vec3>>) -> (Option<Real>, bool) {
        let plane = Plane {
            point: self.plane.point + self.plane.normal * s,
            normal: self.plane.normal,
        };
        let ps = pieces(&plane);
        let shifted: Vec<Vec3>;
        let points = if s == 0.0 {
            self.points
        } else {
            shifted = self.points.iter().map(|p| p + plane.normal * s).collect();
            &shifted
        };
        let inside = self.axis.and_then(|(a, b)| crossing(a, b, &plane));
        let Some(hull) = choose(&ps, points, &plane, inside.as_ref()) else {
            return (None, false);
        };
        let merged = self.others.iter().any(|c| {
            plane.distance(c).abs() <= REACH && inside_hull(&hull, in_plane(&[*c], &plane)[0])
        });
        (Some(closed_length(&hull)), merged)
    }
}

/// Where the line through `a` and `b` crosses `plane`.
fn crossing(a: Vec3, b: Vec3, plane: &Plane) -> Option<Vec3> {
    let d = (b - a).dot(&plane.normal);
    if d.abs() < 1e-9 {
        return None;
    }
    Some(a + (b - a) * ((plane.point - a).dot(&plane.normal) / d))
}

/// The convex hull (in `plane`'s coordinates) of the section piece a contour's `points` go
/// around.
///
/// With `inside` (a point on the body's axis in the plane), the tape goes around the smallest
/// piece whose hull contains it: the neck, not a fold under the chin nor the head and shoulders
/// cut together. Otherwise, among the pieces passing near the points (the nearest one, and any
/// within [`PIECE_SLACK`] more), the largest; an arm beside the waist stays out either way.
pub(super) fn choose<P: AsRef<[Vec3]>>(
    pieces: &[P],
    points: &[Vec3],
    plane: &Plane,
    inside: Option<&Vec3>,
) -> Option<Vec<[Real; 2]>> {
    let i = choose_index(pieces, points, plane, inside)?;
    Some(convex_hull(&in_plane(pieces[i].as_ref(), plane)))
}

/// Which of `pieces` [`choose`] picks.
pub(super) fn choose_index<P: AsRef<[Vec3]>>(
    pieces: &[P],
    points: &[Vec3],
    plane: &Plane,
    inside: Option<&Vec3>,
) -> Option<usize> {
    // Hulls are made only for the pieces a choice looks at (a band holds other limbs too).
    let hulls: Vec<std::cell::OnceCell<Vec<[Real; 2]>>> =
        pieces.iter().map(|_| std::cell::OnceCell::new()).collect();
    let hull =
        |i: usize| hulls[i].get_or_init(|| convex_hull(&in_plane(pieces[i].as_ref(), plane)));
    // The largest (or, with `smallest`, the smallest) of the pieces `it` yields.
    let pick = |it: &mut dyn Iterator<Item = usize>, smallest: bool| {
        it.map(|i| (closed_length(hull(i)), i))
            .reduce(|a, b| if (b.0 < a.0) == smallest { b } else { a })
            .map(|(_, i)| i)
    };
    if let Some(c) = inside {
        let c2 = in_plane(&[*c], plane)[0];
        let (u, v) = plane_axes(plane);
        let around = pick(
            &mut (0..pieces.len()).filter(|&i| {
                // A piece whose extent does not hold the point cannot go around it.
                let (mut lo, mut hi) = ([Real::INFINITY; 2], [Real::NEG_INFINITY; 2]);
                for q in pieces[i].as_ref() {
                    let d = q - plane.point;
                    let x = [d.dot(&u), d.dot(&v)];
                    for k in 0..2 {
                        lo[k] = lo[k].min(x[k]);
                        hi[k] = hi[k].max(x[k]);
                    }
                }
                (0..2).all(|k| lo[k] <= c2[k] && c2[k] <= hi[k]) && inside_hull(hull(i), c2)
            }),
            true,
        );
        if around.is_some() {
            return around;
        }
    }
    // Distance of a piece from the contour: the mean over (at most SAMPLE of) its points of
    // the nearest point of the piece.
    let stride = points.len().div_ceil(SAMPLE).max(1);
    let sample: Vec<&Vec3> = points.iter().step_by(stride).collect();
    let dist: Vec<Real> = pieces
        .iter()
        .map(|piece| {
            sample
                .iter()
                .map(|c| {
                    piece
                        .as_ref()
                        .iter()
                        .map(|q| (q - *c).norm_squared())
                        .fold(Real::INFINITY, Real::min)
                        .sqrt()
                })
                .sum::<Real>()
                / sample.len().max(1) as Real
        })
        .collect();
    let best = dist.iter().copied().fold(Real::INFINITY, Real::min);
    pick(
        &mut (0..pieces.len()).filter(|&i| dist[i] <= best + PIECE_SLACK),
        false,
    )
}

/// Most contour points whose distance to a piece is averaged (evenly spaced through them).
const SAMPLE: usize = 8;

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    fn circle(cx: Real, r: Real, y: Real) -> Vec<Vec3> {
        (0..64)
            .map(|i| {
                let a = i as Real / 64.0 * TAU;
                Vec3::new(cx + r * a.cos(), y, r * a.sin())
            })
            .collect()
    }

    /// Two legs of radius 0.08 m at x = +-0.1 that join into one piece above y = `crotch`.
    fn trousers(crotch: Real) -> impl Fn(&Plane) -> Vec<Vec<Vec3>> {
        move |p: &Plane| {
            let y = p.point.y;
            if y < crotch {
                vec![circle(0.1, 0.08, y), circle(-0.1, 0.08, y)]
            } else {
                let mut both = circle(0.1, 0.08, y);
                both.extend(circle(-0.1, 0.08, y));
                vec![both]
            }
        }
    }

    /// Sections as pieces without triangles.
    fn pieces(f: impl Fn(&Plane) -> Vec<Vec<Vec3>>) -> impl Fn(&Plane) -> Vec<Piece> {
        move |p: &Plane| {
            f(p).into_iter()
                .map(|points| Piece {
                    points,
                    triangles: Vec::new(),
                })
                .collect()
        }
    }

    fn left_thigh(y: Real) -> Tape<'static> {
        Tape {
            points: &[],
            plane: Plane {
                point: Vec3::new(0.1, y, 0.0),
                normal: Vec3::y(),
            },
            axis: Some((Vec3::new(0.1, 0.1, 0.0), Vec3::new(0.1, -0.4, 0.0))),
            others: vec![Vec3::new(-0.1, y - 0.02, 0.0)],
        }
    }

    #[test]
    fn a_thigh_cut_above_the_crotch_is_measured_just_below_it() {
        let leg = TAU * 0.08;
        let below = left_thigh(-0.01)
            .girth(pieces(trousers(0.0)), None)
            .unwrap();
        assert!((below - leg).abs() < 1e-3 * leg, "{below} vs {leg}");
        // Cut 1 cm above the crotch: the plane alone goes around both legs (0.9 m).
        let joined = Tape {
            others: Vec::new(),
            ..left_thigh(0.01)
        }
        .girth(pieces(trousers(0.0)), None)
        .unwrap();
        assert!(joined > 1.5 * leg, "{joined}");
        // The tape moves down to where the legs part: one leg, continuously.
        for y in [0.001, 0.01, 0.03] {
            let g = left_thigh(y).girth(pieces(trousers(0.0)), None).unwrap();
            assert!((g - leg).abs() < 1e-3 * leg, "at {y}: {g} vs {leg}");
        }
        // Beyond the search (no place apart within 4 cm), the girth stays where it was cut.
        let far = left_thigh(0.2).girth(pieces(trousers(0.0)), None).unwrap();
        assert!(far > 1.5 * leg, "{far}");
    }

    #[test]
    fn contours_beside_the_piece_or_far_from_the_plane_do_not_move_the_tape() {
        let mut t = left_thigh(-0.05);
        t.others.push(Vec3::new(0.5, -0.05, 0.0));
        t.others.push(Vec3::new(0.1, -0.5, 0.0));
        let g = t.girth(pieces(trousers(0.0)), None).unwrap();
        assert!((g - TAU * 0.08).abs() < 1e-3);
    }
}
