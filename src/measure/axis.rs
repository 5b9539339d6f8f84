//! The plane a tape is taken in, as ISO 8559 measures: across the limb's own axis for a limb,
//! across the body's axis for the torso and the neck, through the contour's centre.
//!
//! A contour's own least-squares plane is not steady enough: a coarse mesh has no vertices on
//! the plane a girth is meant in, so its rings are five or six vertices on one side of the
//! limb, whose plane leans 13 degrees (median, up to 70) from the dense ring's. The limb's
//! axis is found on the surface itself: the line through the centres of the sections a little
//! way either side of the contour, refined twice. It is the same on any mesh of the same body,
//! whatever its resolution, which is what makes a girth a property of the body.

use super::section::{closed_length, plane_axes};
use super::tape::choose;
use crate::geom::{Real, Vec3};
use crate::landmarks::{CONTOUR_NAMES, Plane};
use std::sync::OnceLock;

/// How far either side of a contour (in multiples of its radius) the limb's axis is sampled:
/// far enough that the two centres fix a direction, near enough to stay on the limb's own
/// segment (the ankle ring is 1.5 cm above the foot).
const AXIS_REACH: Real = 0.45;
/// Bounds (m) of that distance: a wrist's 1 cm, a thigh's 2.5 cm (further and a thigh's upper
/// section meets the other leg).
const AXIS_REACH_RANGE: (Real, Real) = (0.008, 0.025);
/// Largest tilt (radians, each way about each of two axes) of the neck's tape from the line
/// from the neck's base to the head top.
const NECK_TILT: Real = 0.35;
/// The spread (radians) of the first samples of the neck's search, and the rounds it takes.
const NECK_STEP: Real = 0.1;
const NECK_ROUNDS: usize = 3;
/// A section either side of a limb's contour whose girth exceeds the contour's by this factor
/// has run into another part: a MakeHuman thigh's section 2.5 cm up, 3-10% fuller than its
/// ring when apart, is 1.8 times it once it reaches the crotch, whose centre then pulled the
/// axis 15 degrees inwards, and a body growing taller flipped between the two (its thigh
/// girth jumped 0.8 cm in steps).
const MERGED_GIRTH: Real = 1.3;
/// Refinements of the axis: each re-cuts the sections across the last estimate (a second
/// pass moves it by under a degree on the MakeHuman bodies).
const AXIS_ITERATIONS: usize = 1;
/// Largest angle (degrees) the limb's axis may take from the landmarks' line: beyond it the
/// sections have left the limb (a hand, the torso) and the landmarks' line is kept.
const MAX_AXIS_TILT: Real = 35.0;
/// Steps of the search for a largest girth (see [`largest_within`]).
const LARGEST_STEPS: usize = 4;

/// The girths that ISO 8559-1 defines as the largest around their part and that are measured
/// so, and how far (m) either side of its contour the tape looks for it: the calf. Where a
/// coarse mesh's ring sits is not where the dense one's does (1.3 cm lower on the MakeHuman
/// low topology); the largest girth near it is the same place on both. (The chest and hips
/// measured at their largest within 1.5 cm agreed less across resolutions: 91.3% of the
/// MakeHuman girths within 1.5 cm instead of 94.3%.)
fn largest_within(name: &str) -> Option<Real> {
    match name {
        "l_calf" | "r_calf" => Some(0.025),
        _ => None,
    }
}

/// Which axis a standard contour's tape runs across.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Part {
    /// Chest, waist, hips: across the body's axis (crotch to the neck), level on a body
    /// standing straight.
    Torso,
    /// The neck: across the neck's own axis, which is where the tape around it is shortest
    /// (see [`narrowest`]).
    Neck,
    /// A limb ring: across the limb's own axis, found on the surface.
    Limb,
}

/// The body axis a contour's tape runs across, as two sets of landmarks (from the mean of the
/// first to the mean of the second), and its part, for the standard contour names.
pub(super) fn contour_axis(name: &str) -> Option<(Part, Vec<String>, Vec<String>)> {
    let (side, base) = match name.split_once('_') {
        Some((s @ ("l" | "r"), rest)) => (s, rest),
        _ => ("", name),
    };
    let l = |n: &str| vec![format!("{side}_{n}")];
    let v = |a: &[&str]| a.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    Some(match base {
        "neck" => (Part::Neck, v(&["throat", "nape"]), v(&["head_top"])),
        "chest" | "waist" | "hips" => (Part::Torso, v(&["crotch"]), v(&["nape", "throat"])),
        "upper_arm" => (Part::Limb, l("shoulder"), l("elbow")),
        "elbow" => (Part::Limb, l("shoulder"), l("wrist")),
        "forearm" | "wrist" => (Part::Limb, l("elbow"), l("wrist")),
        "thigh" | "mid_thigh" => (Part::Limb, l("hip"), l("knee")),
        "knee" => (Part::Limb, l("hip"), l("ankle")),
        "calf" | "ankle" => (Part::Limb, l("knee"), l("ankle")),
        _ => return None,
    })
}

