//! The database expansion suggestion the thesis leaves open: project a new normalized model
//! into the space and back, measure what the space misses, and say whether to add the model.

use super::select::MM_PER_UNIT;
use super::{PcaModel, quality};
use crate::error::{Error, Result};
use crate::geom::Vec3;
use crate::rig::Rig;
use serde::{Deserialize, Serialize};

/// Named vertex regions (by default each vertex's dominant bone), to say *where* a
/// reconstruction fails.
#[derive(Debug, Clone, PartialEq)]
pub struct Regions {
    names: Vec<String>,
    /// Region of each vertex (`u32::MAX`: none).
    of_vertex: Vec<u32>,
}

impl Regions {
    /// Regions from explicit labels: `of_vertex[v]` indexes `names` (`None`: no region).
    ///
    /// # Errors
    /// [`Error::Invalid`] when a label indexes past `names`.
    pub fn new(names: Vec<String>, of_vertex: &[Option<usize>]) -> Result<Self> {
        if let Some(v) = of_vertex
            .iter()
            .position(|r| r.is_some_and(|i| i >= names.len()))
        {
            return Err(Error::invalid(
                "regions",
                format!(
                    "vertex {v} names region {:?} of {}",
                    of_vertex[v],
                    names.len()
                ),
                "label vertices with indices into the region names",
            ));
        }
        Ok(Regions {
            of_vertex: of_vertex
                .iter()
                .map(|r| r.map_or(u32::MAX, |i| i as u32))
                .collect(),
            names,
        })
    }

    /// Each vertex's region is the bone that weighs most on it.
    pub fn from_rig(rig: &Rig) -> Self {
        Regions {
            names: rig
                .skeleton
                .bones()
                .iter()
                .map(|b| b.name.clone())
                .collect(),
            of_vertex: rig
                .skin
                .dominant()
                .iter()
                .map(|d| d.map_or(u32::MAX, u32::from))
                .collect(),
        }
    }

    /// The region names.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The number of labelled vertices.
    pub fn vertex_count(&self) -> usize {
        self.of_vertex.len()
    }
}

/// The reconstruction error of one region.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RegionError {
    /// Region name.
    pub name: String,
    /// Its vertex count.
    pub vertices: usize,
    /// Mean per-vertex error, mm.
    pub mean_mm: f64,
    /// Largest per-vertex error, mm.
    pub max_mm: f64,
}

/// How well the space explains a new model, and whether the database should grow.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Expansion {
    /// The model's coordinates y = A (x - mu).
    pub coords: Vec<f64>,
    /// |x_v - x'_v| per vertex, mm (x' the reconstruction mu + A^T y).
    pub per_vertex_mm: Vec<f64>,
    /// Mean per-vertex error, mm.
    pub mean_mm: f64,
    /// RMS per-vertex error, mm.
    pub rms_mm: f64,
    /// Largest per-vertex error, mm.
    pub max_mm: f64,
    /// The vertex with the largest error.
    pub max_vertex: usize,
    /// Regions, worst mean error first (empty without regions).
    pub regions: Vec<RegionError>,
    /// The mean error above which the model should be added, mm.
    pub threshold_mm: f64,
    /// True when the mean error exceeds the threshold.
    pub should_grow: bool,
    /// One sentence saying why.
    pub reason: String,
}

impl Expansion {
    /// The worst region, if regions were given.
    pub fn worst_region(&self) -> Option<&RegionError> {
        self.regions.first()
    }
}

/// The default growth threshold from leave-one-out errors: the largest error any example had
/// when it was left out (a new body explained worse than that is outside what the examples
/// cover).
pub fn threshold_from_quality(q: &quality::Quality, k: usize) -> Option<f64> {
    let i = q.index_of(k)?;
    q.generalization_per_example_mm
        .get(i)?
        .iter()
        .copied()
        .reduce(f64::max)
}

impl PcaModel {
    /// Projects `positions` (a normalized model in the fitted topology) in and out, measures
    /// the per-vertex error and suggests adding the model when its mean error exceeds
    /// `threshold_mm` (see [`threshold_from_quality`]).
    ///
    /// # Errors
    /// As [`PcaModel::project`]; [`Error::Invalid`] when `regions` label another vertex count.
    ///
    /// # Performance
    /// O(M k).
    pub fn expansion(
        &self,
        positions: &[Vec3],
        regions: Option<&Regions>,
        threshold_mm: f64,
    ) -> Result<Expansion> {
        let y = self.project(positions)?;
        let x = self.reconstruct_flat(&y)?;
        let e: Vec<f64> = positions
            .iter()
            .zip(x.chunks_exact(3))
            .map(|(p, q)| (Vec3::new(q[0], q[1], q[2]) - p).norm() * MM_PER_UNIT)
            .collect();
        let (mean, _) = quality::mean_sd(e.iter().copied());
        let rms = (e.iter().map(|v| v * v).sum::<f64>() / e.len() as f64).sqrt();
        let (max_vertex, max) = e
            .iter()
            .enumerate()
            .fold((0, 0.0f64), |a, (i, &v)| if v > a.1 { (i, v) } else { a });
        let mut regs = Vec::new();
        if let Some(r) = regions {
            if r.vertex_count() != e.len() {
                return Err(Error::invalid(
                    "expansion suggestion",
                    format!(
                        "regions label {} vertices, the model has {}",
                        r.vertex_count(),
                        e.len()
                    ),
                    "use regions of the database's reference",
                ));
            }
            let mut acc = vec![(0usize, 0.0f64, 0.0f64); r.names.len()];
            for (v, &ri) in r.of_vertex.iter().enumerate() {
                if let Some(a) = acc.get_mut(ri as usize) {
                    a.0 += 1;
                    a.1 += e[v];
                    a.2 = a.2.max(e[v]);
                }
            }
            regs = acc
                .iter()
                .zip(&r.names)
                .filter(|(a, _)| a.0 > 0)
                .map(|(a, name)| RegionError {
                    name: name.clone(),
                    vertices: a.0,
                    mean_mm: a.1 / a.0 as f64,
                    max_mm: a.2,
                })
                .collect();
            regs.sort_by(|a, b| b.mean_mm.total_cmp(&a.mean_mm).then(a.name.cmp(&b.name)));
        }
        let should_grow = mean > threshold_mm;
        let where_ = regs
            .first()
            .map_or(String::new(), |w| format!(", worst around {}", w.name));
        let reason = if should_grow {
            format!(
                "mean error {mean:.2} mm exceeds {threshold_mm:.2} mm{where_}: the {} components do not cover this body; add it to the examples and analyze again",
                self.kept()
            )
        } else {
            format!(
                "mean error {mean:.2} mm is within {threshold_mm:.2} mm{where_}: the database already covers this body"
            )
        };
        Ok(Expansion {
            coords: y,
            per_vertex_mm: e,
            mean_mm: mean,
            rms_mm: rms,
            max_mm: max,
            max_vertex,
            regions: regs,
            threshold_mm,
            should_grow,
            reason,
        })
    }
}
