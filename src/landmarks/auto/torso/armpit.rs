//! The armpits: the height where each arm joins the torso's horizontal sections, and the
//! armpit point itself (the top of the gap between arm and torso).
//!
//! Two signs of an arm joining, whichever comes first from the hips up:
//! - the torso section's side moves out by more than [`ARM_JUMP`] over [`ARM_WINDOW`] of
//!   height (an arm raised towards level is cut along its length the moment it joins);
//! - a separate section piece beside the torso (the arm, cut across) is absorbed by the
//!   torso's: an arm hanging close to the body joins with a jump no larger than its own
//!   width, which for a slim arm is under [`ARM_JUMP`].

use super::Slice;
use crate::geom::{Real, Vec3};
use crate::landmarks::Plane;
use crate::landmarks::auto::section::{Piece, Slicer};
use crate::landmarks::auto::surface::Surface;
use crate::landmarks::auto::torso::first_down_facing;

/// How far (fraction of the height) the torso section's side may move out over
/// [`ARM_WINDOW`] of height before it counts as an arm joining: more than the chest widens
/// over that height (about 0.02), less than a raised arm's section along its length.
pub const ARM_JUMP: Real = 0.05;

/// The height (fraction of the body's) over which the torso section's side is compared.
pub const ARM_WINDOW: Real = 0.03;

/// Where (fraction of the height above the crotch) the search for the armpits starts: above
/// the hips, whose widening over the thighs is no arm.
pub const ARMPIT_SEARCH_START: Real = 0.1;

/// How far below the join (fraction of the height) the torso and the arm are cut apart to
/// find the gap between them: a hanging arm's armpit is a narrow crease, a few sections deep.
const BELOW_JOIN: Real = 0.03;

/// How far below that cut (fraction of the height) the rays towards the armpit start.
const RAY_START_BELOW: Real = 0.02;

/// How far (fraction of the height) the rays reach: the armpit lies within a hand's width of
/// the join.
const RAY_REACH: Real = 0.15;

/// Spacing (fraction of the height) of the front-to-back fan of rays, of which the highest
/// downward-facing hit is the armpit.
const RAY_SPACING: Real = 0.005;

/// Rays either side of the gap's depth.
const RAY_FAN: i32 = 4;

/// Without an arm piece to find the gap from, the gap is taken this far (fraction of the
/// height) beyond the torso's side.
const GAP_FALLBACK: Real = 0.01;

/// Confidence of an armpit placed at the join height when no ray found the crease.
const FALLBACK_CONFIDENCE: Real = 0.5;

/// A separate piece of a torso section beside the torso on one side: its inner edge
/// (distance beyond the torso's centre along that side, signed) and centroid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Beside {
    /// `sign * x` of the piece's point nearest the torso.
    pub inner: Real,
    /// The piece's centroid.
    pub centroid: Vec3,
}

/// The closed piece of `pieces` (other than the torso's, index `torso`) nearest the torso on
/// `side` (0 left, +X): an arm cut across, where one hangs beside the body.
pub fn beside(pieces: &[Piece], torso: usize, side: usize) -> Option<Beside> {
    let sign = side_sign(side);
    let t = &pieces[torso];
    let cx = sign * t.centroid.x;
    pieces
        .iter()
        .enumerate()
        .filter(|(i, p)| *i != torso && p.closed && sign * p.centroid.x > cx)
        .map(|(_, p)| Beside {
            inner: p
                .points
                .iter()
                .map(|q| sign * q.x)
                .fold(Real::INFINITY, Real::min),
            centroid: p.centroid,
        })
        .min_by(|a, b| a.inner.total_cmp(&b.inner))
}

/// +1 for the left side (+X), -1 for the right.
fn side_sign(side: usize) -> Real {
    if side == 0 { 1.0 } else { -1.0 }
}

/// The height on each side where the arm joins the torso's sections (`None` where it never
/// does), from `start` up.
pub fn join_heights(slices: &[Slice], start: Real, h: Real) -> [Option<Real>; 2] {
    [0, 1].map(|side| join_height(slices, start, h, side))
}

fn join_height(slices: &[Slice], start: Real, h: Real, side: usize) -> Option<Real> {
    let sign = side_sign(side);
    for (i, sl) in slices.iter().enumerate() {
        if sl.y < start || i == 0 {
            continue;
        }
        let below = slices[..i]
            .iter()
            .rev()
            // The window is a whole number of slice steps, and the slices' heights are sums
            // of steps: without the slack, rounding (which changes with the mesh's scale)
            // decided whether the slice a window below counted, and moved the armpits 4-5 mm.
            .find(|b| b.y <= sl.y - ARM_WINDOW * h + 1e-9 * h)
            .unwrap_or(&slices[0]);
        let out = sign * (sl.x_range[side] - below.x_range[side]);
        if out > ARM_JUMP * h {
            return Some(below.y);
        }
        // The piece beside the torso just below is gone, and the torso now reaches over
        // where it was: absorbed.
        let prev = &slices[i - 1];
        if let Some(arm) = prev.beside[side] {
            let still = sl.beside[side].is_some_and(|b| {
                (b.centroid - arm.centroid).norm() < (arm.inner - sign * prev.piece.centroid.x)
            });
            if !still && sign * sl.x_range[side] >= arm.inner {
                return Some(prev.y);
            }
        }
    }
    None
}