/// The two points of a contour's body axis (the means of its landmark sets), if known.
pub(super) fn axis_line(
    name: &str,
    landmark: &dyn Fn(&str) -> Option<Vec3>,
) -> Option<(Part, Vec3, Vec3)> {
    let (part, from, to) = contour_axis(name)?;
    let m = |names: &[String]| -> Option<Vec3> {
        let p: Option<Vec<Vec3>> = names.iter().map(|n| landmark(n)).collect();
        p.map(|p| p.iter().sum::<Vec3>() / p.len() as Real)
    };
    Some((part, m(&from)?, m(&to)?))
}

/// For a limb's contour, the indices (into [`CONTOUR_NAMES`]) of the contours of body parts
/// not joined to it: those whose body axis shares no landmark with its own (a thigh's tape is
/// checked against the other leg and the torso, not its own knee). A torso's tape goes around
/// the tops of the legs by right, so it is checked against none.
pub(super) fn unjoined(name: &str) -> &'static [bool] {
    static UNJOINED: OnceLock<Vec<Vec<bool>>> = OnceLock::new();
    let table = UNJOINED.get_or_init(|| {
        let axes: Vec<_> = CONTOUR_NAMES.iter().map(|n| contour_axis(n)).collect();
        axes.iter()
            .map(|a| {
                axes.iter()
                    .map(|b| match (a, b) {
                        (Some((_, f, t)), Some((_, g, u))) => {
                            !g.iter().chain(u).any(|n| f.contains(n) || t.contains(n))
                        }
                        _ => false,
                    })
                    .collect()
            })
            .collect()
    });
    let limb = name.starts_with("l_") || name.starts_with("r_");
    match CONTOUR_NAMES.iter().position(|n| *n == name) {
        Some(i) if limb => &table[i],
        _ => &[],
    }
}

fn centroid(pts: &[Vec3]) -> Vec3 {
    pts.iter().sum::<Vec3>() / pts.len().max(1) as Real
}

/// The plane a contour's girth is taken in (see the module's docs): through the centre of its
/// `pts`, across the limb's axis found on the surface (`pieces` cuts it), or across the
/// body's axis for the torso and the neck. A contour that is not one of the standard set, or
/// whose axis landmarks are missing, keeps its own least-squares plane.
pub(super) fn girth_plane(
    name: &str,
    pts: &[Vec3],
    landmark: &dyn Fn(&str) -> Option<Vec3>,
    pieces: &dyn Fn(&Plane) -> Vec<Vec<Vec3>>,
) -> Option<Plane> {
    let Some((part, a, b)) = axis_line(name, landmark) else {
        return Plane::fit(pts);
    };
    let Some(n0) = (b - a).try_normalize(1e-9) else {
        return Plane::fit(pts);
    };
    let point = match part {
        Part::Torso => front_centre(pts, n0, landmark).unwrap_or_else(|| centroid(pts)),
        _ => centroid(pts),
    };
    let normal = match part {
        Part::Torso => n0,
        Part::Neck => narrowest(pts, n0, pieces),
        Part::Limb => limb_axis(pts, n0, AXIS_REACH_RANGE.1, pieces),
    };
    let plane = Plane { point, normal };
    if let Some(reach) = largest_within(name) {
        return Some(largest(pts, plane, reach, pieces));
    }
    Some(plane)
}

