//! One example: a body drawn from the seed, meshed its own way, skinned and posed.

use super::body::{BodyParams, Layout};
use super::marks::{contour_planes, find_landmarks, section, spread};
use super::mesher::Grid;
use super::motion::PoseParams;
use super::shape::BodyShape;
use super::{Sample, Tessellation, body_mesh, rotation_deg, round_to, skeleton, weights};
use crate::error::{Error, Result};
use crate::geom::{Real, Vec3, transform_point, transform_vector};
use crate::landmarks::{Anchor, Contour, Landmarks};
use crate::model::Model;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::BTreeMap;

/// Most points kept per contour.
const CONTOUR_POINTS: usize = 16;

/// The file stem of example `i`.
pub fn name(i: usize) -> String {
    format!("example_{i:03}")
}

/// Builds example `i` of the set with seed `seed`.
pub fn build(seed: u64, i: usize) -> Result<Sample> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(i as u64 + 1);
    let (params, annotations) = BodyParams::sample(&mut rng);
    let pose_params = PoseParams::sample(&mut rng);
    // Three tessellations in turn, each on a grid of its own size, tilt and offset.
    let kind = ["quads", "triangles", "simplified"][i % 3];
    let cell = match kind {
        "quads" => rng.random_range(0.017..0.021),
        "triangles" => rng.random_range(0.016..0.020),
        _ => rng.random_range(0.012..0.0145),
    };
    let target = if kind == "simplified" {
        rng.random_range(2800..5200)
    } else {
        0
    };
    let rot_deg = [
        rng.random_range(-25.0..25.0),
        rng.random_range(0.0..90.0),
        rng.random_range(-25.0..25.0),
    ];
    let shift = Vec3::new(rng.random(), rng.random(), rng.random());
    let grid = Grid {
        cell,
        rotation: rotation_deg(rot_deg),
        shift,
    };
    let layout = Layout::new(&params);
    let shape = BodyShape::new(&layout);
    let nm = name(i);
    let (mut mesh, grid) = body_mesh(&shape, &grid, kind, target, &nm)?;
    let tris = mesh.triangles.clone();
    let rest = mesh.positions.clone();
    let marks = find_landmarks(&layout, &rest, &tris);
    let sk = skeleton(&layout)?;
    let skin = weights::skin_weights(&shape, &rest, &mesh.vertex_neighbors());
    let posed = sk.posed(&pose_params.to_pose(&sk));
    let mats = posed.skin_matrices();
    let positions: Vec<Vec3> = skin
        .apply(&rest, &mats)
        .into_iter()
        .map(|p| p.map(|x| round_to(x, 1e5)))
        .collect();
    mesh.set_positions(positions)?;
    let mut lm = Landmarks::default();
    for (n, sp) in marks {
        let p = sp.at(&mesh.positions, &tris).map(|x| round_to(x, 1e6));
        lm.landmarks.insert(n.to_string(), Anchor::Point(p));
    }
    for plane in contour_planes(&layout) {
        let center = transform_point(&mats[plane.bone], &plane.point);
        let normal: Vec3 = plane
            .axes
            .iter()
            .map(|(b, d)| transform_vector(&mats[*b], d).normalize())
            .sum::<Vec3>()
            .normalize();
        let cut = section(&mesh.positions, &tris, &center, &normal).map_err(|m| {
            Error::invalid(
                format!("{nm} contour {}", plane.name),
                m,
                "report this with the seed",
            )
        })?;
        let pts: Vec<Vec3> = cut.into_iter().map(|(_, p)| p).collect();
        lm.contours.insert(
            plane.name.to_string(),
            Contour::Points(spread(&pts, CONTOUR_POINTS)),
        );
    }
    lm.annotations = annotations
        .iter()
        .map(|(k, v)| (k.clone(), round_to(*v, 1e6)))
        .collect();
    lm.extra.insert(
        "source".into(),
        serde_json::json!(format!("populace samples --seed {seed} (procedural)")),
    );
    let mut model = Model::new(nm, mesh);
    model.landmarks = Some(lm);
    let annotations: BTreeMap<String, Real> = model
        .landmarks
        .as_ref()
        .map(|l| l.annotations.clone())
        .unwrap_or_default();
    Ok(Sample {
        model,
        params,
        annotations,
        pose: Some(pose_params),
        layout,
        posed_heads: posed.heads(),
        tessellation: Tessellation {
            kind,
            cell_m: cell,
            grid_rotation_deg: rot_deg,
            grid_shift: [grid.shift.x, grid.shift.y, grid.shift.z],
            target_vertices: target,
        },
    })
}
