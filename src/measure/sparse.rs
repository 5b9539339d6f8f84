//! Measuring a body from only the vertices its measurements read: the mappings' searches
//! synthesize thousands of bodies to measure three of them, and on a 13k-vertex database
//! most of a full synthesis is never looked at.

use super::{Kind, Measurements, Measurer};
use crate::geom::{Real, Vec3};

/// How far (m) above the rest mesh's lowest vertex a vertex may be and still be the lowest
/// of some body in the rest pose: the soles, heel to toe, lie within a centimetre of the
/// floor at rest; 2.5 cm leaves room for any body of the shape space (the test measures
/// bodies 3 standard deviations out both ways).
pub const FLOOR_BAND: Real = 0.025;

/// The vertices of `rest` within [`FLOOR_BAND`] of its lowest.
pub(super) fn floor_vertices(rest: &[Vec3]) -> Vec<u32> {
    let low = rest.iter().map(|p| p.y).fold(Real::INFINITY, Real::min);
    (0..rest.len() as u32)
        .filter(|&v| rest[v as usize].y <= low + FLOOR_BAND)
        .collect()
}

impl Measurer {
    /// The vertices (sorted) that measuring the definitions marked in `which` reads, for a
    /// body in the rest pose: every landmark and contour vertex, the bands of the girths
    /// asked for, and the vertices that can be lowest. `None` when a measurement needs the
    /// whole mesh (volume, mass, BMI, or a stature without a `head_top` landmark).
    pub fn support(&self, which: Option<&[bool]>) -> Option<Vec<u32>> {
        let wanted = |i: usize| which.is_none_or(|w| w.get(i).copied().unwrap_or(false));
        let mut out: Vec<u32> = self.floor.clone();
        out.extend(self.landmarks.values().copied());
        out.extend(self.contours.values().flatten().copied());
        for (_, d) in self.defs.iter().enumerate().filter(|(i, _)| wanted(*i)) {
            match &d.kind {
                Kind::Volume | Kind::Mass | Kind::Bmi => return None,
                Kind::Stature if !self.landmarks.contains_key("head_top") => return None,
                Kind::Girth(names) => {
                    for n in names {
                        if let Some(b) = self.bands.get(n) {
                            out.extend(&b.vertices);
                        }
                    }
                }
                _ => {}
            }
        }
        out.sort_unstable();
        out.dedup();
        Some(out)
    }

    /// [`Measurer::measure_selected`] of a body in the rest pose of which only the
    /// [`Measurer::support`] of `which` is set (the rest of `positions` is not read).
    pub fn measure_support(&self, positions: &[Vec3], which: Option<&[bool]>) -> Measurements {
        self.measure_with(positions, which, Some(&self.floor))
    }
}
