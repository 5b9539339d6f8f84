//! Limb axes: from an extremity towards the body's centre, the level rings of the surface
//! distance give a first axis; plane sections across that axis give the centres and girths
//! that the joints are read from.

use super::body::{Axis, Feature, MAX_STEPS};
use super::geodesic::Field;
use super::rings::rings;
use super::section::{Piece, Slicer, around};
use super::surface::Surface;
use crate::geom::{Real, Vec3};
use crate::landmarks::Plane;

/// One cross-section of a limb.
#[derive(Debug, Clone)]
pub struct Cut {
    /// Distance along the axis from the extremity.
    pub s: Real,
    /// Centre of the section piece.
    pub center: Vec3,
    /// Unit axis direction (towards the body).
    pub dir: Vec3,
    /// Girth of the piece.
    pub girth: Real,
    /// The section piece.
    pub piece: Piece,
}

/// A traced limb.
#[derive(Debug, Clone)]
pub struct Limb {
    /// The extremity's vertex.
    pub tip: u32,
    /// Ring centroids from the extremity inward (the rough axis).
    pub rough: Vec<Vec3>,
    /// Ring perimeters parallel to `rough`.
    pub rough_perimeter: Vec<Real>,
    /// Sections across the axis from the extremity inward, every `step`, up to where the limb
    /// joins the body (the last cut is the first that no longer goes around the limb alone).
    pub cuts: Vec<Cut>,
}

/// Traces the limb whose extremity is `field`'s source, towards `seed`, with sections every
/// `step`.
pub fn trace(s: &Surface, field: &Field, seed: u32, step: Real) -> Limb {
    let path = field.path_to(seed);
    let max = field.dist[seed as usize];
    let r = rings(s, field, &path, step, max);
    let rough: Vec<Vec3> = r.iter().map(|x| x.centroid).collect();
    let rough_perimeter: Vec<Real> = r.iter().map(|x| x.perimeter).collect();
    let axis = resample(&smooth(&rough, 2), step);
    let h = s.height();
    // Only the limb and what is near it can meet the cuts.
    let tris: Vec<u32> = (0..s.triangles.len() as u32)
        .filter(|&t| {
            s.triangles[t as usize]
                .iter()
                .any(|&i| field.dist[i as usize] <= max)
        })
        .collect();
    let overall = match (axis.first(), axis.last()) {
        (Some(a), Some(b)) => (b - a).try_normalize(1e-12).unwrap_or(Vec3::y()),
        _ => Vec3::y(),
    };
    let slicer = Slicer::new(s, overall, step, Some(&tris));
    let reach = 0.15 * h;
    let mut cuts: Vec<Cut> = Vec::new();
    for i in 0..axis.len() {
        let a = axis[i.saturating_sub(2)];
        let b = axis[(i + 2).min(axis.len() - 1)];
        let Some(dir) = (b - a).try_normalize(1e-12) else {
            continue;
        };
        let plane = Plane {
            point: axis[i],
            normal: dir,
        };
        let pieces = slicer.pieces(s, &plane, &axis[i], reach);
        let Some(k) = around(&pieces, &axis[i]) else {
            continue;
        };
        let piece = pieces[k].clone();
        cuts.push(Cut {
            s: i as Real * step,
            center: piece.centroid,
            dir,
            girth: piece.girth,
            piece,
        });
    }
    Limb {
        tip: field.source,
        rough,
        rough_perimeter,
        cuts,
    }
}

/// Where (fraction of the height above the lowest point) a leg's side is read: on the thigh,
/// above the knee (about 0.28 of the height) and below the crotch (about 0.45 on adults, 0.4 on
/// children). Legs closed past the vertical cross at the feet, so the toe tips that label the
/// legs may lie on the wrong side; the thighs stay on their own side of the body.
pub const THIGH_HEIGHT: Real = 0.36;

/// The lateral position (x, detector frame: left is +X) of `limb`'s section centre nearest
/// to height `y`; `None` when it has no sections.
pub fn x_at_height(limb: &Limb, y: Real) -> Option<Real> {
    limb.cuts
        .iter()
        .min_by(|a, b| (a.center.y - y).abs().total_cmp(&(b.center.y - y).abs()))
        .map(|c| c.center.x)
}

/// Whether two limbs labelled left then right (by their extremities) are the other way round
/// at height `y`: the left one's section lies right of the right one's.
pub fn crossed(limbs: &[Limb; 2], y: Real) -> bool {
    match (x_at_height(&limbs[0], y), x_at_height(&limbs[1], y)) {
        (Some(l), Some(r)) => l < r,
        _ => false,
    }
}

/// Moving average over `2 w + 1` points (shorter at the ends).
pub fn smooth(p: &[Vec3], w: usize) -> Vec<Vec3> {
    (0..p.len())
        .map(|i| {
            let (a, b) = (i.saturating_sub(w), (i + w).min(p.len().saturating_sub(1)));
            p[a..=b].iter().sum::<Vec3>() / (b - a + 1) as Real
        })
        .collect()
}

/// Points every `step` of arc length along the polyline `p` (starting at its first point).
pub fn resample(p: &[Vec3], step: Real) -> Vec<Vec3> {
    let mut out = Vec::new();
    if p.is_empty() {
        return out;
    }
    if step.is_nan() || step <= 0.0 {
        return vec![p[0]];
    }
    out.push(p[0]);
    let mut carry = 0.0;
    for w in p.windows(2) {
        let seg = (w[1] - w[0]).norm();
        if seg <= 0.0 {
            continue;
        }
        let mut t = step - carry;
        while t <= seg && out.len() < MAX_STEPS {
            out.push(w[0] + (w[1] - w[0]) * (t / seg));
            t += step;
        }
        carry = seg - (t - step);
    }
    out
}

