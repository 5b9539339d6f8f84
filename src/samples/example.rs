//! One example: a body drawn from the seed, meshed its own way, skinned and posed.

use super::body::{BodyParams, Layout};
use super::marks::{MAX_OFFSET, contour_planes, find_landmarks, section, spread};
use super::mesher::Grid;
use super::motion::PoseParams;
use super::shape::BodyShape;
use super::{
    Sample, Tessellation, body_mesh, check, next_shift, rotation_deg, round_to, skeleton, weights,
};
use crate::error::{Error, Result};
use crate::geom::{Real, Vec3, transform_point, transform_vector};
use crate::landmarks::{Anchor, Contour, Landmarks};
use crate::model::Model;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::BTreeMap;

/// Most points kept per contour.
const CONTOUR_POINTS: usize = 12;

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
        "quads" => rng.random_range(0.018..0.022),
        "triangles" => rng.random_range(0.018..0.022),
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
    let sk = skeleton(&layout)?;
    let posed = sk.posed(&pose_params.to_pose(&sk));
    let mats = posed.skin_matrices();
    // The posed, rounded surface is checked too: posing can crush a sliver of the rest net;
    // then the body is meshed again on a shifted grid.
    let mut grid = grid;
    let mut last = String::new();
    let mut found = None;
    for _ in 0..4 {
        let (rest_mesh, g) = body_mesh(&shape, &grid, kind, target, &nm)?;
        let skin =
            weights::skin_weights(&shape, &rest_mesh.positions, &rest_mesh.vertex_neighbors());
        let positions: Vec<Vec3> = skin
            .apply(&rest_mesh.positions, mats)
            .into_iter()
            .map(|p| p.map(|x| round_to(x, 1e5)))
            .collect();
        let mut mesh = rest_mesh.clone();
        mesh.set_positions(positions)?;
        match check::surface_problem(&mesh) {
            None => {
                found = Some((rest_mesh, mesh, g));
                break;
            }
            Some(p) => {
                last = p;
                grid.shift = next_shift(&g.shift);
            }
        }
    }
    let Some((rest_mesh, mesh, grid)) = found else {
        return Err(Error::invalid(
            format!("sample {nm}"),
            format!("the posed surface is not clean on any grid tried: {last}"),
            "report this with the seed; another seed avoids it",
        ));
    };
    let tris = mesh.triangles.clone();
    let marks = find_landmarks(&layout, &rest_mesh.positions, &tris);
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
        let cut = section(&mesh.positions, &tris, &center, &normal, MAX_OFFSET).map_err(|m| {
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
