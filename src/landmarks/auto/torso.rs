//! The torso and head by horizontal sections from the crotch up: the crotch itself (the first
//! downward-facing surface straight above the gap between the legs), the armpits (where an arm
//! joins the tracked torso section), the neck (the bottom of the narrowest sections between
//! shoulders and head top).

mod armpit;

use super::body::{Axis, Feature, MAX_STEPS};
use super::limbs::Limb;
use super::section::{Piece, Slicer, around};
use super::surface::Surface;
use crate::error::{Error, Result};
use crate::geom::{Real, Vec3};
use crate::landmarks::Plane;
pub use armpit::Beside;

/// One horizontal section of the torso, neck or head.
#[derive(Debug, Clone)]
pub struct Slice {
    /// Height.
    pub y: Real,
    /// The section piece that goes around the body's axis.
    pub piece: Piece,
    /// Leftmost (+X) and rightmost extent of the piece.
    pub x_range: [Real; 2],
    /// The separate piece beside the torso on each side (left, right): an arm cut across.
    pub beside: [Option<Beside>; 2],
}

impl Slice {
    /// The slice of `slices` nearest height `y`; `None` when there are none.
    pub fn nearest(slices: &[Slice], y: Real) -> Option<&Slice> {
        slices
            .iter()
            .min_by(|a, b| (a.y - y).abs().total_cmp(&(b.y - y).abs()))
    }
}

/// The torso's features.
#[derive(Debug, Clone)]
pub struct Torso {
    /// Sections every `step` from just above the crotch to the head top.
    pub slices: Vec<Slice>,
    /// The crotch: the first downward-facing surface point above the gap between the legs.
    pub crotch: Vec3,
    /// Where the crotch ray starts: between the legs, at a third of the height.
    pub gap: Vec3,
    /// How sure the crotch is: 1 when found above the legs' gap.
    pub crotch_confidence: Real,
    /// The armpits, left then right: the top of the gap between arm and torso.
    pub axillae: [Vec3; 2],
    /// How sure each armpit is: 1 when a ray from the gap found it, less for a fallback.
    pub axilla_confidence: [Real; 2],
    /// Height of the neck: the bottom of the sections at most [`NECK_PLATEAU`] times as wide
    /// as the narrowest one.
    pub neck_y: Real,
    /// Heights below and above the narrowest neck section where the girth reaches 1.25 times
    /// its own.
    pub neck_ends: [Real; 2],
    /// Head top height.
    pub top_y: Real,
    /// Girth-weighted mean of the section centres above the jaw: the head's centre.
    pub head_center: Vec3,
    /// Girth-weighted mean depth (z) of the sections in the lowest 8% of the height above the
    /// crotch: where the crotch ray is cast from front to back.
    pub crotch_depth: Real,
}

/// How far (fraction of the height) a horizontal section reaches from the torso's axis:
/// past the shoulders and a hanging arm, short of the far side of a T-pose's arms.
pub const SECTION_REACH: Real = 0.4;

/// Where (fraction of the height above the lowest point) the ray up to the crotch starts:
/// between the thighs, below any crotch (at about 0.45 of the height on adults and children).
const CROTCH_RAY_START: Real = 0.3;

/// The neck is looked for at least this far (fraction of the height) above the higher armpit,
/// past the shoulders' slope.
const NECK_ABOVE_ARMPIT: Real = 0.02;

/// ... and at least this far below the head top, short of the skull's narrowing crown.
const NECK_BELOW_TOP: Real = 0.08;

/// The torso sections whose depth places the crotch ray: this much of the height above the
/// crotch (the lower belly and buttocks).
const CROTCH_DEPTH_BAND: Real = 0.08;

/// A surface faces down along a ray when its normal's component against the ray exceeds
/// this (about 17 degrees of slope): the crotch and the armpit, not a thigh's side.
const FACING_DOWN: Real = 0.3;

