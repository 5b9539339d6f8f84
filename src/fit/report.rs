//! The per-example quality report of the normalizer.

use crate::geom::Real;
use std::fmt;

/// Distribution of distances, in millimetres.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DistanceStats {
    /// Mean.
    pub mean_mm: Real,
    /// 95th percentile.
    pub p95_mm: Real,
    /// Largest.
    pub max_mm: Real,
}

impl DistanceStats {
    /// Statistics of `d` (metres).
    pub fn of(d: &[Real]) -> DistanceStats {
        if d.is_empty() {
            return DistanceStats::default();
        }
        let mut s: Vec<Real> = d.to_vec();
        s.sort_by(Real::total_cmp);
        let p95 = s[((s.len() as Real * 0.95).ceil() as usize).clamp(1, s.len()) - 1];
        DistanceStats {
            mean_mm: s.iter().sum::<Real>() / s.len() as Real * 1e3,
            p95_mm: p95 * 1e3,
            max_mm: s[s.len() - 1] * 1e3,
        }
    }
}

impl fmt::Display for DistanceStats {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "mean {:.2} mm, p95 {:.2} mm, max {:.2} mm",
            self.mean_mm, self.p95_mm, self.max_mm
        )
    }
}

/// How one example normalized.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FitReport {
    /// Example name.
    pub name: String,
    /// Landmarks used (shared by reference and example).
    pub landmarks: usize,
    /// Contours used.
    pub contours: usize,
    /// Where the example's landmarks came from: `sidecar`, `automatic` (detected), or `same
    /// topology` (the reference's, by vertex index).
    pub landmark_source: String,
    /// Automatic landmarks and contours (`contour:NAME`) the detector is unsure of: worth
    /// checking by hand (empty for a sidecar).
    pub low_confidence: Vec<String>,
    /// Rotation of the example about +Y found by the similarity fit (degrees).
    pub yaw_deg: Real,
    /// Overall scale found by the similarity fit.
    pub scale: Real,
    /// RMS distance between the fitted reference's landmarks and the example's (mm).
    pub landmark_rms_mm: Real,
    /// Distance of the fitted reference's vertices to the example's surface.
    pub to_example: DistanceStats,
    /// Distance of the example's vertices to the fitted reference's surface.
    pub from_example: DistanceStats,
    /// Triangles folded over relative to the skeleton-fitted mesh.
    pub flips: usize,
    /// Skeleton-fit sweeps.
    pub skeleton_sweeps: usize,
    /// Mean marker error (mm) before and after each skeleton sweep.
    pub skeleton_errors_mm: Vec<Real>,
    /// Mesh-fit iterations.
    pub mesh_iterations: usize,
    /// Mesh-fit energy after each iteration.
    pub mesh_errors: Vec<Real>,
    /// Seconds spent: skeleton fit, mesh fit, total.
    pub seconds: [Real; 3],
    /// RMS distance (mm) between the reference posed by the final pose and the fitted surface:
    /// what the pose leaves for the mesh fit to explain (shape, and any pose it missed).
    #[serde(default)]
    pub pose_surface_rms_mm: Real,
    /// How sure the fit is of each posed bone, least sure first.
    #[serde(default)]
    pub pose: Vec<BoneConfidence>,
    /// The settings that shape the normalized body: how the pose was refitted (`joint`,
    /// `powell` or `none`) and, in the joint refit, the legs' lengths (`stretch`, `stretch-each`
    /// or `kept`; [`crate::fit::pose_solve::LegStretch::name`]). Empty in reports written
    /// before they were recorded.
    #[serde(default)]
    pub settings: FitSettings,
}

/// [`FitReport::settings`].
#[derive(Debug, Clone, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct FitSettings {
    /// `joint`, `powell` or `none`.
    pub pose_refit: String,
    /// `stretch`, `stretch-each` or `kept`.
    pub legs: String,
}

