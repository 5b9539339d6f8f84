//! Reading glTF / GLB.

use super::checks::{self, Want};
use super::{buffers, extras, look, nodes};
use crate::error::{Error, Location, Result};
use crate::geom::{Mat4, Quat, Real, Vec3};
use crate::io::{Confine, MAX_FACES, MAX_MODEL_BYTES, MAX_VERTICES, model_name, read_bounded};
use crate::mesh::{Mesh, Normals};
use crate::model::{Model, MorphTarget};
use crate::rig::{
    Bone, Channel, ChannelValues, Clip, Interpolation, Rig, Skeleton, SkinWeights, Transform,
};
use gltf::animation::util::ReadOutputs;
use nalgebra as na;
use std::path::Path;

/// Reads a `.glb` or `.gltf` file (external buffers resolved beside it).
///
/// # Errors
/// [`Error::Io`]; [`Error::Format`] naming the byte, accessor or JSON pointer for a truncated
/// container, invalid JSON, a file with no mesh, data outside its buffer, or a vertex whose
/// skin weights are all zero.
pub fn read(path: &Path) -> Result<Model> {
    read_confined(path, &|p| Ok(p.to_path_buf()))
}

/// [`read`], opening an external buffer's file only when `confine` allows it.
///
/// # Errors
/// As [`read`], and [`Error::Format`] naming the buffer that `confine` refuses.
pub(crate) fn read_confined(path: &Path, confine: Confine) -> Result<Model> {
    let bytes = read_bounded(path, MAX_MODEL_BYTES)?;
    let base = path.parent().unwrap_or(Path::new("."));
    let mut model = parse_from(&bytes, path, Some((base, confine)))?;
    model.name = model_name(path);
    Ok(model)
}

fn fmt_err(path: &Path, at: Location, msg: impl Into<String>, hint: &str) -> Error {
    Error::format(path, at, msg, hint)
}

/// Checks the GLB header so a truncated file is named as such (with the byte counts).
fn check_glb_header(bytes: &[u8], path: &Path) -> Result<()> {
    if bytes.len() < 12 || &bytes[0..4] != b"glTF" {
        return Ok(()); // Not binary: parsed as JSON glTF.
    }
    let u32_at =
        |o: usize| u32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]);
    let version = u32_at(4);
    if version != 2 {
        return Err(fmt_err(
            path,
            Location::Byte(4),
            format!("GLB version {version}; only glTF 2.0 is supported"),
            "re-export as glTF 2.0 binary",
        ));
    }
    let declared = u32_at(8) as usize;
    if declared < 12 {
        // The gltf crate subtracts the header's size from this length unchecked.
        return Err(fmt_err(
            path,
            Location::Byte(8),
            format!(
                "GLB header declares a length of {declared} bytes, shorter than the header itself"
            ),
            "the file is damaged; export it again",
        ));
    }
    if declared > bytes.len() {
        return Err(fmt_err(
            path,
            Location::Byte(bytes.len() as u64),
            format!(
                "truncated GLB: the header declares {declared} bytes but the file has {}",
                bytes.len()
            ),
            "the download or copy was cut short; copy or export the file again",
        ));
    }
    let mut off = 12usize;
    while off + 8 <= declared {
        let len = u32_at(off) as usize;
        if off + 8 + len > declared {
            return Err(fmt_err(
                path,
                Location::Byte(off as u64),
                format!(
                    "truncated GLB: chunk at byte {off} declares {len} bytes, past the end of the file"
                ),
                "the file was cut short; copy or export it again",
            ));
        }
        off += 8 + len;
    }
    Ok(())
}

/// Parses glTF or GLB bytes; `path` names errors and resolves external buffers.
///
/// # Errors
/// As [`read`].
pub fn parse(bytes: &[u8], path: &Path) -> Result<Model> {
    let base = path.parent().unwrap_or(Path::new("."));
    parse_from(bytes, path, Some((base, &|p| Ok(p.to_path_buf()))))
}

/// Parses a GLB stored inside another file (the database's reference): buffers must be in
/// the GLB itself; `path` names errors.
///
/// # Errors
/// As [`read`], and [`Error::Format`] for a buffer in an external file.
pub(crate) fn parse_embedded(bytes: &[u8], path: &Path) -> Result<Model> {
    parse_from(bytes, path, None)
}