/// `plane` moved along its normal, within `reach`, to where the girth of the piece `pts` go
/// around is largest (sampled in [`LARGEST_STEPS`], then the parabola through the best sample
/// and its neighbours).
fn largest(
    pts: &[Vec3],
    plane: Plane,
    reach: Real,
    pieces: &dyn Fn(&Plane) -> Vec<Vec<Vec3>>,
) -> Plane {
    let n = plane.normal;
    let at = |s: Real| {
        let p = Plane {
            point: plane.point + n * s,
            normal: n,
        };
        let shifted: Vec<Vec3> = pts.iter().map(|q| q + n * s).collect();
        piece_centre(&shifted, &p, pieces).map_or(Real::NEG_INFINITY, |(_, g)| g)
    };
    let step = 2.0 * reach / LARGEST_STEPS as Real;
    let s: Vec<Real> = (0..=LARGEST_STEPS)
        .map(|i| -reach + step * i as Real)
        .collect();
    let g: Vec<Real> = s.iter().map(|&x| at(x)).collect();
    let Some(best) = (0..g.len()).max_by(|&a, &b| g[a].total_cmp(&g[b])) else {
        return plane;
    };
    if !g[best].is_finite() {
        return plane;
    }
    let mut shift = s[best];
    if best > 0 && best < LARGEST_STEPS {
        let (a, b, c) = (g[best - 1], g[best], g[best + 1]);
        let den = a - 2.0 * b + c;
        if a.is_finite() && c.is_finite() && den < 0.0 {
            shift += 0.5 * step * (a - c) / den;
        }
    }
    Plane {
        point: plane.point + n * shift,
        normal: n,
    }
}

/// The normal, within [`NECK_TILT`] of `n0`, of the plane through the contour's centre whose
/// section around the neck is shortest: across a tube, the shortest tape is the one square to
/// its axis. The neck is too short to find its axis from sections either side of the ring, as
/// a limb's is: a centimetre below it the trapezius flares, a little above it the jaw begins,
/// and either pulls the centres off the axis (a 52 cm neck was seen).
fn narrowest(pts: &[Vec3], n0: Vec3, pieces: &dyn Fn(&Plane) -> Vec<Vec<Vec3>>) -> Vec3 {
    let c = centroid(pts);
    let (u, v) = plane_axes(&Plane {
        point: c,
        normal: n0,
    });
    let normal = |a: Real, b: Real| {
        let (a, b) = (
            a.clamp(-NECK_TILT, NECK_TILT),
            b.clamp(-NECK_TILT, NECK_TILT),
        );
        (n0 + u * a.tan() + v * b.tan()).normalize()
    };
    let girth = |a: Real, b: Real| {
        let plane = Plane {
            point: c,
            normal: normal(a, b),
        };
        piece_centre(pts, &plane, pieces).map(|(_, g)| g)
    };
    // Coordinate descent: along each tilt in turn, the parabola through the current best and
    // a sample either side, each round at half the spread (about 24 sections where a
    // direction-set search took about 80, to the same girths within 0.1 mm on the MakeHuman
    // necks).
    let mut x = [0.0, 0.0];
    let mut h = NECK_STEP;
    let Some(mut best) = girth(0.0, 0.0) else {
        return n0;
    };
    for _ in 0..NECK_ROUNDS {
        for k in 0..2 {
            let at = |d: Real| {
                let mut y = x;
                y[k] = (y[k] + d).clamp(-NECK_TILT, NECK_TILT);
                (y, girth(y[0], y[1]).unwrap_or(Real::INFINITY))
            };
            let (m, p) = (at(-h), at(h));
            let mut cand = vec![m, p];
            let den = m.1 - 2.0 * best + p.1;
            if den > 0.0 && den.is_finite() {
                let d = (0.5 * h * (m.1 - p.1) / den).clamp(-2.0 * h, 2.0 * h);
                cand.push(at(d));
            }
            for (y, g) in cand {
                if g < best {
                    (x, best) = (y, g);
                }
            }
        }
        h *= 0.5;
    }
    let (a, b) = (x[0], x[1]);
    normal(a, b)
}

/// The centre of the front half of a torso contour's `pts` (those in the forward half of its
/// depth, forward being from the nape to the throat, across the body's axis `up`): where the
/// tape's height is read, as a tailor levels it at the front. A full ring's own centre is not
/// steady: MakeHuman's chest loop leans 3 degrees, so its centre sits 6 mm (sd) off the height of
/// its front from one body to the next, which a coarse mesh's chest, five points across the
/// front, does not follow (on the 24 MakeHuman bodies in both topologies, 92% of the chest
/// girths agree within 1.5 cm at the front's height, 75% at the centre's).
fn front_centre(pts: &[Vec3], up: Vec3, landmark: &dyn Fn(&str) -> Option<Vec3>) -> Option<Vec3> {
    front_half_centre(pts, up, landmark("throat")? - landmark("nape")?)
}