impl FitSettings {
    /// The settings `cfg` normalizes with.
    pub fn of(cfg: &super::FitConfig) -> FitSettings {
        use super::pose_solve::LegStretch;
        let r = &cfg.refine;
        let (pose_refit, legs) = match (r.enabled, r.joint) {
            (false, _) => ("none", LegStretch::Kept),
            (true, false) => ("powell", LegStretch::Kept),
            (true, true) => ("joint", r.solve.stretch_legs),
        };
        FitSettings {
            pose_refit: pose_refit.into(),
            legs: legs.name().into(),
        }
    }
}

impl fmt::Display for FitSettings {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.pose_refit.as_str() {
            "" => write!(f, "not recorded"),
            "joint" => write!(f, "pose refit joint, legs {}", self.legs),
            other => write!(f, "pose refit {other}"),
        }
    }
}

/// A fit whose reference vertices lie this far (mean, mm) from the example's surface did not
/// reach it: good fits are under 1 mm (BENCHMARKS.md, `## Normalizer`).
pub const CHECK_TO_EXAMPLE_MM: Real = 2.0;

/// A landmark RMS above this (mm) is more than another annotator's convention: MakeHuman's two
/// topologies' sidecars, 42 mm apart at the knees, fit to 15 at most.
pub const CHECK_LANDMARK_MM: Real = 25.0;

/// The landmarks on one bone this far (RMS, mm) from the fitted reference's are one misplaced
/// landmark, even when the whole set's RMS is fine: good fits reach 54 mm at most (the samples;
/// MakeHuman 42, its knees' other convention), a head-top landmark 25 cm above the head 240.
pub const CHECK_BONE_LANDMARK_MM: Real = 100.0;

impl FitReport {
    /// What about this fit is worth a look before its body goes into a database: a surface not
    /// reached, landmarks far off (misplaced, or a body the landmarks say faces the other way).
    /// Empty for a good fit.
    pub fn concerns(&self) -> Vec<String> {
        let mut out = Vec::new();
        if self.to_example.mean_mm > CHECK_TO_EXAMPLE_MM {
            out.push(format!(
                "the fit stays {:.1} mm from the example's surface (good fits: under 1): look at --fitted",
                self.to_example.mean_mm
            ));
        }
        if self.landmark_rms_mm > CHECK_LANDMARK_MM {
            out.push(format!(
                "landmarks {:.0} mm RMS from the fitted reference's: some are misplaced or left and right swapped; render with --landmarks",
                self.landmark_rms_mm
            ));
        }
        let worst = self
            .pose
            .iter()
            .filter_map(|b| Some((b, b.landmark_mm?)))
            .max_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((b, mm)) = worst.filter(|(_, mm)| *mm > CHECK_BONE_LANDMARK_MM) {
            out.push(format!(
                "the landmarks on {} lie {mm:.0} mm from the fitted reference's (good fits: under 55): one is misplaced; render with --landmarks",
                b.bone
            ));
        }
        out
    }

    /// Each posed bone's fitted angle (degrees) away from the reference's rest: what
    /// [`crate::pca::leak::pose_leaks`] correlates the components with.
    pub fn pose_angles(&self) -> std::collections::BTreeMap<String, Real> {
        self.pose
            .iter()
            .map(|b| (b.bone.clone(), b.angle_deg))
            .collect()
    }
}

/// How sure the fit is of one bone's pose.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BoneConfidence {
    /// The bone.
    pub bone: String,
    /// Its fitted rotation away from the reference's rest (degrees): the example's pose.
    pub angle_deg: Real,
    /// RMS distance (mm) of its vertices, posed, from the fitted surface.
    pub surface_mm: Real,
    /// RMS landmark residual (mm) of the landmarks on it, if any.
    pub landmark_mm: Option<Real>,
}