/// Analyzes the torso of `s` given the two traced legs (left, right).
///
/// # Errors
/// [`Error::Invalid`] when no surface lies above the gap between the legs or the torso
/// sections do not reach the head.
pub fn analyze(s: &Surface, legs: [&Limb; 2], step: Real) -> Result<Torso> {
    let h = s.height();
    let y0 = s.y_range[0];
    let (crotch, gap) = find_crotch(s, legs, y0 + CROTCH_RAY_START * h)?;
    let slicer = Slicer::new(s, Vec3::y(), step, None);
    let mut slices: Vec<Slice> = Vec::new();
    let mut center = crotch + Vec3::new(0.0, step, 0.0);
    let mut y = crotch.y + step;
    for _ in 0..MAX_STEPS {
        if y >= s.y_range[1] - 0.5 * step {
            break;
        }
        let plane = Plane {
            point: Vec3::new(center.x, y, center.z),
            normal: Vec3::y(),
        };
        let pieces = slicer.pieces(s, &plane, &plane.point, SECTION_REACH * h);
        if let Some(k) = around(&pieces, &plane.point) {
            let beside = [0, 1].map(|side| armpit::beside(&pieces, k, side));
            let piece = pieces[k].clone();
            let (lo, hi) = piece
                .points
                .iter()
                .fold((Real::INFINITY, Real::NEG_INFINITY), |(a, b), p| {
                    (a.min(p.x), b.max(p.x))
                });
            center = piece.centroid;
            slices.push(Slice {
                y,
                piece,
                x_range: [hi, lo],
                beside,
            });
        }
        y += step;
    }
    if slices.len() < 20 {
        return Err(Error::invalid(
            "automatic landmarks",
            "the torso could not be followed from the crotch to the head",
            "the detector needs a standing humanoid with +Y up; check the model's orientation",
        ));
    }
    let top_y = s.y_range[1];
    let axilla_y = armpit::join_heights(&slices, crotch.y + armpit::ARMPIT_SEARCH_START * h, h);
    let mut axillae = [Vec3::zeros(); 2];
    let mut axilla_confidence = [1.0; 2];
    for side in 0..2 {
        let Some(ya) = axilla_y[side] else {
            return Err(Error::invalid(
                "automatic landmarks",
                format!(
                    "the {} arm never joins the torso's sections",
                    ["left", "right"][side]
                ),
                "the detector needs the arms away from the body in an A- or T-pose",
            ));
        };
        (axillae[side], axilla_confidence[side]) =
            armpit::find_axilla(s, &slicer, &slices, side, ya, h);
    }
    let above = axillae[0].y.max(axillae[1].y) + NECK_ABOVE_ARMPIT * h;
    let narrowest = slices
        .iter()
        .filter(|sl| sl.y > above && sl.y < top_y - NECK_BELOW_TOP * h)
        .min_by(|a, b| a.piece.girth.total_cmp(&b.piece.girth))
        .map(|sl| sl.y)
        .ok_or_else(|| {
            Error::invalid(
                "automatic landmarks",
                "no neck between the shoulders and the head top",
                "the detector needs a standing humanoid with +Y up",
            )
        })?;
    let neck_y = neck_ends(&slices, narrowest, NECK_PLATEAU)[0];
    let neck_ends = neck_ends(&slices, narrowest, NECK_END);
    let mean = |lo: Real, hi: Real| {
        let (mut c, mut w) = (Vec3::zeros(), 0.0);
        for sl in slices.iter().filter(|sl| sl.y >= lo && sl.y <= hi) {
            c += sl.piece.centroid * sl.piece.girth;
            w += sl.piece.girth;
        }
        c / w.max(Real::MIN_POSITIVE)
    };
    let head_center = mean(neck_ends[1], top_y);
    let crotch_depth = mean(crotch.y, crotch.y + CROTCH_DEPTH_BAND * h).z;
    Ok(Torso {
        neck_ends,
        slices,
        crotch,
        gap,
        crotch_confidence: 1.0,
        axillae,
        axilla_confidence,
        neck_y,
        top_y,
        head_center,
        crotch_depth,
    })
}

/// How much wider than the neck a section is where the neck ends (shoulders below, jaw above).
const NECK_END: Real = 1.25;

