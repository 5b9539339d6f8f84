//! Built-in samples: a procedural rigged reference humanoid and a varied population of posed
//! example bodies, so the whole pipeline runs with nothing but the repository.
//!
//! Every body comes from its skeleton: [`body::Layout`] places the joints from
//! [`body::BodyParams`], [`shape::BodyShape`] hangs round cones and ellipsoids on them and
//! joins them by a smooth minimum, [`mesher::surface_nets`] meshes the zero set on a grid of
//! the body's own size, orientation and offset, and [`simplify::simplify`] (quadric edge
//! collapse) thins it where wanted. Skin weights come from the distance to each bone's parts
//! ([`weights::skin_weights`]); examples are posed through that rig, so their landmarks and
//! contours follow the pose.
//!
//! The result is deterministic: the same options give byte-identical files on any machine
//! and thread count (each body is built sequentially from its own random stream; no hash
//! map order reaches an output).

pub mod body;
pub mod check;
mod example;
pub mod marks;
pub mod mesher;
pub mod motion;
mod reference;
pub mod shape;
pub mod simplify;
pub mod weights;

use crate::error::{Error, Result};
use crate::geom::{Mat3, Real, Vec3};
use crate::io;
use crate::job::Job;
use crate::mesh::{Mesh, Polygons};
use crate::model::Model;
use crate::rig::{Bone, Skeleton, Transform};
use body::{BONES, BodyParams, Layout};
use mesher::Grid;
use motion::PoseParams;
use rayon::prelude::*;
use serde::Serialize;
use serde_json::{Value, json};
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Most examples one call makes.
pub const MAX_COUNT: usize = 1000;

/// What to generate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SampleOptions {
    /// Number of examples.
    pub count: usize,
    /// Seed of the random streams (example `i` draws from stream `i + 1`, so the first
    /// examples of a larger set equal a smaller set's).
    pub seed: u64,
}

impl Default for SampleOptions {
    /// The committed set: 12 examples, seed 1.
    fn default() -> Self {
        SampleOptions { count: 12, seed: 1 }
    }
}

/// How a body's surface was tessellated (its topology differs from every other body's).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Tessellation {
    /// `quads` (surface nets as they come), `triangles` (its quads split along the shorter
    /// diagonal) or `simplified` (quadric edge collapse of the triangles).
    pub kind: &'static str,
    /// Grid cell size (m).
    pub cell_m: Real,
    /// Orientation of the sampling grid, `Rx Ry Rz` Euler angles (degrees).
    pub grid_rotation_deg: [Real; 3],
    /// Offset of the grid origin, in cells.
    pub grid_shift: [Real; 3],
    /// Vertex budget of the simplification (0 when not simplified).
    pub target_vertices: usize,
}

/// One generated body and its ground truth.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// The model (reference: rigged, with clip and vertex landmarks; example: posed mesh
    /// with point landmarks).
    pub model: Model,
    /// Shape parameters.
    pub params: BodyParams,
    /// Intuitive annotations in [0, 1].
    pub annotations: BTreeMap<String, Real>,
    /// The pose (examples only).
    pub pose: Option<PoseParams>,
    /// Rest joint placement.
    pub layout: Layout,
    /// Posed world position of each joint head (the rest heads for the reference).
    pub posed_heads: Vec<Vec3>,
    /// How the surface was meshed.
    pub tessellation: Tessellation,
}

/// The reference and the examples.
#[derive(Debug, Clone, PartialEq)]
pub struct SampleSet {
    /// The options it was made with.
    pub options: SampleOptions,
    /// The rigged reference.
    pub reference: Sample,
    /// The posed examples, `example_000` first.
    pub examples: Vec<Sample>,
}

