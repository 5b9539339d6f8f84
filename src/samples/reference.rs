//! The reference: a rigged, animated, landmarked low-poly body in the rest A-pose.

use super::body::{BodyParams, Layout};
use super::marks::{MAX_OFFSET, contour_planes, find_landmarks, section};
use super::mesher::Grid;
use super::shape::BodyShape;
use super::{Sample, Tessellation, body_mesh, motion, skeleton, weights};
use crate::error::{Error, Result};
use crate::geom::{Mat3, Vec3};
use crate::landmarks::{Anchor, Contour, Landmarks};
use crate::model::Model;
use crate::rig::Rig;
use std::collections::BTreeMap;

/// Cell of the fine grid the reference is simplified from (m).
const CELL: f64 = 0.011;
/// Vertex budget of the reference (the issue asks for 1,000 to 3,000).
pub const TARGET_VERTICES: usize = 2600;

/// Builds the reference body.
pub fn build() -> Result<Sample> {
    let params = BodyParams::reference();
    let layout = Layout::new(&params);
    let shape = BodyShape::new(&layout);
    let grid = Grid {
        cell: CELL,
        rotation: Mat3::identity(),
        shift: Vec3::zeros(),
    };
    let (mut mesh, grid) = body_mesh(&shape, &grid, "simplified", TARGET_VERTICES, "reference")?;
    let contours = snap_contours(&shape, &layout, &mut mesh.positions, &mesh.triangles)?;
    let mut lm = Landmarks::default();
    for (name, sp) in find_landmarks(&layout, &mesh.positions, &mesh.triangles) {
        lm.landmarks.insert(
            name.to_string(),
            Anchor::Vertex(sp.nearest_corner(&mesh.triangles)),
        );
    }
    lm.contours = contours;
    lm.annotations = BodyParams::reference_annotations();
    lm.extra.insert(
        "source".into(),
        serde_json::json!("populace samples (procedural, no external assets)"),
    );
    let sk = skeleton(&layout)?;
    let skin = weights::skin_weights(&shape, &mesh.positions, &mesh.vertex_neighbors());
    let rig = Rig::new(sk, skin)?;
    let heads = rig.skeleton.rest_heads();
    let mut model = Model::new("reference", mesh);
    model.rig = Some(rig);
    model.clips = vec![motion::walk_clip()];
    model.landmarks = Some(lm);
    Ok(Sample {
        model,
        params,
        annotations: BodyParams::reference_annotations(),
        pose: None,
        layout,
        posed_heads: heads,
        tessellation: Tessellation {
            kind: "simplified",
            cell_m: CELL,
            grid_rotation_deg: [0.0; 3],
            grid_shift: [grid.shift.x, grid.shift.y, grid.shift.z],
            target_vertices: TARGET_VERTICES,
        },
    })
}

/// Finds each contour as the vertices next to its plane section and slides them along the
/// surface into the plane, so a contour given by vertex indices is planar to float precision.
/// A vertex whose move would tip one of its triangles over is left out.
fn snap_contours(
    shape: &BodyShape,
    layout: &Layout,
    positions: &mut [Vec3],
    tris: &[[u32; 3]],
) -> Result<BTreeMap<String, Contour>> {
    let mut vt: Vec<Vec<u32>> = vec![Vec::new(); positions.len()];
    for (f, t) in tris.iter().enumerate() {
        for &k in t {
            vt[k as usize].push(f as u32);
        }
    }
    let normal = |p: &[Vec3], f: u32| {
        let t = tris[f as usize].map(|k| p[k as usize]);
        (t[1] - t[0]).cross(&(t[2] - t[0]))
    };
    let mut out = BTreeMap::new();
    for plane in contour_planes(layout) {
        let n: Vec3 = plane.axes.iter().map(|(_, d)| *d).sum::<Vec3>().normalize();
        let cut = section(positions, tris, &plane.point, &n, MAX_OFFSET).map_err(|m| {
            Error::invalid(
                format!("reference contour {}", plane.name),
                m,
                "report this as a bug",
            )
        })?;
        let mut members: Vec<u32> = Vec::new();
        for ((a, b), _) in cut {
            let da = (positions[a as usize] - plane.point).dot(&n).abs();
            let db = (positions[b as usize] - plane.point).dot(&n).abs();
            let v = if da <= db { a } else { b };
            if !members.contains(&v) {
                members.push(v);
            }
        }
        let mut kept = Vec::with_capacity(members.len());
        for v in members {
            let old = positions[v as usize];
            let before: Vec<Vec3> = vt[v as usize]
                .iter()
                .map(|&f| normal(positions, f))
                .collect();
            let on_plane = old - n * (old - plane.point).dot(&n);
            positions[v as usize] = shape.project(&on_plane, 0.01, Some(&n));
            let ok = vt[v as usize].iter().zip(&before).all(|(&f, b)| {
                let a = normal(positions, f);
                a.dot(b) > 0.5 * a.norm() * b.norm()
            });
            if ok {
                kept.push(v);
            } else {
                positions[v as usize] = old;
            }
        }
        if kept.len() < 3 {
            return Err(Error::invalid(
                format!("reference contour {}", plane.name),
                format!("only {} vertices could be put on the plane", kept.len()),
                "report this as a bug",
            ));
        }
        out.insert(plane.name.to_string(), Contour::Vertices(kept));
    }
    Ok(out)
}
