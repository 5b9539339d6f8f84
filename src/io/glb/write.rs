//! Writing GLB.

use super::look::{self, ImagePolicy};
use crate::error::{Error, Result};
use crate::geom::{Mat4, Vec3};
use crate::model::Model;
use crate::rig::{ChannelValues, Interpolation};
use serde_json::{Value, json};

const ARRAY_BUFFER: u32 = 34962;
const ELEMENT_ARRAY_BUFFER: u32 = 34963;
const FLOAT: u32 = 5126;
const UNSIGNED_SHORT: u32 = 5123;
const UNSIGNED_INT: u32 = 5125;

/// The binary chunk being assembled, with its buffer views and accessors.
#[derive(Default)]
struct Bin {
    data: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
}

impl Bin {
    fn view(&mut self, bytes: &[u8], target: Option<u32>) -> usize {
        while !self.data.len().is_multiple_of(4) {
            self.data.push(0);
        }
        let mut v =
            json!({ "buffer": 0, "byteOffset": self.data.len(), "byteLength": bytes.len() });
        if let Some(t) = target {
            v["target"] = json!(t);
        }
        self.data.extend_from_slice(bytes);
        self.views.push(v);
        self.views.len() - 1
    }

    /// Adds an f32 accessor of `ty` ("SCALAR", "VEC3", ...) with `width` components.
    fn floats(
        &mut self,
        values: &[f32],
        width: usize,
        ty: &str,
        target: Option<u32>,
        min_max: bool,
    ) -> usize {
        let bytes: Vec<u8> = values.iter().flat_map(|f| f.to_le_bytes()).collect();
        let view = self.view(&bytes, target);
        let count = values.len() / width;
        let mut a =
            json!({ "bufferView": view, "componentType": FLOAT, "count": count, "type": ty });
        if min_max && count > 0 {
            let mut mn = vec![f32::INFINITY; width];
            let mut mx = vec![f32::NEG_INFINITY; width];
            for e in values.chunks_exact(width) {
                for k in 0..width {
                    mn[k] = mn[k].min(e[k]);
                    mx[k] = mx[k].max(e[k]);
                }
            }
            a["min"] = json!(mn);
            a["max"] = json!(mx);
        }
        self.accessors.push(a);
        self.accessors.len() - 1
    }

    fn u16s(&mut self, values: &[u16], ty: &str, count: usize, target: Option<u32>) -> usize {
        let bytes: Vec<u8> = values.iter().flat_map(|f| f.to_le_bytes()).collect();
        let view = self.view(&bytes, target);
        self.accessors.push(json!({ "bufferView": view, "componentType": UNSIGNED_SHORT, "count": count, "type": ty }));
        self.accessors.len() - 1
    }

    fn u32s(&mut self, values: &[u32], target: Option<u32>) -> usize {
        let bytes: Vec<u8> = values.iter().flat_map(|f| f.to_le_bytes()).collect();
        let view = self.view(&bytes, target);
        let (mn, mx) = (
            values.iter().min().copied().unwrap_or(0),
            values.iter().max().copied().unwrap_or(0),
        );
        self.accessors.push(json!({ "bufferView": view, "componentType": UNSIGNED_INT, "count": values.len(), "type": "SCALAR", "min": [mn], "max": [mx] }));
        self.accessors.len() - 1
    }
}

/// Per-vertex data of one attribute.
enum Data {
    F(Vec<f32>),
    U16(Vec<u16>),
}

/// The vertex attributes: written at once (one primitive) or kept for each primitive to
/// write the vertices it uses.
struct Deferred {
    now: bool,
    attrs: Vec<(String, Data, usize, &'static str, bool)>,
    attributes: Value,
}

impl Deferred {
    fn add(
        &mut self,
        bin: &mut Bin,
        name: &str,
        data: Data,
        width: usize,
        ty: &'static str,
        min_max: bool,
    ) {
        if self.now {
            self.attributes[name] = json!(write_data(bin, &data, width, ty, min_max));
        } else {
            self.attrs
                .push((name.to_string(), data, width, ty, min_max));
        }
    }

