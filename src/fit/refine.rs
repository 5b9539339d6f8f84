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
//! The legs' stretches can be fitted with it, from the surface rather than the landmarks
//! ([`super::pose_solve::SolveConfig::stretch_legs`], one factor a leg by default): a leg kept the
//! reference's length meets a shorter one only by bending the knee further, and its unposed
//! length then follows the pose.

use super::markers::Marker;
use super::skeleton::{self, SkeletonFitConfig};
use crate::error::Result;
use crate::geom::{Real, Vec3};
use crate::job::Job;
use crate::landmarks::{Anchor, Landmarks};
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
    /// Sweeps of the skeleton fitter (when not `joint`).
    pub sweeps: usize,
    /// Every bone at once by Gauss-Newton ([`super::pose_solve`]), the default, or Powell's
    /// method bone by bone (`normalize --pose-refit powell`), which had not converged after
    /// its sweeps: on the MakeHuman pose series one body's six poses come back 1.28 mm apart
    /// against 2.73.
    pub joint: bool,
    /// Settings of the joint solve.
    pub solve: super::pose_solve::SolveConfig,
}

impl Default for RefineConfig {
    fn default() -> Self {
        RefineConfig {
            enabled: true,
            max_markers: 1500,
            surface_weight: 4000.0,
            sweeps: 8,
            joint: true,
            solve: super::pose_solve::SolveConfig::default(),
        }
    }
}

/// An even sample of `fitted` (at most `max` vertices) as markers of equal weight, `total`
/// in all: every k-th vertex along a Z-order curve through the points' bounds, so the sample
/// is spread over the surface and is the same set of points, in the same order, however the
/// vertices are numbered (a textured reference's welded vertices come in another order than
/// the same surface without seams, and must give the same body).
pub fn surface_markers(fitted: &[Vec3], max: usize, total: Real) -> Vec<Marker> {
    let n = fitted.len();
    if n == 0 {
        return Vec::new();
    }
    let stride = n.div_ceil(max.max(1));
    let count = n.div_ceil(stride);
    z_order(fitted)
        .into_iter()
        .step_by(stride)
        .map(|v| Marker::vertex(v as u32, fitted[v], total / count as Real))
        .collect()
}

/// The vertices of `points` sorted along a Z-order (Morton) curve of their bounding box, ties
/// (points closer than a millionth of the box) broken by the exact coordinates.
fn z_order(points: &[Vec3]) -> Vec<usize> {
    let b = crate::geom::Aabb::from_points(points);
    let ext = b.extent();
    const BITS: u32 = 21;
    let cells = ((1u64 << BITS) - 1) as Real;
    let spread = |mut x: u64| {
        // The 21 bits of x moved to every third bit.
        x &= 0x1f_ffff;
        x = (x | (x << 32)) & 0x001f_0000_0000_ffff;
        x = (x | (x << 16)) & 0x001f_0000_ff00_00ff;
        x = (x | (x << 8)) & 0x100f_00f0_0f00_f00f;
        x = (x | (x << 4)) & 0x10c3_0c30_c30c_30c3;
        (x | (x << 2)) & 0x1249_2492_4924_9249
    };
    let q = |v: Real, lo: Real, e: Real| {
        if e > 0.0 {
            ((v - lo) / e * cells).clamp(0.0, cells) as u64
        } else {
            0
        }
    };
    let key = |p: &Vec3| {
        spread(q(p.x, b.min.x, ext.x))
            | (spread(q(p.y, b.min.y, ext.y)) << 1)
            | (spread(q(p.z, b.min.z, ext.z)) << 2)
    };
    let keys: Vec<u64> = points.iter().map(key).collect();
    let mut order: Vec<usize> = (0..points.len()).collect();
    order.sort_by(|&a, &c| {
        keys[a].cmp(&keys[c]).then_with(|| {
            let (pa, pc) = (&points[a], &points[c]);
            pa.x.total_cmp(&pc.x)
                .then(pa.y.total_cmp(&pc.y))
                .then(pa.z.total_cmp(&pc.z))
        })
    });
    order
}

/// The pose of `rig` (bind-space `rest`) fitted to `fitted` (the mesh fit's positions, in the
/// skeleton fit's frame) from `pose`'s rotations and root, every other bone's stretch at 1,
/// with the skeleton fit's `markers` kept beside the surface's; `knees` ([`knees`]) are held
/// by [`super::pose_solve::SolveConfig::prior_knee`] and, with their parents, stretched by
/// [`super::pose_solve::SolveConfig::stretch_legs`].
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
    knees: &[usize],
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
    if cfg.joint {
        job.check()?;
        return Ok(super::pose_solve::solve(
            rig, rest, &all, &start, knees, &cfg.solve,
        ));
    }
    let cfg = SkeletonFitConfig {
        sweeps: cfg.sweeps,
        fit_stretch: false,
        ..*fit
    };
    Ok(skeleton::fit(rig, rest, &all, &start, &cfg, job)?.pose)
}

/// The reference's knees: for each knee landmark (`l_knee`, `r_knee`) of `landmarks`, the
/// bone whose head is nearest it in `rest` (the reference at rest), roots left out, each once.
pub fn knees(rig: &Rig, landmarks: &Landmarks, rest: &[Vec3]) -> Vec<usize> {
    let heads = rig.skeleton.rest_heads();
    let mut out = Vec::new();
    for name in ["l_knee", "r_knee"] {
        let Some(Anchor::Vertex(v)) = landmarks.landmarks.get(name) else {
            continue;
        };
        let Some(p) = rest.get(*v as usize) else {
            continue;
        };
        let nearest = (0..heads.len())
            .filter(|&b| rig.skeleton.bones()[b].parent.is_some())
            .min_by(|&x, &y| (heads[x] - p).norm().total_cmp(&(heads[y] - p).norm()));
        if let Some(b) = nearest.filter(|b| !out.contains(b)) {
            out.push(b);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use crate::geom::Vec3;

    #[test]
    fn surface_sample_is_the_same_points_whatever_the_numbering() {
        let pts: Vec<Vec3> = (0..500)
            .map(|i| {
                let t = i as f64 * 0.37;
                Vec3::new(t.sin(), (t * 1.3).cos(), (t * 0.7).sin() * 2.0)
            })
            .collect();
        let mut rev = pts.clone();
        rev.reverse();
        let targets = |p: &[Vec3]| -> Vec<Vec3> {
            super::surface_markers(p, 60, 1.0)
                .iter()
                .map(|m| m.target)
                .collect()
        };
        let (a, b) = (targets(&pts), targets(&rev));
        assert_eq!(a.len(), 56, "every 9th of 500");
        assert_eq!(a, b);
    }
}