impl fmt::Display for FitReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "{}", self.name)?;
        writeln!(
            f,
            "  input        {} landmarks, {} contours ({}), turned {:.1} deg, scale {:.3}",
            self.landmarks, self.contours, self.landmark_source, self.yaw_deg, self.scale
        )?;
        writeln!(f, "  settings     {}", self.settings)?;
        writeln!(f, "  landmarks    RMS {:.2} mm", self.landmark_rms_mm)?;
        if self.landmark_source == "automatic" || !self.low_confidence.is_empty() {
            let unsure = match self.low_confidence.is_empty() {
                true => "none".to_string(),
                false => self.low_confidence.join(", "),
            };
            writeln!(f, "  unsure of    {unsure}")?;
        }
        writeln!(f, "  to example   {}", self.to_example)?;
        writeln!(f, "  from example {}", self.from_example)?;
        writeln!(f, "  flips        {}", self.flips)?;
        for c in self.concerns() {
            writeln!(f, "  check        {c}")?;
        }
        if !self.pose.is_empty() {
            let least: Vec<String> = self
                .pose
                .iter()
                .take(3)
                .map(|b| match b.landmark_mm {
                    Some(l) => format!("{} {:.1} mm (landmarks {:.1})", b.bone, b.surface_mm, l),
                    None => format!("{} {:.1} mm", b.bone, b.surface_mm),
                })
                .collect();
            writeln!(
                f,
                "  pose         surface {:.1} mm RMS from the posed reference; least sure: {}",
                self.pose_surface_rms_mm,
                least.join(", ")
            )?;
        }
        writeln!(
            f,
            "  iterations   skeleton {} sweeps ({:.1} -> {:.1} mm), mesh {}",
            self.skeleton_sweeps,
            self.skeleton_errors_mm.first().copied().unwrap_or(0.0),
            self.skeleton_errors_mm.last().copied().unwrap_or(0.0),
            self.mesh_iterations
        )?;
        write!(
            f,
            "  time         {:.3} s (skeleton {:.3} s, mesh {:.3} s)",
            self.seconds[2], self.seconds[0], self.seconds[1]
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stats_of_known_values() {
        let d: Vec<Real> = (1..=100).map(|i| i as Real * 1e-3).collect();
        let s = DistanceStats::of(&d);
        assert!((s.mean_mm - 50.5).abs() < 1e-9);
        assert!((s.p95_mm - 95.0).abs() < 1e-9);
        assert!((s.max_mm - 100.0).abs() < 1e-9);
        assert_eq!(DistanceStats::of(&[]), DistanceStats::default());
    }

    #[test]
    fn a_fit_off_the_surface_or_its_landmarks_is_flagged() {
        let good = FitReport {
            name: "a".into(),
            landmark_rms_mm: 9.0,
            to_example: DistanceStats {
                mean_mm: 0.3,
                ..Default::default()
            },
            ..Default::default()
        };
        assert!(good.concerns().is_empty());
        assert!(!good.to_string().contains("check"));
        // The made wide copy whose detected front was turned round: 6.5 mm, 27 mm.
        let bad = FitReport {
            landmark_rms_mm: 27.0,
            to_example: DistanceStats {
                mean_mm: 6.5,
                ..Default::default()
            },
            ..good.clone()
        };
        assert_eq!(bad.concerns().len(), 2);
        let text = bad.to_string();
        assert!(text.contains("check        the fit stays 6.5 mm"), "{text}");
        assert!(text.contains("left and right swapped"), "{text}");
        // One landmark far off, the set's RMS fine: a head top 25 cm above the head.
        let head = FitReport {
            pose: vec![
                BoneConfidence {
                    bone: "head".into(),
                    landmark_mm: Some(240.0),
                    ..Default::default()
                },
                BoneConfidence {
                    bone: "calf_l".into(),
                    landmark_mm: Some(42.0),
                    ..Default::default()
                },
            ],
            ..good.clone()
        };
        let c = head.concerns();
        assert!(c.len() == 1 && c[0].contains("on head lie 240 mm"), "{c:?}");
    }
}