/// The armpit on `side` (0 left, +X): the highest downward-facing surface above the gap
/// between the torso and the arm, just below the height `ya` where they join.
pub fn find_axilla(
    s: &Surface,
    slicer: &Slicer,
    slices: &[Slice],
    side: usize,
    ya: Real,
    h: Real,
) -> (Vec3, Real) {
    let sign = side_sign(side);
    // A little below the join the torso and the arm are separate pieces.
    let yb = ya - BELOW_JOIN * h;
    let sl = Slice::nearest(slices, yb).expect("slices exist");
    let plane = Plane {
        point: sl.piece.centroid,
        normal: Vec3::y(),
    };
    let pieces = slicer.pieces(s, &plane, &plane.point, super::SECTION_REACH * h);
    let side_x = sign * sl.x_range[side];
    // The torso's side point, and the nearest point of another piece beyond it.
    let torso_side = sl
        .piece
        .points
        .iter()
        .copied()
        .max_by(|a, b| (sign * a.x).total_cmp(&(sign * b.x)))
        .unwrap_or(plane.point);
    let arm_point = pieces
        .iter()
        .filter(|p| (p.centroid - sl.piece.centroid).norm() > 1e-9)
        .flat_map(|p| p.points.iter().copied())
        .filter(|p| sign * p.x > side_x)
        .min_by(|a, b| {
            (a - torso_side)
                .norm_squared()
                .total_cmp(&(b - torso_side).norm_squared())
        });
    let gap = match arm_point {
        Some(a) => (a + torso_side) / 2.0,
        None => torso_side + Vec3::new(sign * GAP_FALLBACK * h, 0.0, 0.0),
    };
    let mut best: Option<Vec3> = None;
    for k in -RAY_FAN..=RAY_FAN {
        let from = Vec3::new(
            gap.x,
            yb - RAY_START_BELOW * h,
            gap.z + k as Real * RAY_SPACING * h,
        );
        if let Some((p, _)) = first_down_facing(s, from, Vec3::y(), RAY_REACH * h)
            && best.is_none_or(|b| p.y > b.y)
        {
            best = Some(p);
        }
    }
    match best {
        Some(p) => (p, 1.0),
        None => (Vec3::new(gap.x, ya, gap.z), FALLBACK_CONFIDENCE),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A square section piece of half-width `r` centred at `(x, y, 0)`.
    fn square(x: Real, y: Real, r: Real) -> Piece {
        let points = vec![
            Vec3::new(x - r, y, -r),
            Vec3::new(x + r, y, -r),
            Vec3::new(x + r, y, r),
            Vec3::new(x - r, y, r),
        ];
        Piece {
            points,
            closed: true,
            centroid: Vec3::new(x, y, 0.0),
            girth: 8.0 * r,
        }
    }

    /// Torso slices of a body of height 1 every 0.01 from 0.5 up; the left arm (a piece of
    /// half-width 0.02 at x = 0.17, beside a torso of half-width 0.14) hangs separate up to
    /// `join` and is part of the torso's section above (`merged`), or ends there (not).
    fn body(join: Real, merged: bool) -> Vec<Slice> {
        (0..40)
            .map(|k| {
                let y = 0.5 + 0.01 * k as Real;
                let arm = y <= join + 1e-9;
                let reach = if !arm && merged { 0.185 } else { 0.14 };
                let piece = square(0.0, y, 0.14);
                let torso = [piece.clone(), square(0.17, y, 0.02)];
                let beside = [
                    if arm {
                        super::beside(&torso, 0, 0)
                    } else {
                        None
                    },
                    None,
                ];
                Slice {
                    y,
                    piece,
                    x_range: [reach, -0.14],
                    beside,
                }
            })
            .collect()
    }

    #[test]
    fn a_hanging_arm_joins_where_its_piece_is_absorbed() {
        let slices = body(0.7, true);
        let [left, right] = join_heights(&slices, 0.55, 1.0);
        // The torso's side moves out by 0.045 at once: less than ARM_JUMP, so only the
        // absorbed piece tells.
        assert_eq!(left, Some(0.7));
        assert_eq!(right, None);
    }

    #[test]
    fn an_arm_that_ends_beside_the_torso_does_not_join() {
        let slices = body(0.7, false);
        assert_eq!(join_heights(&slices, 0.55, 1.0), [None, None]);
    }

    #[test]
    fn a_raised_arm_joins_where_the_side_jumps_out() {
        let mut slices = body(0.0, false);
        for sl in slices.iter_mut().filter(|s| s.y > 0.8) {
            sl.x_range[1] = -0.4;
        }
        let [_, right] = join_heights(&slices, 0.55, 1.0);
        let below = right.expect("joins");
        assert!((below - (0.81 - ARM_WINDOW)).abs() < 0.011, "{below}");
    }

    #[test]
    fn the_piece_beside_is_the_nearest_closed_one_on_that_side() {
        let pieces = [
            square(0.0, 1.0, 0.1),
            square(0.3, 1.0, 0.02),
            square(0.15, 1.0, 0.02),
            square(-0.2, 1.0, 0.02),
        ];
        let b = beside(&pieces, 0, 0).unwrap();
        assert!((b.inner - 0.13).abs() < 1e-12);
        let b = beside(&pieces, 0, 1).unwrap();
        assert!((b.inner - 0.18).abs() < 1e-12);
    }
}
