//! The foundation's hot paths: GLB load, OBJ parse, skinning.

use super::{Stats, measure};
use populace::io;
use populace::rig::Pose;
use std::path::Path;

/// Loads `reference.glb`, parses a 13k-vertex example OBJ, skins 13k vertices with 53 joints.
pub fn run(data: &Path, repeats: usize) -> anyhow::Result<Vec<Stats>> {
    let glb = data.join("reference.glb");
    let obj = data.join("examples/body_000.obj");
    let mut out = Vec::new();
    out.push(measure(
        "load reference.glb (13,380 v, 53 joints, walk)",
        repeats,
        || io::glb::read(&glb).expect("reference loads"),
    ));
    let bytes = std::fs::read(&obj)?;
    out.push(measure(
        "parse examples/body_000.obj (13,380 v, quads)",
        repeats,
        || io::obj::parse(&bytes, &obj).expect("example parses"),
    ));
    let model = io::load(&glb)?;
    let rig = model.require_rig()?;
    let clip = model
        .clip("walk")
        .ok_or_else(|| anyhow::anyhow!("no walk clip"))?;
    let pose: Pose = clip.sample(&rig.skeleton, 0.25);
    out.push(measure(
        "sample walk + pose 53 joints",
        repeats * 10,
        || rig.skeleton.posed(&clip.sample(&rig.skeleton, 0.25)).skin,
    ));
    let mats = rig.skeleton.posed(&pose).skin;
    let rest = &model.mesh.positions;
    let mut st = measure(
        "skin 13,380 vertices x 4 influences (LBS)",
        repeats * 10,
        || rig.skin.apply(rest, &mats),
    );
    st.extra = serde_json::json!({ "threads": rayon::current_num_threads() });
    out.push(st);
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build()?;
    out.push(measure(
        "skin 13,380 vertices, 1 thread",
        repeats * 10,
        || one.install(|| rig.skin.apply(rest, &mats)),
    ));
    Ok(out)
}
