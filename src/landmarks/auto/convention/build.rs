//! Measuring a body's build: where its features lie and the torso's depth and shape, each
//! free of the body's scale, orientation and position, and its stature.

use super::super::body::{Body, Feature, Part};
use super::super::torso::Slice;
use super::{Measure, PARTS, Proportion};
use crate::geom::Real;

/// Levels of the torso measured, from the crotch (0) towards the neck.
const TENTHS: u8 = 10;

impl Body {
    /// The value of measurement `m` on this body; `None` when the body lacks what it
    /// measures.
    pub fn measure(&self, m: &Measure) -> Option<Real> {
        let s = &self.surface;
        let h = s.height();
        match *m {
            Measure::Place { part, feature } => {
                let base = if part == Part::Torso {
                    s.y_range[0]
                } else {
                    0.0
                };
                Some((self.axis(part).feature(feature)? - base) / h)
            }
            Measure::TorsoDepth { tenth } => Some(self.torso_extent(tenth)?.0 / h),
            Measure::Stature => Some(h),
            Measure::TorsoShape { tenth } => {
                let (depth, width) = self.torso_extent(tenth)?;
                (width > 0.0).then(|| depth / width)
            }
        }
    }

    /// The torso section's depth (front to back) and width `tenth` tenths of the way from
    /// the crotch to the neck.
    fn torso_extent(&self, tenth: u8) -> Option<(Real, Real)> {
        let a = self.axis(Part::Torso);
        let (crotch, neck) = (a.feature(Feature::Crotch)?, a.feature(Feature::Neck)?);
        let y = crotch + (neck - crotch) * Real::from(tenth) / Real::from(TENTHS);
        let slice = Slice::nearest(&self.torso.slices, y)?;
        let (lo, hi) = slice
            .piece
            .points
            .iter()
            .fold((Real::INFINITY, Real::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p.z), hi.max(p.z))
            });
        (hi >= lo).then(|| (hi - lo, slice.x_range[0] - slice.x_range[1]))
    }

    /// Every measurement of the body's build it has.
    pub fn build(&self) -> Vec<Proportion> {
        let places = PARTS.iter().flat_map(|&part| {
            self.axis(part)
                .features
                .iter()
                .map(move |&(feature, _)| Measure::Place { part, feature })
        });
        let torso = (0..TENTHS)
            .flat_map(|tenth| [Measure::TorsoDepth { tenth }, Measure::TorsoShape { tenth }]);
        places
            .chain(torso)
            .chain([Measure::Stature])
            .filter_map(|of| {
                Some(Proportion {
                    of,
                    value: self.measure(&of)?,
                })
            })
            .collect()
    }
}

#[cfg(test)]
mod tests;