/// Generates the reference and `options.count` examples.
///
/// # Errors
/// [`Error::Limit`] for more than [`MAX_COUNT`] examples; [`Error::Cancelled`] when the job is
/// cancelled; [`Error::Invalid`] if a body cannot be meshed into a clean closed surface
/// (which the checks make an error rather than a bad file).
///
/// # Performance
/// About 0.1 s per body on one core (the field sampling and the simplification dominate);
/// bodies are built in parallel.
pub fn generate(options: &SampleOptions, job: &Job) -> Result<SampleSet> {
    if options.count > MAX_COUNT {
        return Err(Error::limit(
            "samples",
            format!("{} examples requested", options.count),
            format!("{MAX_COUNT}"),
            "generate several sets with different seeds",
        ));
    }
    let total = options.count + 1;
    let done = AtomicUsize::new(0);
    let tick = |what: &str| {
        let d = done.fetch_add(1, Ordering::Relaxed) + 1;
        job.progress(d, total, format!("built {what}"));
    };
    job.progress(0, total, "building bodies");
    let (reference, examples) = rayon::join(
        || {
            job.check()?;
            let r = reference::build();
            tick("reference");
            r
        },
        || {
            (0..options.count)
                .into_par_iter()
                .map(|i| {
                    job.check()?;
                    let e = example::build(options.seed, i);
                    tick(&example::name(i));
                    e
                })
                .collect::<Result<Vec<_>>>()
        },
    );
    Ok(SampleSet {
        options: *options,
        reference: reference?,
        examples: examples?,
    })
}

impl SampleSet {
    /// The manifest: each body's parameters, annotations, pose, rest (and posed) joint
    /// heads, and tessellation: the ground truth tests and fitting are checked against.
    pub fn manifest(&self) -> Value {
        let body = |s: &Sample, file: String| {
            let mut v = json!({
                "name": s.model.name,
                "file": file,
                "params": s.params,
                "annotations": s.annotations,
                "rest_joint_heads_m": round_map(&s.layout.heads_by_name()),
                "mesh": {
                    "vertices": s.model.mesh.vertex_count(),
                    "faces": s.model.mesh.face_count(),
                    "triangles": s.model.mesh.triangle_count(),
                    "tessellation": s.tessellation,
                },
            });
            if let Some(p) = &s.pose {
                let posed: BTreeMap<String, [Real; 3]> = BONES
                    .iter()
                    .zip(&s.posed_heads)
                    .map(|((n, _), h)| (n.to_string(), [h.x, h.y, h.z]))
                    .collect();
                v["pose"] = json!(p);
                v["posed_joint_heads_m"] = json!(round_map(&posed));
            }
            v
        };
        json!({
            "format": "populace-samples/1",
            "generator": concat!("populace ", env!("CARGO_PKG_VERSION"), " samples"),
            "seed": self.options.seed,
            "count": self.options.count,
            "units": "m", "up": "+y", "front": "+z", "left": "+x",
            "pose_convention": "bones_deg: R = Rx(x) Ry(y) Rz(z) in degrees, composed onto the bone's rest rotation in its parent's frame (the rest frames are world-aligned); yaw_deg turns the Root about +Y",
            "reference": body(&self.reference, "reference.glb".into()),
            "examples": self.examples.iter().map(|e| body(e, format!("{}.obj", e.model.name))).collect::<Vec<_>>(),
        })
    }

    /// Every file of the set, by name, as the bytes to write: `reference.glb` and its
    /// sidecar, `example_NNN.obj` and sidecars, `manifest.json`.
    ///
    /// # Errors
    /// As [`io::glb::to_bytes`].
    pub fn files(&self) -> Result<Vec<(String, Vec<u8>)>> {
        let mut out = Vec::with_capacity(2 * self.examples.len() + 3);
        let r = &self.reference.model;
        out.push(("reference.glb".to_string(), io::glb::to_bytes(r)?));
        if let Some(lm) = &r.landmarks {
            out.push((
                "reference.landmarks.json".to_string(),
                io::sidecar::to_string(lm).into_bytes(),
            ));
        }
        for e in &self.examples {
            let m = &e.model;
            out.push((
                format!("{}.obj", m.name),
                io::obj::to_string(&m.mesh, &m.name).into_bytes(),
            ));
            if let Some(lm) = &m.landmarks {
                out.push((
                    format!("{}.landmarks.json", m.name),
                    io::sidecar::to_string(lm).into_bytes(),
                ));
            }
        }
        let mut manifest = serde_json::to_string_pretty(&self.manifest())
            .map_err(|e| Error::invalid("manifest", e.to_string(), "report this as a bug"))?;
        manifest.push('\n');
        out.push(("manifest.json".to_string(), manifest.into_bytes()));
        Ok(out)
    }
}