/// Sections at most this much wider than the narrowest are the neck's column: the neck is
/// placed at its bottom, where the girth below the narrowest section first reaches this many
/// times its own (interpolated between sections, so that it moves smoothly with the shape). Most necks widen both ways from a clear narrowest section, and their
/// column is a section or two; a heavy neck narrows all the way up to a jaw hardly wider than
/// it (`makehuman-wide`'s `wide_006`: 51 cm at its base, 46 cm under the chin), and its
/// narrowest section is under the chin, 5 cm above the ISO 8559 neck girth.
const NECK_PLATEAU: Real = 1.1;

/// Heights below and above `neck_y` where the slices' girth first reaches `factor` times the
/// girth there (interpolated; the neck's height when never reached).
fn neck_ends(slices: &[Slice], neck_y: Real, factor: Real) -> [Real; 2] {
    let Some(i) = slices.iter().position(|s| s.y >= neck_y) else {
        return [neck_y, neck_y];
    };
    let g = factor * slices[i].piece.girth;
    let cross = |a: &Slice, b: &Slice| {
        let (ga, gb) = (a.piece.girth, b.piece.girth);
        let f = if (gb - ga).abs() > 1e-12 {
            (g - ga) / (gb - ga)
        } else {
            0.0
        };
        a.y + (b.y - a.y) * f.clamp(0.0, 1.0)
    };
    let mut below = neck_y;
    for k in (1..=i).rev() {
        if slices[k - 1].piece.girth >= g {
            below = cross(&slices[k], &slices[k - 1]);
            break;
        }
    }
    let mut above = neck_y;
    for k in i..slices.len().saturating_sub(1) {
        if slices[k + 1].piece.girth >= g {
            above = cross(&slices[k], &slices[k + 1]);
            break;
        }
    }
    [below, above]
}

/// The centre of a leg's section nearest to height `y` (its last cut if none is near).
fn leg_center_at(leg: &Limb, y: Real) -> Option<Vec3> {
    leg.cuts
        .iter()
        .min_by(|a, b| (a.center.y - y).abs().total_cmp(&(b.center.y - y).abs()))
        .map(|c| c.center)
}

/// The first downward-facing surface point straight above `from` (rays re-cast past upward
/// or sideways facing hits, so touching thighs do not stop them).
/// Returns the point and how many other surfaces the ray passed first.
pub fn first_down_facing(s: &Surface, from: Vec3, dir: Vec3, max: Real) -> Option<(Vec3, usize)> {
    let mut o = from;
    let mut travelled = 0.0;
    for skipped in 0..16 {
        let hit = s.bvh.ray_within(&o, &dir, max - travelled)?;
        let p = o + dir * hit.t;
        let n = s.bvh.face_normal(hit.triangle).unwrap_or(Vec3::zeros());
        if n.dot(&dir) < -FACING_DOWN {
            return Some((p, skipped));
        }
        o = p + dir * 1e-6;
        travelled += hit.t + 1e-6;
    }
    None
}

/// Rays either side (in depth) of the first one when looking for the crotch.
const CROTCH_FAN: u8 = 3;

/// Spacing (fraction of the height) of those rays.
const CROTCH_FAN_SPACING: Real = 0.01;

/// The crotch: the first downward-facing surface above the midpoint of the legs at height
/// `y_start`.
fn find_crotch(s: &Surface, legs: [&Limb; 2], y_start: Real) -> Result<(Vec3, Vec3)> {
    let (Some(l), Some(r)) = (
        leg_center_at(legs[0], y_start),
        leg_center_at(legs[1], y_start),
    ) else {
        return Err(Error::invalid(
            "automatic landmarks",
            "the legs could not be followed",
            "the detector needs a standing humanoid with +Y up",
        ));
    };
    let m = (l + r) / 2.0;
    let h = s.height();
    // Thighs that touch or press into each other can leave no straight way up from the
    // midpoint; a few rays either side in depth find the crotch then.
    (0..=2 * CROTCH_FAN)
        .find_map(|k| {
            let dz = if k % 2 == 0 { 1.0 } else { -1.0 } * Real::from(k.div_ceil(2));
            let from = Vec3::new(m.x, y_start, m.z + dz * CROTCH_FAN_SPACING * h);
            first_down_facing(s, from, Vec3::y(), h).map(|(p, _)| (p, from))
        })
        .ok_or_else(|| {
            Error::invalid(
                "automatic landmarks",
                "no surface above the gap between the legs",
                "the detector needs a standing humanoid with the legs apart and +Y up",
            )
        })
}