    /// Writes the attributes of vertices `used` (file indices) and returns their names.
    fn write_subset(&self, bin: &mut Bin, used: &[u32]) -> Value {
        let mut out = json!({});
        for (name, data, width, ty, min_max) in &self.attrs {
            let w = *width;
            let sub = match data {
                Data::F(v) => Data::F(
                    used.iter()
                        .flat_map(|&i| v[i as usize * w..i as usize * w + w].iter().copied())
                        .collect(),
                ),
                Data::U16(v) => Data::U16(
                    used.iter()
                        .flat_map(|&i| v[i as usize * w..i as usize * w + w].iter().copied())
                        .collect(),
                ),
            };
            out[name.as_str()] = json!(write_data(bin, &sub, w, ty, *min_max));
        }
        out
    }
}

fn write_data(bin: &mut Bin, data: &Data, width: usize, ty: &str, min_max: bool) -> usize {
    match data {
        Data::F(v) => bin.floats(v, width, ty, Some(ARRAY_BUFFER), min_max),
        Data::U16(v) => bin.u16s(v, ty, v.len() / width, Some(ARRAY_BUFFER)),
    }
}

fn v3(out: &mut Vec<f32>, v: &Vec3) {
    out.extend_from_slice(&[v.x as f32, v.y as f32, v.z as f32]);
}

fn mat(out: &mut Vec<f32>, m: &Mat4) {
    // Column-major, as glTF stores matrices.
    for c in 0..4 {
        for r in 0..4 {
            out.push(m[(r, c)] as f32);
        }
    }
}

/// The GLB bytes of `model` with every image embedded: see [`to_bytes_with`].
///
/// # Errors
/// As [`to_bytes_with`].
pub fn to_bytes(model: &Model) -> Result<Vec<u8>> {
    to_bytes_with(model, ImagePolicy::Embed)
}

/// The GLB bytes of `model`: mesh, normals, skin, joints, inverse bind matrices, clips and
/// morph targets, and with a layout and a look, the file's split vertices, their UV sets and
/// colours, one primitive per material and the materials, textures and images (external ones
/// stored as `images` says). Vertex normals are recomputed from the welded positions, so the
/// copies of a vertex on both sides of a seam get the same normal.
///
/// # Errors
/// [`Error::Invalid`] when the model has more than 65,535 bones or vertices whose counts do
/// not match its skin, morph targets or layout.
pub fn to_bytes_with(model: &Model, images: ImagePolicy) -> Result<Vec<u8>> {
    write_glb(model, images, false)
}

/// The GLB bytes of a database's reference: every image embedded, an external one with its
/// URI in the image's `extras`, so a body made from the database can copy or reference it
/// as one made from the reference file would ([`crate::io::save_with`]).
///
/// # Errors
/// As [`to_bytes_with`].
pub(crate) fn to_bytes_remembering_images(model: &Model) -> Result<Vec<u8>> {
    write_glb(model, ImagePolicy::Embed, true)
}

fn write_glb(model: &Model, images: ImagePolicy, origin: bool) -> Result<Vec<u8>> {
    let mesh = &model.mesh;
    model.check_layout().map_err(|e| {
        Error::invalid(
            format!("model {:?}", model.name),
            e.to_string(),
            "load the model again",
        )
    })?;
    let layout = model.layout.as_ref();
    // Every per-vertex quantity is computed on the welded surface and written per file vertex.
    let expand = |v: Vec<Vec3>| match layout {
        Some(l) => l.expand(&v),
        None => v,
    };
    let nv_welded = mesh.vertex_count();
    let nv = model.file_vertex_count();
    let mut bin = Bin::default();
    let mut pos = Vec::with_capacity(nv * 3);
    expand(mesh.positions.clone())
        .iter()
        .for_each(|p| v3(&mut pos, p));
    let mut nrm = Vec::with_capacity(nv * 3);
    for n in expand(mesh.vertex_normals()) {
        // The validator requires unit normals; a vertex in no triangle gets +Y.
        v3(&mut nrm, &if n.norm() > 0.5 { n } else { Vec3::y() });
    }
    // One primitive per material. With one, it holds every file vertex (written here, in
    // the order populace always wrote them); with several, each holds the vertices its
    // triangles use, written with it (as Blender writes them: a reader that appends every
    // primitive's vertices then reads each file vertex once).
    let (file_triangles, parts) = match layout {
        Some(l) => (&l.triangles, l.parts_or_whole()),
        None => (
            &mesh.triangles,
            vec![crate::model::Part {
                first_triangle: 0,
                triangle_count: mesh.triangles.len(),
                material: None,
            }],
        ),
    };
    let parts: Vec<crate::model::Part> =
        parts.into_iter().filter(|p| p.triangle_count > 0).collect();
    let mut deferred = Deferred {
        now: parts.len() <= 1,
        attrs: Vec::new(),
        attributes: json!({}),
    };
    deferred.add(&mut bin, "POSITION", Data::F(pos), 3, "VEC3", true);
    deferred.add(&mut bin, "NORMAL", Data::F(nrm), 3, "VEC3", false);
    if let Some(l) = layout {
        for (k, set) in l.uvs.iter().enumerate() {
            let flat: Vec<f32> = set.iter().flatten().copied().collect();
            deferred.add(
                &mut bin,
                &format!("TEXCOORD_{k}"),
                Data::F(flat),
                2,
                "VEC2",
                false,
            );
        }
        if let Some(c) = &l.colors {
            let flat: Vec<f32> = c.iter().flatten().copied().collect();
            deferred.add(&mut bin, "COLOR_0", Data::F(flat), 4, "VEC4", false);
        }
    }

    let mut nodes: Vec<Value> = vec![json!({ "name": model.name, "mesh": 0 })];
    let mut scene_roots = vec![0usize];
    let mut skins = Vec::new();
    let mut animations = Vec::new();
    if let Some(rig) = &model.rig {
        let sk = &rig.skeleton;
        if sk.bone_count() > u16::MAX as usize {
            return Err(Error::invalid(
                format!("model {:?}", model.name),
                "more than 65,535 bones",
                "simplify the skeleton",
            ));
        }
        if rig.skin.vertex_count() != nv_welded {
            return Err(Error::invalid(
                format!("model {:?}", model.name),
                format!(
                    "skin has {} vertices, mesh {nv_welded}",
                    rig.skin.vertex_count()
                ),
                "re-bind the skin to this mesh",
            ));
        }
        let mut joints = Vec::with_capacity(nv * 4);
        let mut weights = Vec::with_capacity(nv * 4);
        for f in 0..nv {
            let v = layout.map_or(f, |l| l.welded[f] as usize);
            let (j, w) = rig.skin.top4(v);
            joints.extend_from_slice(&j);
            weights.extend_from_slice(&w);
        }
        deferred.add(&mut bin, "JOINTS_0", Data::U16(joints), 4, "VEC4", false);
        deferred.add(&mut bin, "WEIGHTS_0", Data::F(weights), 4, "VEC4", false);
        let first_joint = nodes.len() + usize::from(*sk.frame() != Mat4::identity());
        let frame_node = if *sk.frame() != Mat4::identity() {
            let mut m = Vec::new();
            mat(&mut m, sk.frame());
            nodes.push(json!({ "name": "Armature", "matrix": m, "children": [] }));
            scene_roots.push(nodes.len() - 1);
            Some(nodes.len() - 1)
        } else {
            None
        };
        for (b, bone) in sk.bones().iter().enumerate() {
            let mut n = json!({ "name": bone.name });
            let t = bone.rest.translation;
            if t != Vec3::zeros() {
                n["translation"] = json!([t.x as f32, t.y as f32, t.z as f32]);
            }
            let q = bone.rest.rotation.into_inner().coords; // (i, j, k, w)
            if bone.rest.rotation.angle() > 1e-9 {
                n["rotation"] = json!([q.x as f32, q.y as f32, q.z as f32, q.w as f32]);
            }
            let s = bone.rest.scale;
            if s != Vec3::repeat(1.0) {
                n["scale"] = json!([s.x as f32, s.y as f32, s.z as f32]);
            }
            let ch: Vec<usize> = sk.children(b).iter().map(|&c| first_joint + c).collect();
            if !ch.is_empty() {
                n["children"] = json!(ch);
            }
            nodes.push(n);
        }
        let roots: Vec<usize> = (0..sk.bone_count())
            .filter(|&b| sk.bones()[b].parent.is_none())
            .map(|b| first_joint + b)
            .collect();
        match frame_node {
            Some(f) => nodes[f]["children"] = json!(roots),
            None => scene_roots.extend(&roots),
        }
        let mut ibm = Vec::with_capacity(sk.bone_count() * 16);
        sk.inverse_bind().iter().for_each(|m| mat(&mut ibm, m));
        let a_ibm = bin.floats(&ibm, 16, "MAT4", None, false);
        let mut skin = json!({ "inverseBindMatrices": a_ibm, "joints": (0..sk.bone_count()).map(|b| first_joint + b).collect::<Vec<_>>() });
        if roots.len() == 1 {
            skin["skeleton"] = json!(roots[0]);
        }
        skins.push(skin);
        nodes[0]["skin"] = json!(0);

        for clip in &model.clips {
            let mut samplers = Vec::new();
            let mut channels = Vec::new();
            let mut inputs: Vec<(Vec<f32>, usize)> = Vec::new();
            for c in &clip.channels {
                let t: Vec<f32> = c.times.iter().map(|&t| t as f32).collect();
                let a_in = match inputs.iter().find(|(k, _)| *k == t) {
                    Some((_, a)) => *a,
                    None => {
                        let a = bin.floats(&t, 1, "SCALAR", None, true);
                        inputs.push((t, a));
                        a
                    }
                };
                let mut out = Vec::new();
                let ty = match &c.values {
                    ChannelValues::Translation(v) | ChannelValues::Scale(v) => {
                        v.iter().for_each(|x| v3(&mut out, x));
                        "VEC3"
                    }
                    ChannelValues::Rotation(q) => {
                        for r in q {
                            let c = r.into_inner().coords;
                            out.extend_from_slice(&[
                                c.x as f32, c.y as f32, c.z as f32, c.w as f32,
                            ]);
                        }
                        "VEC4"
                    }
                };
                let width = if ty == "VEC3" { 3 } else { 4 };
                let a_out = bin.floats(&out, width, ty, None, false);
                let interp = match c.interpolation {
                    Interpolation::Linear => "LINEAR",
                    Interpolation::Step => "STEP",
                    Interpolation::CubicSpline => "CUBICSPLINE",
                };
                samplers.push(json!({ "input": a_in, "output": a_out, "interpolation": interp }));
                channels.push(json!({ "sampler": samplers.len() - 1, "target": { "node": first_joint + c.bone, "path": c.values.path() } }));
            }
            if !channels.is_empty() {
                animations
                    .push(json!({ "name": clip.name, "samplers": samplers, "channels": channels }));
            }
        }
    }

    let mut gmesh = json!({ "name": model.name });
    let mut targets = Vec::new();
    let mut target_data = Vec::new();
    if !model.morphs.is_empty() {
        for m in &model.morphs {
            if m.deltas.len() != nv_welded {
                return Err(Error::invalid(
                    format!("morph target {:?}", m.name),
                    format!("{} deltas for {nv_welded} vertices", m.deltas.len()),
                    "give one delta per vertex",
                ));
            }
            let mut d = Vec::with_capacity(nv * 3);
            expand(m.deltas.clone()).iter().for_each(|x| v3(&mut d, x));
            if deferred.now {
                targets.push(
                    json!({ "POSITION": bin.floats(&d, 3, "VEC3", Some(ARRAY_BUFFER), true) }),
                );
            } else {
                target_data.push(d);
            }
        }
        gmesh["weights"] = json!(vec![0.0; model.morphs.len()]);
        gmesh["extras"] = json!({ "targetNames": model.morphs.iter().map(|m| m.name.as_str()).collect::<Vec<_>>() });
    }
    let mut prims = Vec::new();
    for part in &parts {
        let mut idx: Vec<u32> = file_triangles[part.first_triangle..][..part.triangle_count]
            .iter()
            .flatten()
            .copied()
            .collect();
        let (attributes, part_targets) = if deferred.now {
            (deferred.attributes.clone(), targets.clone())
        } else {
            // This part's vertices, in file order, renumbered from 0.
            let mut local = vec![u32::MAX; nv];
            let mut used: Vec<u32> = idx.clone();
            used.sort_unstable();
            used.dedup();
            for (k, &v) in used.iter().enumerate() {
                local[v as usize] = k as u32;
            }
            idx.iter_mut().for_each(|v| *v = local[*v as usize]);
            let attributes = deferred.write_subset(&mut bin, &used);
            let t: Vec<Value> = target_data
                .iter()
                .map(|d| {
                    let sub: Vec<f32> = used
                        .iter()
                        .flat_map(|&v| d[v as usize * 3..v as usize * 3 + 3].iter().copied())
                        .collect();
                    json!({ "POSITION": bin.floats(&sub, 3, "VEC3", Some(ARRAY_BUFFER), true) })
                })
                .collect();
            (attributes, t)
        };
        let a_idx = bin.u32s(&idx, Some(ELEMENT_ARRAY_BUFFER));
        let mut prim = json!({ "attributes": attributes, "indices": a_idx, "mode": 4 });
        if let Some(m) = part.material {
            prim["material"] = json!(m);
        }
        if !part_targets.is_empty() {
            prim["targets"] = json!(part_targets);
        }
        prims.push(prim);
    }
    gmesh["primitives"] = json!(prims);
    let look_lists = match &model.look {
        Some(lk) => {
            let mut embed = |bytes: &[u8]| bin.view(bytes, None);
            look::write(lk, images, origin, &mut embed)
        }
        None => Vec::new(),
    };
    while bin.data.len() % 4 != 0 {
        bin.data.push(0);
    }
    let mut root = json!({
        "asset": { "version": "2.0", "generator": concat!("populace ", env!("CARGO_PKG_VERSION")) },
        "scene": 0,
        "scenes": [{ "nodes": scene_roots }],
        "nodes": nodes,
        "meshes": [gmesh],
        "accessors": bin.accessors,
        "bufferViews": bin.views,
        "buffers": [{ "byteLength": bin.data.len() }],
    });
    if !skins.is_empty() {
        root["skins"] = json!(skins);
    }
    if !animations.is_empty() {
        root["animations"] = json!(animations);
    }
    for (key, list) in look_lists {
        root[key] = list;
    }
    if let Some(lk) = &model.look
        && !lk.extensions.is_empty()
    {
        root["extensionsUsed"] = json!(lk.extensions);
    }
    let mut js = serde_json::to_vec(&root)
        .map_err(|e| Error::invalid("GLB", e.to_string(), "report this as a bug"))?;
    while js.len() % 4 != 0 {
        js.push(b' ');
    }
    let total = 12 + 8 + js.len() + 8 + bin.data.len();
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(js.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&js);
    out.extend_from_slice(&(bin.data.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&bin.data);
    Ok(out)
}
