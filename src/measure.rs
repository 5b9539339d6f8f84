//! Anthropometric measurements from landmarks and contours.
//!
//! Lengths follow the landmarks (segment sums, so a bent elbow does not shorten the arm);
//! girths are tape measures: the perimeter of the convex hull of the mesh's cross-section in
//! the contour's plane, near the contour; stature is the head top's height above the lowest
//! point; volume is the enclosed volume, mass `volume * 980 kg/m^3`, BMI `mass / stature^2`.
//! Values are reported in cm, litres, kg and kg/m^2.
//!
//! [`Measurer`] is built once for a topology (the reference's: normalized and synthesized
//! bodies share it) and measures a set of positions in a few hundred microseconds, cutting only
//! a precomputed band of triangles around each contour; [`measure_model`] measures any model
//! (an example as given, with point landmarks and contours).

mod axis;
mod measurer;
pub mod section;
pub mod smooth;
mod sparse;
mod tape;

use crate::error::{Error, Result};
use crate::geom::{Real, Vec3};
use crate::landmarks::{Anchor, CONTOUR_NAMES, Contour, Landmarks, Plane};
use crate::mesh::Mesh;
use crate::model::Model;
use section::Surface;
use std::collections::BTreeMap;
use std::fmt;

pub(crate) use axis::front_half_centre;
pub use measurer::Measurer;

/// Density of the human body used for mass (kg/m^3).
pub const BODY_DENSITY: Real = 980.0;

/// What a measurement measures.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Kind {
    /// Height of the `head_top` landmark (else the highest vertex) above the lowest vertex.
    Stature,
    /// Mean over the paths of the summed distances between consecutive landmarks.
    Path(Vec<Vec<String>>),
    /// Height of a landmark above the lowest vertex (e.g. the inseam at the crotch).
    Height(String),
    /// Mean tape-measure girth of the named contours.
    Girth(Vec<String>),
    /// Enclosed volume.
    Volume,
    /// Volume times [`BODY_DENSITY`].
    Mass,
    /// Mass over stature squared.
    Bmi,
}

/// A named measurement.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Definition {
    /// Name used by the CLI, scripts and sliders (`stature`, `waist`, ...).
    pub name: String,
    /// What it measures.
    pub kind: Kind,
    /// Unit of the reported value (`cm`, `L`, `kg`, `kg/m2`).
    pub unit: String,
}

fn def(name: &str, kind: Kind, unit: &str) -> Definition {
    Definition {
        name: name.into(),
        kind,
        unit: unit.into(),
    }
}

fn sides(parts: &[&str]) -> Vec<Vec<String>> {
    ["l", "r"]
        .iter()
        .map(|s| parts.iter().map(|p| format!("{s}_{p}")).collect())
        .collect()
}

/// The standard set: stature, arm and leg length, inseam, shoulder width, the girths of the
/// MakeHuman contour set (paired contours averaged over both sides), volume, mass and BMI.
pub fn standard() -> Vec<Definition> {
    let g = |name: &str, c: &[&str]| {
        def(
            name,
            Kind::Girth(c.iter().map(|s| s.to_string()).collect()),
            "cm",
        )
    };
    let pair = |name: &str, c: &str| {
        def(
            name,
            Kind::Girth(vec![format!("l_{c}"), format!("r_{c}")]),
            "cm",
        )
    };
    vec![
        def("stature", Kind::Stature, "cm"),
        def(
            "arm_length",
            Kind::Path(sides(&["shoulder", "elbow", "wrist"])),
            "cm",
        ),
        def(
            "leg_length",
            Kind::Path(sides(&["hip", "knee", "ankle"])),
            "cm",
        ),
        def("inseam", Kind::Height("crotch".into()), "cm"),
        def(
            "shoulder_width",
            Kind::Path(vec![vec!["l_shoulder".into(), "r_shoulder".into()]]),
            "cm",
        ),
        g("neck", &["neck"]),
        g("chest", &["chest"]),
        g("waist", &["waist"]),
        g("hips", &["hips"]),
        pair("upper_arm", "upper_arm"),
        pair("forearm", "forearm"),
        pair("wrist", "wrist"),
        pair("thigh", "thigh"),
        pair("knee", "knee"),
        pair("calf", "calf"),
        pair("ankle", "ankle"),
        def("volume", Kind::Volume, "L"),
        def("mass", Kind::Mass, "kg"),
        def("bmi", Kind::Bmi, "kg/m2"),
    ]
}