/// Most morph-target deltas (targets x vertices) read: the shape-space GLBs populace writes
/// hold tens of targets on thousands of vertices, far below it.
const MAX_MORPH_DELTAS: usize = 16_000_000;
/// Most keys in one animation accessor.
const MAX_KEYS: usize = 1_000_000;
/// Most key times and values read over all channels.
const MAX_ANIMATION_VALUES: usize = 16_000_000;
/// Most joints in a skin (JOINTS_n indices are 16-bit).
const MAX_JOINTS: usize = 1 << 16;

fn want(
    what: &'static str,
    types: &'static [gltf::accessor::DataType],
    dims: &'static [gltf::accessor::Dimensions],
    max_count: usize,
) -> Want {
    Want {
        what,
        types,
        dims,
        max_count,
    }
}

/// `base`: the folder external buffers resolve against and the check their files pass, or
/// `None` to refuse them.
fn parse_from(bytes: &[u8], path: &Path, base: Option<(&Path, Confine)>) -> Result<Model> {
    use gltf::accessor::Dimensions::{Mat4 as M4, Scalar, Vec3 as V3, Vec4 as V4};
    check_glb_header(bytes, path)?;
    // Validated in two steps: gltf-json's validation indexes the POSITION accessor before it
    // checks the index, so that index is checked first.
    let raw = gltf::Gltf::from_slice_without_validation(bytes).map_err(|e| gltf_error(e, path))?;
    checks::position_indices(raw.document.as_json(), path)?;
    let gltf = gltf::Gltf {
        document: gltf::Document::from_json(raw.document.into_json())
            .map_err(|e| gltf_error(e, path))?,
        blob: raw.blob,
    };
    let buffers = buffers::load(&gltf.document, base, gltf.blob.clone(), path)?;
    let look = look::read(&gltf.document, &buffers, base, path)?;
    let doc = &gltf.document;
    let get = |b: gltf::Buffer| buffers.get(b.index()).map(|d| &d[..]);
    let check = |acc: &gltf::Accessor, w: &Want| checks::accessor(acc, w, &buffers, path);

    // The first skinned mesh node, else the first mesh node.
    let nodes: Vec<gltf::Node> = doc.nodes().collect();
    let mesh_node = nodes
        .iter()
        .find(|n| n.mesh().is_some() && n.skin().is_some())
        .or_else(|| nodes.iter().find(|n| n.mesh().is_some()))
        .ok_or_else(|| {
            fmt_err(
                path,
                Location::Pointer("/nodes".into()),
                "the file has no mesh (no node references a mesh)",
                "export the character's mesh, not only its skeleton or animation",
            )
        })?;
    let gmesh = mesh_node.mesh().expect("checked above");
    let mut notes = Vec::new();
    let mesh_count = doc.meshes().count();
    if mesh_count > 1 {
        notes.push(format!(
            "{} other meshes in the file were ignored (populace reads one body mesh)",
            mesh_count - 1
        ));
    }

    // World matrices of all nodes (for unskinned meshes and nested skeletons).
    let tree = nodes::hierarchy(&nodes, path)?;
    let (parent_of, local, world) = (&tree.parent, &tree.local, &tree.world);

    let mut positions: Vec<Vec3> = Vec::new();
    let mut normals: Vec<Vec3> = Vec::new();
    let mut have_normals = true;
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    let mut influences: Vec<Vec<(u16, Real)>> = Vec::new();
    let mut morphs: Vec<Vec<Vec3>> = Vec::new();
    let mut extras = extras::Extras::default();
    let target_names: Vec<String> = gmesh
        .extras()
        .as_ref()
        .and_then(|r| serde_json::from_str::<serde_json::Value>(r.get()).ok())
        .and_then(|v| v.get("targetNames").cloned())
        .and_then(|v| serde_json::from_value(v).ok())
        .unwrap_or_default();
    let skinned = mesh_node.skin().is_some();
    // An unskinned mesh is placed by its node: positions by the world matrix, morph deltas
    // (offsets of positions) by its linear part, normals by the inverse transpose of that
    // (renormalized), so that all three stay consistent under rotation and scale.
    let node_world = world[mesh_node.index()];
    let linear: na::Matrix3<Real> = node_world.fixed_view::<3, 3>(0, 0).into_owned();
    let normal_matrix = linear.try_inverse().map_or(linear, |inv| inv.transpose());
    let place_normal = |n: Vec3| {
        if skinned {
            n
        } else {
            (normal_matrix * n).try_normalize(1e-12).unwrap_or(n)
        }
    };
    let place_delta = |d: Vec3| if skinned { d } else { linear * d };
    for prim in gmesh.primitives() {
        let pptr = format!("/meshes/{}/primitives/{}", gmesh.index(), prim.index());
        if prim.mode() != gltf::mesh::Mode::Triangles {
            notes.push(format!(
                "{pptr}: {:?} primitive ignored (only triangles are read)",
                prim.mode()
            ));
            continue;
        }
        let reader = prim.reader(get);
        let base = positions.len() as u32;
        let first_triangle = triangles.len();
        let pos_acc = prim.get(&gltf::Semantic::Positions).ok_or_else(|| {
            fmt_err(
                path,
                Location::Pointer(format!("{pptr}/attributes")),
                "primitive has no POSITION",
                "export vertex positions",
            )
        })?;
        check(
            &pos_acc,
            &want("POSITION", checks::FLOAT, &[V3], MAX_VERTICES),
        )?;
        if positions.len() + pos_acc.count() > MAX_VERTICES {
            return Err(Error::limit(
                path.display().to_string(),
                "too many vertices",
                MAX_VERTICES,
                "decimate the model",
            ));
        }
        let pos: Vec<[f32; 3]> = reader
            .read_positions()
            .map(|it| it.collect())
            .ok_or_else(|| outside(path, pos_acc.index()))?;
        if pos.len() != pos_acc.count() {
            return Err(outside(path, pos_acc.index()));
        }
        let n_new = pos.len();
        if let Some(a) = prim.get(&gltf::Semantic::Normals) {
            check(&a, &want("NORMAL", checks::FLOAT, &[V3], MAX_VERTICES))?;
        }
        if let Some(a) = prim.indices() {
            check(
                &a,
                &want("indices", checks::INDEX, &[Scalar], 3 * MAX_FACES),
            )?;
        }
        for set in 0..2 {
            if let Some(a) = prim.get(&gltf::Semantic::Joints(set)) {
                check(&a, &want("JOINTS", checks::JOINT, &[V4], MAX_VERTICES))?;
            }
            if let Some(a) = prim.get(&gltf::Semantic::Weights(set)) {
                check(&a, &want("WEIGHTS", checks::WEIGHT, &[V4], MAX_VERTICES))?;
            }
        }
        let targets = prim.morph_targets().count();
        if targets
            .max(morphs.len())
            .saturating_mul(positions.len() + n_new)
            > MAX_MORPH_DELTAS
        {
            return Err(Error::limit(
                path.display().to_string(),
                format!(
                    "{targets} morph targets on {} vertices",
                    positions.len() + n_new
                ),
                format!("{MAX_MORPH_DELTAS} target-vertex pairs"),
                "export fewer morph targets (or none: populace makes its own shape space)",
            ));
        }
        for t in prim.morph_targets() {
            for a in [t.positions(), t.normals(), t.tangents()]
                .into_iter()
                .flatten()
            {
                check(
                    &a,
                    &want("a morph target", checks::FLOAT, &[V3], MAX_VERTICES),
                )?;
            }
        }
        for (k, p) in pos.iter().enumerate() {
            let v = Vec3::new(p[0] as Real, p[1] as Real, p[2] as Real);
            if !(v.x.is_finite() && v.y.is_finite() && v.z.is_finite()) {
                return Err(fmt_err(
                    path,
                    Location::Accessor(pos_acc.index()),
                    format!("POSITION of vertex {k} is not finite"),
                    "fix the model's geometry and export again",
                ));
            }
            positions.push(if skinned {
                v
            } else {
                crate::geom::transform_point(&node_world, &v)
            });
        }
        match reader.read_normals() {
            Some(it) if have_normals => {
                let ns: Vec<[f32; 3]> = it.collect();
                if ns.len() == n_new {
                    normals.extend(ns.iter().map(|n| {
                        place_normal(Vec3::new(n[0] as Real, n[1] as Real, n[2] as Real))
                    }));
                } else {
                    have_normals = false;
                }
            }
            _ => have_normals = false,
        }
        match reader.read_indices() {
            Some(idx) => {
                let idx: Vec<u32> = idx.into_u32().collect();
                if !idx.len().is_multiple_of(3) {
                    let a = prim.indices().map_or(0, |a| a.index());
                    return Err(fmt_err(
                        path,
                        Location::Accessor(a),
                        format!("{} indices is not a multiple of 3", idx.len()),
                        "export triangulated geometry",
                    ));
                }
                if let Some(&bad) = idx.iter().find(|&&i| i as usize >= n_new) {
                    let a = prim.indices().map_or(0, |a| a.index());
                    return Err(fmt_err(
                        path,
                        Location::Accessor(a),
                        format!("index {bad} is out of range for {n_new} vertices"),
                        "the file is corrupt; export it again",
                    ));
                }
                triangles.extend(
                    idx.chunks_exact(3)
                        .map(|t| [base + t[0], base + t[1], base + t[2]]),
                );
            }
            None if prim.indices().is_some() => {
                return Err(outside(path, prim.indices().map_or(0, |a| a.index())));
            }
            None => triangles.extend(
                (0..n_new as u32 / 3).map(|t| [base + 3 * t, base + 3 * t + 1, base + 3 * t + 2]),
            ),
        }
        if triangles.len() > MAX_FACES {
            return Err(Error::limit(
                path.display().to_string(),
                "too many triangles",
                MAX_FACES,
                "decimate the model",
            ));
        }
        extras.primitive(
            &prim,
            &reader,
            &check,
            n_new,
            triangles.len() - first_triangle,
            path,
        )?;
        if skinned {
            let mut rows: Vec<Vec<(u16, Real)>> = vec![Vec::new(); n_new];
            for set in 0..2u32 {
                let (Some(j), Some(w)) = (reader.read_joints(set), reader.read_weights(set)) else {
                    continue;
                };
                let j: Vec<[u16; 4]> = j.into_u16().collect();
                let w: Vec<[f32; 4]> = w.into_f32().collect();
                if j.len() != n_new || w.len() != n_new {
                    let a = prim
                        .get(&gltf::Semantic::Weights(set))
                        .map_or(0, |a| a.index());
                    return Err(outside(path, a));
                }
                for v in 0..n_new {
                    for k in 0..4 {
                        if w[v][k] != 0.0 {
                            rows[v].push((j[v][k], w[v][k] as Real));
                        }
                    }
                }
            }
            influences.extend(rows);
        }
        for (t, target) in reader.read_morph_targets().enumerate() {
            let (p, _, _) = target;
            let deltas: Vec<Vec3> = match p {
                Some(it) => it
                    .map(|d| place_delta(Vec3::new(d[0] as Real, d[1] as Real, d[2] as Real)))
                    .collect(),
                None => vec![Vec3::zeros(); n_new],
            };
            if deltas.len() != n_new {
                let a = prim
                    .morph_targets()
                    .nth(t)
                    .and_then(|m| m.positions())
                    .map_or(0, |a| a.index());
                return Err(fmt_err(
                    path,
                    Location::Accessor(a),
                    format!(
                        "morph target {t} moves {} vertices but the primitive has {n_new}",
                        deltas.len()
                    ),
                    "a morph target needs one delta per vertex; export the shape keys again",
                ));
            }
            if morphs.len() <= t {
                morphs.resize(t + 1, vec![Vec3::zeros(); base as usize]);
            }
            morphs[t].extend(deltas);
        }
        for m in &mut morphs {
            m.resize(positions.len(), Vec3::zeros());
        }
    }
    if positions.is_empty() || triangles.is_empty() {
        return Err(fmt_err(
            path,
            Location::Pointer(format!("/meshes/{}", gmesh.index())),
            "the mesh has no triangles",
            "export the body as a triangle mesh",
        ));
    }
    // The file's copies of a vertex (split at UV seams) become one vertex of the surface.
    let layout = extras::weld_file(
        extras,
        &mut positions,
        &mut triangles,
        &mut normals,
        &mut influences,
        &mut morphs,
    );
    let mut mesh = Mesh::from_triangles(positions, triangles);
    if have_normals && normals.len() == mesh.vertex_count() {
        mesh.normals = Some(Normals::PerVertex(normals));
    }
    let mut model = Model::new(model_name(path), mesh);
    model.layout = layout;
    model.look = look;
    model.morphs = morphs
        .into_iter()
        .enumerate()
        .map(|(i, deltas)| MorphTarget {
            name: target_names
                .get(i)
                .cloned()
                .unwrap_or_else(|| format!("target_{i}")),
            deltas,
        })
        .collect();

    if let Some(skin) = mesh_node.skin() {
        let sptr = format!("/skins/{}", skin.index());
        let joints: Vec<gltf::Node> = skin.joints().collect();
        if joints.len() > MAX_JOINTS {
            return Err(Error::limit(
                path.display().to_string(),
                format!("the skin has {} joints", joints.len()),
                MAX_JOINTS,
                "JOINTS_n indices are 16-bit; export the rig again",
            ));
        }
        // node -> joint (the first, if a node is listed twice)
        let mut node_to_bone: Vec<Option<usize>> = vec![None; nodes.len()];
        for (ji, j) in joints.iter().enumerate().rev() {
            node_to_bone[j.index()] = Some(ji);
        }
        let joint_of = |node: usize| node_to_bone[node];
        let ancestor = nodes::joint_ancestors(&tree, &node_to_bone);
        let mut frame: Option<Mat4> = None;
        let mut bones = Vec::with_capacity(joints.len());
        for (ji, j) in joints.iter().enumerate() {
            let parent = ancestor[j.index()].and_then(joint_of);
            let rest_m = match (parent, parent_of[j.index()]) {
                (Some(pj), Some(direct)) if joints[pj].index() == direct => local[j.index()],
                (Some(pj), _) => {
                    let pw = world[joints[pj].index()];
                    pw.try_inverse().unwrap_or_else(Mat4::identity) * world[j.index()]
                }
                (None, direct) => {
                    let f = direct.map_or_else(Mat4::identity, |d| world[d]);
                    match frame {
                        None => frame = Some(f),
                        Some(prev) if (prev - f).abs().max() > 1e-6 => {
                            return Err(fmt_err(
                                path,
                                Location::Pointer(sptr.clone()),
                                "the skin's root joints hang from differently transformed nodes",
                                "parent all root joints under one armature node",
                            ));
                        }
                        _ => {}
                    }
                    local[j.index()]
                }
            };
            bones.push(Bone {
                name: j
                    .name()
                    .map_or_else(|| format!("joint_{ji}"), str::to_string),
                parent,
                rest: Transform::from_matrix(&rest_m),
            });
        }
        let ibm: Option<Vec<Mat4>> = match skin.inverse_bind_matrices() {
            Some(acc) => {
                check(
                    &acc,
                    &want("inverse bind matrices", checks::FLOAT, &[M4], MAX_JOINTS),
                )?;
                let r = skin.reader(get);
                let m: Vec<Mat4> = r
                    .read_inverse_bind_matrices()
                    .map(|it| it.map(|m| Mat4::from_fn(|r, c| m[c][r] as Real)).collect())
                    .ok_or_else(|| outside(path, acc.index()))?;
                if m.len() != joints.len() {
                    return Err(fmt_err(
                        path,
                        Location::Accessor(acc.index()),
                        format!(
                            "{} inverse bind matrices for {} joints",
                            m.len(),
                            joints.len()
                        ),
                        "export the skin again",
                    ));
                }
                Some(m)
            }
            None => None,
        };
        let skeleton = Skeleton::new(bones, frame.unwrap_or_else(Mat4::identity), ibm)
            .map_err(|e| e.in_file(path))?;
        if influences.len() != model.mesh.vertex_count() {
            return Err(fmt_err(
                path,
                Location::Pointer(format!("/meshes/{}", gmesh.index())),
                "some primitives of the skinned mesh have no JOINTS_0/WEIGHTS_0",
                "weight every primitive",
            ));
        }
        let (weights, report) = SkinWeights::from_influences(influences);
        if let Some(v) = report.first_unweighted {
            return Err(fmt_err(
                path,
                Location::Pointer(format!(
                    "/meshes/{}/primitives/0/attributes/WEIGHTS_0",
                    gmesh.index()
                )),
                format!(
                    "the skin weights of vertex {v} are all zero ({} vertices have no weight)",
                    report.unweighted
                ),
                "weight every vertex to at least one bone (Blender: Weights > Normalize All, or assign to the nearest bone)",
            ));
        }
        if report.over_four > 0 || report.renormalized > 0 || report.trimmed > 0 {
            notes.push(format!(
                "skin: {} vertices have more than 4 influences (kept in memory, the heaviest 4 are exported), {} renormalized, {} trimmed to 8",
                report.over_four, report.renormalized, report.trimmed
            ));
        }
        if let Some(j) = weights.max_joint()
            && j as usize >= skeleton.bone_count()
        {
            return Err(fmt_err(
                path,
                Location::Pointer(format!(
                    "/meshes/{}/primitives/0/attributes/JOINTS_0",
                    gmesh.index()
                )),
                format!(
                    "joint index {j} but the skin has {} joints",
                    skeleton.bone_count()
                ),
                "export the skin again",
            ));
        }
        let rig = Rig::new(skeleton, weights).map_err(|e| e.in_file(path))?;
        let (clips, anim_notes) = read_clips(doc, &get, &check, &node_to_bone, path)?;
        notes.extend(anim_notes);
        for c in &clips {
            c.validate(rig.skeleton.bone_count())
                .map_err(|e| e.in_file(path))?;
        }
        model.clips = clips;
        model.rig = Some(rig);
    } else if doc.animations().count() > 0 {
        notes.push("animations ignored: the mesh has no skin".into());
    }
    model.notes = notes;
    Ok(model)
}

