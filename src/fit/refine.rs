//! The pose again, from the whole fitted surface, with bones that only turn (the thesis's open
//! problem 4.9.4: pose left in the examples reaches the PCA as shape).
//!
//! The skeleton fit ([`super::skeleton`]) poses the reference from 22 landmarks and the
//! contours' centres, stretching its bones to the example's. Those stretches are guesses made
//! from a few points, and they change with the pose: an arm lowered by 21 degrees came out 11%
//! shorter than the same arm at rest, and since unposing keeps the stretches, the unposed hand
//! of that body moved 3 cm from one pose to the next. After the mesh fit every reference vertex
//! has its place on the example, so the pose is fitted again to those places with each bone's
//! stretch held at 1, as registrations of the SMPL family refine the pose against the whole
//! surface after a first shape fit: unposing then turns each part of the fitted surface back
//! rigidly, and the body's proportions are the example's own surface's, whatever its pose.

use super::markers::Marker;
use super::skeleton::{self, SkeletonFitConfig};
use crate::error::Result;
use crate::geom::{Real, Vec3};
use crate::job::Job;
use crate::rig::{Pose, Rig};

/// Settings of [`refine`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RefineConfig {
    /// Off: the unposing uses the skeleton fit's pose, stretches and all.
    pub enabled: bool,
    /// Most fitted vertices used as markers (an even sample of the mesh beyond it).
    pub max_markers: usize,
    /// Total weight of the surface markers, in landmarks: each vertex marker weighs this over
    /// their count. The surface decides (on the MakeHuman pose series, 4000 against 400 and
    /// 40: 3.92 / 4.04 / 5.05 mm from a posed body's result to its unposed one's); the
    /// landmarks only keep a part the mesh fit could not follow from going astray.
    pub surface_weight: Real,
    /// Sweeps of the skeleton fitter.
    pub sweeps: usize,
}

impl Default for RefineConfig {
    fn default() -> Self {
        RefineConfig {
            enabled: true,
            max_markers: 1500,
            surface_weight: 4000.0,
            sweeps: 8,
        }
    }
}

/// An even sample of `fitted` (at most `max` vertices) as markers of equal weight, `total`
/// in all.
pub fn surface_markers(fitted: &[Vec3], max: usize, total: Real) -> Vec<Marker> {
    let n = fitted.len();
    if n == 0 {
        return Vec::new();
    }
    let stride = n.div_ceil(max.max(1));
    let count = n.div_ceil(stride);
    (0..n)
        .step_by(stride)
        .map(|v| Marker {
            name: String::new(),
            verts: vec![(v as u32, 1.0)],
            target: fitted[v],
            weight: total / count as Real,
            core: false,
        })
        .collect()
}

/// The pose of `rig` (bind-space `rest`) fitted to `fitted` (the mesh fit's positions, in the
/// skeleton fit's frame) from `pose`'s rotations and root, every other bone's stretch at 1,
/// with the skeleton fit's `markers` kept beside the surface's.
///
/// # Errors
/// [`crate::Error::Cancelled`].
///
/// # Performance
/// [`RefineConfig::sweeps`] sweeps of the skeleton fitter over up to
/// [`RefineConfig::max_markers`] vertices: about 0.1 s for the MakeHuman rig.
#[allow(clippy::too_many_arguments)] // One stage of the normalizer, its inputs as they stand.
pub fn refine(
    rig: &Rig,
    rest: &[Vec3],
    fitted: &[Vec3],
    pose: &Pose,
    markers: &[Marker],
    cfg: &RefineConfig,
    fit: &SkeletonFitConfig,
    job: &Job,
) -> Result<Pose> {
    if !cfg.enabled || fitted.len() != rest.len() || fitted.is_empty() {
        return Ok(pose.clone());
    }
    let mut all: Vec<Marker> = markers.to_vec();
    all.extend(surface_markers(fitted, cfg.max_markers, cfg.surface_weight));
    let mut start = pose.clone();
    for bp in &mut start.bones {
        bp.stretch = 1.0;
    }
    let cfg = SkeletonFitConfig {
        sweeps: cfg.sweeps,
        fit_stretch: false,
        ..*fit
    };
    Ok(skeleton::fit(rig, rest, &all, &start, &cfg, job)?.pose)
}