/// Measured values, in the order of their definitions (`NaN` when a needed landmark or contour
/// is missing).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Measurements {
    /// The definitions.
    pub definitions: Vec<Definition>,
    /// The values, in each definition's unit.
    pub values: Vec<Real>,
}

impl Measurements {
    /// The value named `name`.
    pub fn get(&self, name: &str) -> Option<Real> {
        self.definitions
            .iter()
            .position(|d| d.name == name)
            .map(|i| self.values[i])
    }

    /// Name -> value.
    pub fn to_map(&self) -> BTreeMap<String, Real> {
        self.definitions
            .iter()
            .zip(&self.values)
            .map(|(d, v)| (d.name.clone(), *v))
            .collect()
    }
}

impl fmt::Display for Measurements {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (d, v) in self.definitions.iter().zip(&self.values) {
            if v.is_nan() {
                writeln!(f, "  {:<15} n/a (landmarks or contours missing)", d.name)?;
            } else {
                writeln!(f, "  {:<15} {:>8.1} {}", d.name, v, d.unit)?;
            }
        }
        Ok(())
    }
}

/// Where a measurement's inputs come from: landmark and contour positions, and the triangles
/// to cut for a contour's girth.
trait Source: Sync {
    fn landmark(&self, name: &str) -> Option<Vec3>;
    fn contour(&self, name: &str) -> Option<Vec<Vec3>>;
    /// Runs `f` on the surface the contour's tape is cut from (a band around it, or the
    /// whole mesh).
    fn surface(&self, contour: &str, f: &mut dyn FnMut(&Surface));
}

/// The girth (cm) of contour `name` through `pts`, cut from `src`'s surface: the tape's plane
/// from [`axis::girth_plane`], taken off a joint by [`tape::Tape`]; NaN when it cannot be cut.
fn girth_of(name: &str, pts: &[Vec3], src: &dyn Source, centres: &[Option<Vec3>]) -> Real {
    let mut g = Real::NAN;
    let landmark = |n: &str| src.landmark(n);
    src.surface(name, &mut |surface| {
        // Where the tape goes is searched on the flat mesh; its length is read on the smooth
        // surface through it.
        let flat = |p: &Plane| section::section_pieces(surface, p);
        let Some(plane) = axis::girth_plane(name, pts, &landmark, &flat) else {
            return;
        };
        let smooth = |p: &Plane, piece: &section::Piece| {
            let normals = surface.normals_at(&piece.triangles);
            section::smooth_crossings(surface, &normals, &piece.triangles, p)
        };
        let tape = tape::Tape {
            points: pts,
            plane,
            axis: axis::axis_line(name, &landmark).map(|(_, a, b)| (a, b)),
            others: centres
                .iter()
                .zip(axis::unjoined(name))
                .filter_map(|(c, &far)| c.filter(|_| far))
                .collect(),
        };
        g = tape
            .girth(|p: &Plane| section::section(surface, p), Some(&smooth))
            .map_or(Real::NAN, |g| g * 100.0);
    });
    g
}