fn outside(path: &Path, accessor: usize) -> Error {
    Error::format(
        path,
        Location::Accessor(accessor),
        "the accessor's data lies outside its buffer (or has the wrong type)",
        "the file is truncated or corrupt; export it again",
    )
}

fn gltf_error(e: gltf::Error, path: &Path) -> Error {
    match e {
        gltf::Error::Validation(errs) => {
            let (p, err) = &errs[0];
            Error::format(
                path,
                Location::Pointer(format!(
                    "/{}",
                    p.as_str()
                        .replace('.', "/")
                        .replace(['[', ']'], "/")
                        .replace("//", "/")
                        .trim_end_matches('/')
                )),
                format!("invalid glTF: {err} ({} problem(s) in all)", errs.len()),
                "validate the file (gltf-validator) and fix its exporter settings",
            )
        }
        gltf::Error::Binary(b) => Error::format(
            path,
            Location::File,
            format!("malformed GLB container: {b}"),
            "the file is truncated or not a GLB; export it again",
        ),
        gltf::Error::Deserialize(j) => Error::format(
            path,
            Location::Line(j.line()),
            format!("invalid glTF JSON: {j}"),
            "the file is corrupt or not glTF; export it again",
        ),
        gltf::Error::BufferLength {
            buffer,
            expected,
            actual,
        } => Error::format(
            path,
            Location::Pointer(format!("/buffers/{buffer}")),
            format!("buffer {buffer} should hold {expected} bytes but has {actual}"),
            "the file (or its .bin) is truncated; copy or export it again",
        ),
        gltf::Error::MissingBlob => Error::format(
            path,
            Location::Pointer("/buffers/0".into()),
            "the GLB has no binary chunk but a buffer needs one",
            "export the file again",
        ),
        gltf::Error::Io(io) => Error::io(path, io),
        other => Error::format(
            path,
            Location::File,
            format!("cannot read glTF: {other}"),
            "export the file again as GLB",
        ),
    }
}