/// The distance along the limb at which the section plane passes through `p`: the first cut
/// (past `from`) whose plane has `p` behind it, interpolated; extrapolated past the last cut.
pub fn plane_crossing(limb: &Limb, p: &Vec3, from: Real) -> Real {
    let mut prev: Option<(Real, Real)> = None;
    for c in limb.cuts.iter().filter(|c| c.s >= from) {
        let ahead = (p - c.center).dot(&c.dir);
        if ahead <= 0.0 {
            return match prev {
                Some((s0, a0)) => s0 + (c.s - s0) * a0 / (a0 - ahead),
                None => c.s + ahead,
            };
        }
        prev = Some((c.s, ahead));
    }
    prev.map_or(from, |(s, a)| s + a)
}

/// Where the axis rises to height `y` (interpolated; extrapolated along the
/// last cuts when it never gets there).
fn height_crossing(limb: &Limb, y: Real) -> Option<Real> {
    let c = &limb.cuts;
    c.windows(2)
        .find_map(|w| {
            let (a, b) = (w[0].center.y - y, w[1].center.y - y);
            (a <= 0.0 && b >= 0.0 && b > a).then(|| w[0].s + (w[1].s - w[0].s) * (-a) / (b - a))
        })
        .or_else(|| {
            let n = c.len();
            (n >= 2).then(|| {
                let (p, q) = (&c[n - 2], &c[n - 1]);
                let dy = q.center.y - p.center.y;
                if dy.abs() < 1e-12 {
                    q.s
                } else {
                    q.s + (y - q.center.y) * (q.s - p.s) / dy
                }
            })
        })
}

/// An arm's axis and features: hand tip, wrist and shoulder (from [`super::profile`]), up to
/// past the plane through the armpit.
pub fn arm_axis(limb: &Limb, axilla: &Vec3, wrist: Real, shoulder: Real) -> Axis {
    let root = plane_crossing(limb, axilla, wrist);
    let end = root.max(shoulder);
    let keep: Vec<&Cut> = limb.cuts.iter().filter(|c| c.s <= end).collect();
    Axis {
        points: keep.iter().map(|c| c.center).collect(),
        s: keep.iter().map(|c| c.s).collect(),
        features: vec![
            (Feature::Tip, 0.0),
            (Feature::Wrist, wrist),
            (Feature::Shoulder, shoulder),
        ],
    }
}

/// A leg's axis and features: toe tip, ankle, calf and knee (from [`super::profile`]), and
/// the crotch level (where the axis rises to 2% of the height below the crotch).
pub fn leg_axis(limb: &Limb, crotch_y: Real, h: Real, [ankle, calf, knee]: [Real; 3]) -> Axis {
    let level = height_crossing(limb, crotch_y - 0.02 * h).unwrap_or(knee + 0.2 * h);
    let keep: Vec<&Cut> = limb.cuts.iter().filter(|c| c.s <= level).collect();
    Axis {
        points: keep.iter().map(|c| c.center).collect(),
        s: keep.iter().map(|c| c.s).collect(),
        features: vec![
            (Feature::Tip, 0.0),
            (Feature::Ankle, ankle),
            (Feature::Calf, calf),
            (Feature::Knee, knee),
            (Feature::CrotchLevel, level),
        ],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::landmarks::auto::section::Piece;

    /// A limb whose section centres run straight from `from` to `to` in ten steps.
    fn limb(from: Vec3, to: Vec3) -> Limb {
        let cuts = (0..=10)
            .map(|i| {
                let f = Real::from(i) / 10.0;
                let center = from + (to - from) * f;
                Cut {
                    s: f,
                    center,
                    dir: Vec3::y(),
                    girth: 0.3,
                    piece: Piece {
                        points: Vec::new(),
                        closed: true,
                        centroid: center,
                        girth: 0.3,
                    },
                }
            })
            .collect();
        Limb {
            tip: 0,
            rough: Vec::new(),
            rough_perimeter: Vec::new(),
            cuts,
        }
    }

    #[test]
    fn legs_crossed_at_the_feet_are_told_by_their_thighs() {
        // Feet crossed: the left-labelled tip (+X) belongs to the leg whose thigh is at -X.
        let crossed_legs = [
            limb(Vec3::new(0.04, 0.0, 0.0), Vec3::new(-0.1, 1.0, 0.0)),
            limb(Vec3::new(-0.04, 0.0, 0.0), Vec3::new(0.1, 1.0, 0.0)),
        ];
        assert!(crossed(&crossed_legs, THIGH_HEIGHT));
        assert!((x_at_height(&crossed_legs[0], 0.5).unwrap() + 0.03).abs() < 1e-9);
        // Spread: each foot on its thigh's side.
        let spread = [
            limb(Vec3::new(0.2, 0.0, 0.0), Vec3::new(0.1, 1.0, 0.0)),
            limb(Vec3::new(-0.2, 0.0, 0.0), Vec3::new(-0.1, 1.0, 0.0)),
        ];
        assert!(!crossed(&spread, THIGH_HEIGHT));
        assert!(!crossed(
            &[
                limb(Vec3::zeros(), Vec3::y()),
                Limb {
                    cuts: Vec::new(),
                    ..limb(Vec3::zeros(), Vec3::y())
                }
            ],
            0.5
        ));
    }
}