/// Measures `defs` (those marked in `which`) on `positions`; the floor is the lowest of
/// `floor_vertices` when given (a sparse body: [`Measurer::support`]), else of every vertex.
fn evaluate(
    defs: &[Definition],
    src: &dyn Source,
    positions: &[Vec3],
    triangles: &[[u32; 3]],
    which: Option<&[bool]>,
    floor_vertices: Option<&[u32]>,
) -> Vec<Real> {
    let wanted = |i: usize| which.is_none_or(|w| w.get(i).copied().unwrap_or(false));
    let floor = match floor_vertices {
        Some(f) => f
            .iter()
            .map(|&v| positions[v as usize].y)
            .fold(Real::INFINITY, Real::min),
        None => positions
            .iter()
            .map(|p| p.y)
            .fold(Real::INFINITY, Real::min),
    };
    let top = src.landmark("head_top").map_or_else(
        || {
            positions
                .iter()
                .map(|p| p.y)
                .fold(Real::NEG_INFINITY, Real::max)
        },
        |p| p.y,
    );
    let stature_m = top - floor;
    let needs_volume = defs
        .iter()
        .enumerate()
        .any(|(i, d)| wanted(i) && matches!(d.kind, Kind::Volume | Kind::Mass | Kind::Bmi));
    let volume_m3 = if needs_volume {
        triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| positions[i as usize]);
                a.dot(&b.cross(&c)) / 6.0
            })
            .sum::<Real>()
            .abs()
    } else {
        Real::NAN
    };
    let mass = volume_m3 * BODY_DENSITY;
    let girths = defs
        .iter()
        .enumerate()
        .filter(|(i, d)| wanted(*i) && matches!(d.kind, Kind::Girth(_)))
        .count();
    let centres = if girths > 0 {
        contour_centres(src, &centres_needed(defs, which))
    } else {
        Vec::new()
    };
    let one = |(i, d): (usize, &Definition)| {
        if !wanted(i) {
            Real::NAN
        } else {
            match &d.kind {
                Kind::Stature => stature_m * 100.0,
                Kind::Height(l) => src.landmark(l).map_or(Real::NAN, |p| (p.y - floor) * 100.0),
                Kind::Path(paths) => mean(paths.iter().map(|path| {
                    let pts: Option<Vec<Vec3>> = path.iter().map(|n| src.landmark(n)).collect();
                    pts.map_or(Real::NAN, |p| {
                        p.windows(2).map(|w| (w[1] - w[0]).norm()).sum::<Real>() * 100.0
                    })
                })),
                Kind::Girth(names) => mean(names.iter().map(|n| {
                    src.contour(n)
                        .map_or(Real::NAN, |pts| girth_of(n, &pts, src, &centres))
                })),
                Kind::Volume => volume_m3 * 1000.0,
                Kind::Mass => mass,
                Kind::Bmi => mass / (stature_m * stature_m),
            }
        }
    };
    // The girths cut separate bands: on a large mesh they are measured side by side (the
    // constrained solve measures one body at a time, a dozen girths each), unless this is
    // already one of the pool's threads (a GA measures its population in parallel) or there
    // is one girth.
    if positions.len() >= PAR_MEASURE_MIN && girths > 1 && rayon::current_thread_index().is_none() {
        use rayon::prelude::*;
        defs.par_iter().enumerate().map(one).collect()
    } else {
        defs.iter().enumerate().map(one).collect()
    }
}

/// From this many vertices, [`evaluate`] measures the definitions in parallel (a girth is
/// about 0.1 ms on the 13k-vertex reference; the whole set is 0.25 ms on the 1.2k one, where
/// a hand-off to the pool would not pay).
const PAR_MEASURE_MIN: usize = 5_000;

/// The centre of each standard contour ([`CONTOUR_NAMES`] order) the body has, of those
/// marked in `needed` (the others `None`).
fn contour_centres(src: &dyn Source, needed: &[bool]) -> Vec<Option<Vec3>> {
    CONTOUR_NAMES
        .iter()
        .zip(needed)
        .map(|(n, &needed)| {
            src.contour(n)
                .filter(|_| needed)
                .map(|p| p.iter().sum::<Vec3>() / p.len().max(1) as Real)
        })
        .collect()
}

