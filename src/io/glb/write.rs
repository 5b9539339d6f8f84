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
    let a_pos = bin.floats(&pos, 3, "VEC3", Some(ARRAY_BUFFER), true);
    let a_nrm = bin.floats(&nrm, 3, "VEC3", Some(ARRAY_BUFFER), false);
    let mut attributes = json!({ "POSITION": a_pos, "NORMAL": a_nrm });
    if let Some(l) = layout {
        for (k, set) in l.uvs.iter().enumerate() {
            let flat: Vec<f32> = set.iter().flatten().copied().collect();
            attributes[format!("TEXCOORD_{k}")] =
                json!(bin.floats(&flat, 2, "VEC2", Some(ARRAY_BUFFER), false));
        }
        if let Some(c) = &l.colors {
            let flat: Vec<f32> = c.iter().flatten().copied().collect();
            attributes["COLOR_0"] = json!(bin.floats(&flat, 4, "VEC4", Some(ARRAY_BUFFER), false));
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
        attributes["JOINTS_0"] = json!(bin.u16s(&joints, "VEC4", nv, Some(ARRAY_BUFFER)));
        attributes["WEIGHTS_0"] = json!(bin.floats(&weights, 4, "VEC4", Some(ARRAY_BUFFER), false));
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
            targets
                .push(json!({ "POSITION": bin.floats(&d, 3, "VEC3", Some(ARRAY_BUFFER), true) }));
        }
        gmesh["weights"] = json!(vec![0.0; model.morphs.len()]);
        gmesh["extras"] = json!({ "targetNames": model.morphs.iter().map(|m| m.name.as_str()).collect::<Vec<_>>() });
    }
    // One primitive per material, all sharing the vertex attributes.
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
    let mut prims = Vec::new();
    for part in parts.iter().filter(|p| p.triangle_count > 0) {
        let idx: Vec<u32> = file_triangles[part.first_triangle..][..part.triangle_count]
            .iter()
            .flatten()
            .copied()
            .collect();
        let a_idx = bin.u32s(&idx, Some(ELEMENT_ARRAY_BUFFER));
        let mut prim = json!({ "attributes": attributes, "indices": a_idx, "mode": 4 });
        if let Some(m) = part.material {
            prim["material"] = json!(m);
        }
        if !targets.is_empty() {
            prim["targets"] = json!(targets);
        }
        prims.push(prim);
    }
    gmesh["primitives"] = json!(prims);
    let look_lists = match &model.look {
        Some(lk) => {
            let mut embed = |bytes: &[u8]| bin.view(bytes, None);
            look::write(lk, images, &mut embed)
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