fn read_clips<'a>(
    doc: &gltf::Document,
    get: &(impl Fn(gltf::Buffer<'_>) -> Option<&'a [u8]> + Clone),
    check: &impl Fn(&gltf::Accessor, &Want) -> Result<()>,
    node_to_bone: &[Option<usize>],
    path: &Path,
) -> Result<(Vec<Clip>, Vec<String>)> {
    use gltf::accessor::Dimensions::{Scalar, Vec3 as V3, Vec4 as V4};
    use gltf::animation::Property;
    use gltf::json::validation::Checked;
    let mut clips = Vec::new();
    let mut notes = Vec::new();
    // Channels may share accessors, so the file's size does not bound what they expand to.
    let mut values_read = 0usize;
    for (ai, anim) in doc.animations().enumerate() {
        let name = anim
            .name()
            .map_or_else(|| format!("clip_{ai}"), str::to_string);
        let mut channels = Vec::new();
        for (ci, ch) in anim.channels().enumerate() {
            let node = ch.target().node().index();
            let Some(bone) = node_to_bone.get(node).copied().flatten() else {
                notes.push(format!(
                    "clip {name:?}: a channel on node {node} (not a joint) was ignored"
                ));
                continue;
            };
            // The gltf crate unwraps these two enums; its validation lets an unknown
            // target path through (found by the glb fuzz target), so both are checked here.
            let json = doc.as_json().animations.get(ai).and_then(|a| {
                let c = a.channels.get(ci)?;
                Some((
                    &c.target.path,
                    &a.samplers.get(c.sampler.value())?.interpolation,
                ))
            });
            if !matches!(json, Some((Checked::Valid(_), Checked::Valid(_)))) {
                return Err(Error::format(
                    path,
                    Location::Pointer(format!("/animations/{ai}/channels/{ci}")),
                    "the channel's target path or its sampler's interpolation is not one glTF defines",
                    "the file is corrupt or its exporter is broken; export it again",
                ));
            }
            let interpolation = match ch.sampler().interpolation() {
                gltf::animation::Interpolation::Linear => Interpolation::Linear,
                gltf::animation::Interpolation::Step => Interpolation::Step,
                gltf::animation::Interpolation::CubicSpline => Interpolation::CubicSpline,
            };
            let property = ch.target().property();
            if property == Property::MorphTargetWeights {
                notes.push(format!("clip {name:?}: morph-weight channel ignored"));
                continue;
            }
            let (input, output) = (ch.sampler().input(), ch.sampler().output());
            check(
                &input,
                &want("key times", checks::FLOAT, &[Scalar], MAX_KEYS),
            )?;
            let (types, dims) = match property {
                Property::Rotation => (checks::ROTATION, &[V4]),
                _ => (checks::FLOAT, &[V3]),
            };
            check(&output, &want("key values", types, dims, 3 * MAX_KEYS))?;
            values_read += input.count() + output.count();
            if values_read > MAX_ANIMATION_VALUES {
                return Err(Error::limit(
                    path.display().to_string(),
                    "too many animation keys in all",
                    MAX_ANIMATION_VALUES,
                    "export fewer or shorter clips",
                ));
            }
            let r = ch.reader(get.clone());
            let in_acc = input.index();
            let out_acc = output.index();
            let times: Vec<Real> = r
                .read_inputs()
                .ok_or_else(|| outside(path, in_acc))?
                .map(|t| t as Real)
                .collect();
            let v3 = |a: [f32; 3]| Vec3::new(a[0] as Real, a[1] as Real, a[2] as Real);
            let values = match r.read_outputs().ok_or_else(|| outside(path, out_acc))? {
                ReadOutputs::Translations(it) => ChannelValues::Translation(it.map(v3).collect()),
                ReadOutputs::Scales(it) => ChannelValues::Scale(it.map(v3).collect()),
                ReadOutputs::Rotations(it) => ChannelValues::Rotation(
                    it.into_f32()
                        .map(|q| {
                            Quat::new_normalize(na::Quaternion::new(
                                q[3] as Real,
                                q[0] as Real,
                                q[1] as Real,
                                q[2] as Real,
                            ))
                        })
                        .collect(),
                ),
                ReadOutputs::MorphTargetWeights(_) => {
                    notes.push(format!("clip {name:?}: morph-weight channel ignored"));
                    continue;
                }
            };
            channels.push(Channel {
                bone,
                interpolation,
                times,
                values,
            });
        }
        clips.push(Clip { name, channels });
    }
    Ok((clips, notes))
}

#[cfg(test)]
mod tests;