/// Which standard contours' centres ([`CONTOUR_NAMES`] order) the girths marked in `which`
/// check their tapes against ([`axis::unjoined`]).
fn centres_needed(defs: &[Definition], which: Option<&[bool]>) -> Vec<bool> {
    let wanted = |i: usize| which.is_none_or(|w| w.get(i).copied().unwrap_or(false));
    let mut needed = vec![false; CONTOUR_NAMES.len()];
    for (_, d) in defs.iter().enumerate().filter(|(i, _)| wanted(*i)) {
        if let Kind::Girth(names) = &d.kind {
            for n in names {
                for (k, &far) in needed.iter_mut().zip(axis::unjoined(n)) {
                    *k |= far;
                }
            }
        }
    }
    needed
}

impl Measurer {
    /// [`centres_needed`] for this measurer's definitions.
    fn centres_needed(&self, which: Option<&[bool]>) -> Vec<bool> {
        centres_needed(&self.defs, which)
    }
}

fn mean(it: impl Iterator<Item = Real>) -> Real {
    let v: Vec<Real> = it.collect();
    if v.is_empty() || v.iter().any(|x| x.is_nan()) {
        Real::NAN
    } else {
        v.iter().sum::<Real>() / v.len() as Real
    }
}

/// Measures any model from its own landmarks and contours (vertices or points), cutting the
/// whole mesh for girths.
///
/// # Errors
/// [`Error::Invalid`] when the model has no landmarks.
pub fn measure_model(model: &Model, defs: &[Definition]) -> Result<Measurements> {
    let lm = model.require_landmarks()?;
    struct Free<'a> {
        mesh: &'a Mesh,
        lm: &'a Landmarks,
        normals: &'a [Vec3],
    }
    impl Source for Free<'_> {
        fn landmark(&self, name: &str) -> Option<Vec3> {
            self.lm.point(name, &self.mesh.positions)
        }
        fn contour(&self, name: &str) -> Option<Vec<Vec3>> {
            self.lm
                .contour_points(name, &self.mesh.positions)
                .filter(|p| p.len() >= 3)
        }
        fn surface(&self, _: &str, f: &mut dyn FnMut(&Surface)) {
            f(&Surface {
                positions: &self.mesh.positions,
                normals: Some(self.normals),
                triangles: &self.mesh.triangles,
                around: &self.mesh.triangles,
                subdivisions: None,
                incident: None,
            });
        }
    }
    let normals = model.mesh.vertex_normals();
    let src = Free {
        mesh: &model.mesh,
        lm,
        normals: &normals,
    };
    Ok(Measurements {
        definitions: defs.to_vec(),
        values: evaluate(
            defs,
            &src,
            &model.mesh.positions,
            &model.mesh.triangles,
            None,
            None,
        ),
    })
}