/// The torso's axis: slice centres by height, with the crotch, mean armpit, neck and head top
/// heights.
pub fn axis(t: &Torso) -> Axis {
    let armpit = (t.axillae[0].y + t.axillae[1].y) / 2.0;
    Axis {
        points: t.slices.iter().map(|s| s.piece.centroid).collect(),
        s: t.slices.iter().map(|s| s.y).collect(),
        features: vec![
            (Feature::Crotch, t.crotch.y),
            (Feature::Armpit, armpit),
            (Feature::Neck, t.neck_y),
            (Feature::NeckBase, t.neck_ends[0]),
            (Feature::Jaw, t.neck_ends[1]),
            (Feature::Top, t.top_y),
        ],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A slice at height `y` whose piece has girth `g`.
    fn slice(y: Real, g: Real) -> Slice {
        let r = g / 8.0;
        let points = vec![
            Vec3::new(-r, y, -r),
            Vec3::new(r, y, -r),
            Vec3::new(r, y, r),
            Vec3::new(-r, y, r),
        ];
        Slice {
            y,
            piece: Piece {
                points,
                closed: true,
                centroid: Vec3::new(0.0, y, 0.0),
                girth: g,
            },
            x_range: [r, -r],
            beside: [None, None],
        }
    }

    #[test]
    fn the_neck_ends_where_the_girth_reaches_the_factor() {
        // Girth 0.4 at the neck (y = 1.0), growing by 0.1 per 0.1 of height either way.
        let slices: Vec<Slice> = (0..11)
            .map(|k| {
                let y = 0.5 + 0.1 * k as Real;
                slice(y, 0.4 + (y - 1.0).abs())
            })
            .collect();
        let [below, above] = neck_ends(&slices, 1.0, NECK_END);
        // 1.25 x 0.4 = 0.5: 0.1 below and above the neck.
        assert!((below - 0.9).abs() < 1e-9, "{below}");
        assert!((above - 1.1).abs() < 1e-9, "{above}");
    }

    #[test]
    fn the_neck_is_the_bottom_of_its_narrow_column() {
        // A clear narrowest section at 1.0 (girth 0.4, 0.3 wider per unit of height): 1.1 times
        // it, 0.44, is 0.04 / 0.3 below.
        let clear: Vec<Slice> = (0..11)
            .map(|k| {
                let y = 0.5 + 0.1 * k as Real;
                slice(y, 0.4 + 0.3 * (y - 1.0).abs())
            })
            .collect();
        assert!((neck_ends(&clear, 1.0, NECK_PLATEAU)[0] - (1.0 - 0.04 / 0.3)).abs() < 1e-9);
        // A neck narrowing slowly up to 1.0 (0.15 per unit of height): 0.04 / 0.15 below.
        let heavy: Vec<Slice> = (0..11)
            .map(|k| {
                let y = 0.5 + 0.1 * k as Real;
                slice(y, 0.4 + 0.15 * (1.0 - y).abs())
            })
            .collect();
        assert!((neck_ends(&heavy, 1.0, NECK_PLATEAU)[0] - (1.0 - 0.04 / 0.15)).abs() < 1e-9);
    }

    #[test]
    fn a_neck_that_never_widens_ends_at_itself() {
        let slices: Vec<Slice> = (0..5).map(|k| slice(k as Real * 0.1, 0.4)).collect();
        assert_eq!(neck_ends(&slices, 0.2, NECK_END), [0.2, 0.2]);
    }

    #[test]
    fn the_nearest_slice_is_the_closest_in_height() {
        let slices: Vec<Slice> = (0..5).map(|k| slice(k as Real * 0.1, 0.4)).collect();
        let s = Slice::nearest(&slices, 0.26).unwrap();
        assert!((s.y - 0.3).abs() < 1e-12);
        assert!(Slice::nearest(&[], 0.0).is_none());
    }
}