/// The sample skeleton of a body laid out as `l`: joints at the layout's heads, rest frames
/// world-aligned (translations only), bound in the rest pose.
///
/// # Errors
/// None in practice (the bone table is fixed); as [`Skeleton::new`].
pub fn skeleton(l: &Layout) -> Result<Skeleton> {
    let bones = BONES
        .iter()
        .enumerate()
        .map(|(b, (name, parent))| Bone {
            name: name.to_string(),
            parent: *parent,
            rest: Transform::from_translation(match parent {
                Some(p) => l.heads[b] - l.heads[*p],
                None => l.heads[b],
            }),
        })
        .collect();
    Skeleton::new(bones, crate::geom::Mat4::identity(), None)
}

/// The surface of `shape` on `grid` as `kind`, checked; on a defect (a pinch where two
/// sheets come closer than a cell) the grid is shifted and the body meshed again.
fn body_mesh(
    shape: &shape::BodyShape,
    grid: &Grid,
    kind: &'static str,
    target: usize,
    what: &str,
) -> Result<(Mesh, Grid)> {
    let mut g = *grid;
    let mut last = String::new();
    for _ in 0..6 {
        let (pos, mut quads) = mesher::surface_nets(shape, &g);
        mesher::short_diagonals(&pos, &mut quads);
        let mesh = match kind {
            "quads" => {
                let mut polys = Polygons::new();
                quads.iter().for_each(|q| polys.push(q));
                Mesh::from_polygons(pos, polys)
            }
            "triangles" => Mesh::from_triangles(pos, mesher::triangulate(&quads)),
            _ => {
                // Edges at most 4 cells long: an even enough net for skinning at the joints.
                let (p, t) =
                    simplify::simplify(&pos, &mesher::triangulate(&quads), target, 4.0 * g.cell);
                Mesh::from_triangles(p, t)
            }
        };
        match check::surface_problem(&mesh) {
            None => return Ok((mesh, g)),
            Some(p) => last = p,
        }
        g.shift = next_shift(&g.shift);
    }
    Err(Error::invalid(
        format!("sample {what}"),
        format!("no clean surface after 6 grid shifts: {last}"),
        "report this with the seed; another seed avoids it",
    ))
}

/// The grid offset to try after `s` failed: steps that do not repeat for many tries.
fn next_shift(s: &Vec3) -> Vec3 {
    (s + Vec3::new(0.31, 0.17, 0.43)).map(|x| x.fract())
}

/// Euler `Rx Ry Rz` angles (degrees) to a rotation.
fn rotation_deg(e: [Real; 3]) -> Mat3 {
    crate::geom::euler_xyz(e[0].to_radians(), e[1].to_radians(), e[2].to_radians())
}

/// `x` rounded to `1 / per_unit` (keeps files short; far below every tolerance). Dividing
/// the rounded integer by an exact power of ten gives the double nearest the decimal, which
/// prints short.
fn round_to(x: Real, per_unit: Real) -> Real {
    let r = (x * per_unit).round() / per_unit;
    if r == 0.0 { 0.0 } else { r }
}

fn round_map(m: &BTreeMap<String, [Real; 3]>) -> BTreeMap<String, [Real; 3]> {
    m.iter()
        .map(|(k, v)| (k.clone(), v.map(|x| round_to(x, 1e6))))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::job::Cancel;

    #[test]
    fn cancelled_and_oversized_requests_fail_cleanly() {
        let c = Cancel::new();
        c.cancel();
        let r = generate(&SampleOptions { count: 2, seed: 1 }, &Job::with_cancel(c));
        assert!(matches!(r, Err(Error::Cancelled)));
        let r = generate(
            &SampleOptions {
                count: MAX_COUNT + 1,
                seed: 1,
            },
            &Job::silent(),
        );
        assert!(matches!(r, Err(Error::Limit { .. })));
    }

    #[test]
    fn reference_skin_covers_every_vertex() {
        let s = reference::build().unwrap();
        let rig = s.model.rig.as_ref().unwrap();
        assert_eq!(rig.skin.vertex_count(), s.model.mesh.vertex_count());
        for v in 0..rig.skin.vertex_count() {
            let (j, w) = rig.skin.influences(v);
            assert!(!j.is_empty() && j.len() <= weights::KEPT);
            assert!((w.iter().sum::<Real>() - 1.0).abs() < 1e-9);
        }
        assert_eq!(
            s.model.landmarks.as_ref().unwrap().missing_standard().len(),
            0
        );
        assert!(round_to(0.1234567, 1e5) == 0.12346);
    }
}