/// The definition named `name` in `defs`.
///
/// # Errors
/// [`Error::Invalid`] listing the known names.
pub fn find<'a>(defs: &'a [Definition], name: &str) -> Result<&'a Definition> {
    defs.iter().find(|d| d.name == name).ok_or_else(|| {
        Error::invalid(
            format!("measurement {name:?}"),
            "no such measurement",
            format!(
                "known: {}",
                defs.iter()
                    .map(|d| d.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Polygons;

    /// A closed elliptic cylinder along +Y (semi-axes `a` along x, `b` along z), height 1, with
    /// `n` segments and 11 rings; its middle ring is the contour `waist`.
    fn elliptic_cylinder(a: f64, b: f64, n: usize) -> Model {
        let rings = 11;
        let mut pos = Vec::new();
        for r in 0..rings {
            for k in 0..n {
                let t = k as f64 / n as f64 * std::f64::consts::TAU;
                pos.push(Vec3::new(
                    a * t.cos(),
                    r as f64 / (rings - 1) as f64,
                    b * t.sin(),
                ));
            }
        }
        let mut polys = Polygons::new();
        for r in 0..rings - 1 {
            for k in 0..n {
                let i = |rr: usize, kk: usize| (rr * n + kk % n) as u32;
                polys.push(&[i(r, k), i(r + 1, k), i(r + 1, k + 1), i(r, k + 1)]);
            }
        }
        let (bottom, top) = (pos.len() as u32, pos.len() as u32 + 1);
        pos.push(Vec3::new(0.0, 0.0, 0.0));
        pos.push(Vec3::new(0.0, 1.0, 0.0));
        for k in 0..n as u32 {
            polys.push(&[bottom, k, (k + 1) % n as u32]);
            let base = ((rings - 1) * n) as u32;
            polys.push(&[top, base + (k + 1) % n as u32, base + k]);
        }
        let mut m = Model::new("cyl", Mesh::from_polygons(pos, polys));
        let mut lm = Landmarks::default();
        lm.landmarks.insert("head_top".into(), Anchor::Vertex(top));
        lm.contours.insert(
            "waist".into(),
            Contour::Vertices((5 * n as u32..6 * n as u32).collect()),
        );
        m.landmarks = Some(lm);
        m
    }

    #[test]
    fn cylinder_and_ellipse_girths_within_half_a_percent() {
        let defs = standard();
        let c = elliptic_cylinder(0.15, 0.15, 128);
        let m = measure_model(&c, &defs).unwrap();
        let want = std::f64::consts::TAU * 15.0;
        assert!(
            (m.get("waist").unwrap() / want - 1.0).abs() < 0.005,
            "{}",
            m.get("waist").unwrap()
        );
        assert!((m.get("stature").unwrap() - 100.0).abs() < 1e-9);
        // Volume of the 128-gon prism, and mass and BMI from it.
        let vol = 0.5 * 128.0 * 0.15f64.powi(2) * (std::f64::consts::TAU / 128.0).sin();
        assert!((m.get("volume").unwrap() - vol * 1000.0).abs() < 1e-6);
        assert!((m.get("bmi").unwrap() - vol * 980.0).abs() < 1e-6);
        assert!(m.get("arm_length").unwrap().is_nan());
        let e = elliptic_cylinder(0.16, 0.09, 256);
        let (a, b) = (16.0f64, 9.0f64);
        let h = ((a - b) / (a + b)).powi(2);
        let ramanujan =
            std::f64::consts::PI * (a + b) * (1.0 + 3.0 * h / (10.0 + (4.0 - 3.0 * h).sqrt()));
        let fixed = Measurer::new(&e.mesh, e.landmarks.as_ref().unwrap(), defs.clone()).unwrap();
        for got in [
            measure_model(&e, &defs).unwrap().get("waist").unwrap(),
            fixed.measure(&e.mesh.positions).get("waist").unwrap(),
        ] {
            assert!(
                (got / ramanujan - 1.0).abs() < 0.005,
                "{got} vs {ramanujan}"
            );
        }
    }

    #[test]
    fn a_coarse_cylinder_measures_round_not_as_its_polygon() {
        // Twelve sides: the polygon's perimeter is 1.1% short of the circle; the tape around
        // the smooth surface through the vertices is within 0.2%.
        let c = elliptic_cylinder(0.15, 0.15, 12);
        let want = std::f64::consts::TAU * 15.0;
        let polygon = 12.0 * 2.0 * 15.0 * (std::f64::consts::PI / 12.0).sin();
        assert!(polygon / want < 0.99);
        let defs = standard();
        let fixed = Measurer::new(&c.mesh, c.landmarks.as_ref().unwrap(), defs.clone()).unwrap();
        for got in [
            measure_model(&c, &defs).unwrap().get("waist").unwrap(),
            fixed.measure(&c.mesh.positions).get("waist").unwrap(),
        ] {
            assert!(
                (got / want - 1.0).abs() < 0.002,
                "{got} vs {want} (polygon {polygon})"
            );
        }
    }

    #[test]
    fn unknown_names_list_the_known_ones() {
        let e = find(&standard(), "hat").unwrap_err().to_string();
        assert!(e.contains("stature") && e.contains("waist"));
    }
}
