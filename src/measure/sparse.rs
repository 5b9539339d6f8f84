//! Measuring a body from only the vertices its measurements read: the mappings' searches
//! synthesize thousands of bodies to measure three of them, and on a 13k-vertex database
//! most of a full synthesis is never looked at.

use super::{Kind, Measurements, Measurer};
use crate::geom::{Real, Vec3};
use crate::landmarks::CONTOUR_NAMES;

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
    /// body in the rest pose: every landmark, the contours and bands of the girths asked for
    /// (and the contours whose centres their tapes are checked against), and the vertices
    /// that can be lowest. `None` when a measurement needs the whole mesh (volume, mass, BMI,
    /// or a stature without a `head_top` landmark).
    pub fn support(&self, which: Option<&[bool]>) -> Option<Vec<u32>> {
        let (mut out, floor) = self.support_parts(which)?;
        out.extend(floor);
        out.sort_unstable();
        Some(out)
    }

    /// [`Measurer::support`] in two parts (each sorted, none in both): the vertices whose
    /// positions are read, and the others that can be lowest, of which only the height is
    /// read (on the 13k-vertex MakeHuman reference, 1,732 sole and toe vertices).
    pub fn support_parts(&self, which: Option<&[bool]>) -> Option<(Vec<u32>, Vec<u32>)> {
        let wanted = |i: usize| which.is_none_or(|w| w.get(i).copied().unwrap_or(false));
        let mut out: Vec<u32> = self.landmarks.values().copied().collect();
        for (_, d) in self.defs.iter().enumerate().filter(|(i, _)| wanted(*i)) {
            match &d.kind {
                Kind::Volume | Kind::Mass | Kind::Bmi => return None,
                Kind::Stature if !self.landmarks.contains_key("head_top") => return None,
                Kind::Girth(names) => {
                    for n in names {
                        if let Some(b) = self.bands.get(n) {
                            out.extend(&b.vertices);
                        }
                        if let Some(c) = self.contours.get(n) {
                            out.extend(c);
                        }
                    }
                }
                _ => {}
            }
        }
        for (name, needed) in CONTOUR_NAMES.iter().zip(self.centres_needed(which)) {
            if let (true, Some(c)) = (needed, self.contours.get(*name)) {
                out.extend(c);
            }
        }
        out.sort_unstable();
        out.dedup();
        let floor = self
            .floor
            .iter()
            .copied()
            .filter(|v| out.binary_search(v).is_err())
            .collect();
        Some((out, floor))
    }

    /// [`Measurer::measure_selected`] of a body in the rest pose of which only the
    /// [`Measurer::support`] of `which` is set (the rest of `positions` is not read, and of
    /// the second part of [`Measurer::support_parts`] only the height).
    pub fn measure_support(&self, positions: &[Vec3], which: Option<&[bool]>) -> Measurements {
        Measurements {
            definitions: self.defs.clone(),
            values: self.support_values(positions, which),
        }
    }

    /// [`Measurer::measure_support`]'s values alone.
    pub fn support_values(&self, positions: &[Vec3], which: Option<&[bool]>) -> Vec<Real> {
        self.values_with(positions, which, Some(&self.floor))
    }
}