/// The centre of the points of `pts` in the forward half of their depth along `front` (made
/// square to `up`): where a torso tape's height is read ([`front_centre`]).
pub(crate) fn front_half_centre(pts: &[Vec3], up: Vec3, front: Vec3) -> Option<Vec3> {
    let f = (front - up * front.dot(&up)).try_normalize(1e-9)?;
    let depth: Vec<Real> = pts.iter().map(|p| p.dot(&f)).collect();
    let (lo, hi) = depth
        .iter()
        .fold((Real::INFINITY, Real::NEG_INFINITY), |(a, b), &d| {
            (a.min(d), b.max(d))
        });
    let mid = 0.5 * (lo + hi);
    let front: Vec<Vec3> = pts
        .iter()
        .zip(&depth)
        .filter(|(_, d)| **d >= mid)
        .map(|(p, _)| *p)
        .collect();
    (!front.is_empty()).then(|| centroid(&front))
}

/// The centre (of area) of the section piece a contour's `points` go around in `plane`.
fn piece_centre(
    points: &[Vec3],
    plane: &Plane,
    pieces: &dyn Fn(&Plane) -> Vec<Vec<Vec3>>,
) -> Option<(Vec3, Real)> {
    let hull = choose(&pieces(plane), points, plane, None)?;
    let (mut area, mut cx, mut cy) = (0.0, 0.0, 0.0);
    for w in hull.windows(2) {
        let c = w[0][0] * w[1][1] - w[1][0] * w[0][1];
        area += c;
        cx += (w[0][0] + w[1][0]) * c;
        cy += (w[0][1] + w[1][1]) * c;
    }
    if area.abs() < 1e-12 {
        return None;
    }
    let (u, v) = plane_axes(plane);
    let centre = plane.point + u * (cx / (3.0 * area)) + v * (cy / (3.0 * area));
    Some((centre, closed_length(&hull)))
}

/// The limb's axis at a contour: the direction from the centre of the section
/// [`AXIS_REACH`] radii behind the contour to the one as far ahead, starting across the
/// landmarks' line `n0` and re-cut across each estimate. Falls back to `n0` when a section
/// misses the limb or the axis tilts past [`MAX_AXIS_TILT`].
///
/// A section that has run into another part (a thigh's upper one into the crotch, girth more
/// than [`MERGED_GIRTH`] times the least of the three) is not the limb's. When the contour's
/// own section is one (heavy thighs that touch, cut across a hip-knee line that leans a little
/// more than the thigh), the axis is taken from the section ahead and one as far again.
fn limb_axis(
    pts: &[Vec3],
    n0: Vec3,
    max_reach: Real,
    pieces: &dyn Fn(&Plane) -> Vec<Vec<Vec3>>,
) -> Vec3 {
    let c = centroid(pts);
    let at = |n: Vec3, s: Real| {
        let plane = Plane {
            point: c + n * s,
            normal: n,
        };
        let shifted: Vec<Vec3> = pts.iter().map(|p| p + n * s).collect();
        piece_centre(&shifted, &plane, pieces)
    };
    let Some((_, girth)) = at(n0, 0.0) else {
        return n0;
    };
    let reach = (AXIS_REACH * girth / std::f64::consts::TAU).clamp(AXIS_REACH_RANGE.0, max_reach);
    let mut n = n0;
    for _ in 0..AXIS_ITERATIONS {
        let (Some(behind), Some(here), Some(ahead)) = (at(n, -reach), at(n, 0.0), at(n, reach))
        else {
            break;
        };
        let least = behind.1.min(here.1).min(ahead.1);
        let limb = |(p, g): (Vec3, Real)| (g <= MERGED_GIRTH * least).then_some(p);
        let further = |s: Real| at(n, s).and_then(limb);
        let (from, to) = match (limb(behind), limb(here), limb(ahead)) {
            (Some(b), _, Some(a)) => (b, a),
            (Some(b), Some(h), None) => (b, h),
            (None, Some(h), Some(a)) => (h, a),
            (None, None, Some(a)) => match further(2.0 * reach) {
                Some(f) => (a, f),
                None => break,
            },
            (Some(b), None, None) => match further(-2.0 * reach) {
                Some(f) => (f, b),
                None => break,
            },
            _ => break,
        };
        let Some(m) = (to - from).try_normalize(1e-9) else {
            break;
        };
        let m = if m.dot(&n0) < 0.0 { -m } else { m };
        if m.angle(&n0).to_degrees() > MAX_AXIS_TILT {
            break;
        }
        n = m;
    }
    n
}

#[cfg(test)]
mod tests;
