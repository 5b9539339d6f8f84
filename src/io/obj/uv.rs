//! An OBJ's texturing as a layout and a look: each distinct (`v`, `vt`) pair of the faces is
//! a file vertex (the first pair seen for a `v` is that `v` itself, so file vertex `i` is `v`
//! `i` and a sidecar's indices need no mapping), the `usemtl` runs are parts, and the `.mtl`
//! files' `Kd`, `d` and `map_Kd` make glTF materials with their base colour textures.

use super::read::Texturing;
use crate::error::Result;
use crate::io::Confine;
use crate::io::glb::look::MAX_IMAGE_BYTES;
use crate::mesh::Mesh;
use crate::model::{ImageSource, Layout, Look, Part, Picture};
use serde_json::json;
use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

/// The layout of `mesh` (as read) from its texturing.
pub(super) fn layout(mesh: &Mesh, tex: &Texturing) -> Layout {
    let nv = mesh.vertex_count();
    let faces = mesh.export_faces();
    let mut welded: Vec<u32> = (0..nv as u32).collect();
    let mut uv = vec![[0.0f32; 2]; nv];
    let mut first_vt = vec![u32::MAX; nv];
    let mut copies: HashMap<(u32, u32), u32> = HashMap::new();
    let mut corners = Vec::with_capacity(faces.indices.len());
    for (&v, &t) in faces.indices.iter().zip(&tex.corners) {
        let vi = v as usize;
        let f = if first_vt[vi] == u32::MAX || first_vt[vi] == t {
            if first_vt[vi] == u32::MAX {
                first_vt[vi] = t;
                uv[vi] = tex.uvs.get(t as usize).copied().unwrap_or([0.0; 2]);
            }
            v
        } else {
            *copies.entry((v, t)).or_insert_with(|| {
                welded.push(v);
                uv.push(tex.uvs.get(t as usize).copied().unwrap_or([0.0; 2]));
                (welded.len() - 1) as u32
            })
        };
        corners.push(f);
    }
    // The fan triangulation of the corners, as the mesh's triangles are of its polygons.
    let mut triangles = Vec::with_capacity(mesh.triangle_count());
    for w in faces.offsets.windows(2) {
        let f = &corners[w[0] as usize..w[1] as usize];
        for k in 1..f.len().saturating_sub(1) {
            triangles.push([f[0], f[k], f[k + 1]]);
        }
    }
    let mut parts = Vec::new();
    let tris_before: Vec<usize> = faces
        .offsets
        .windows(2)
        .scan(0usize, |acc, w| {
            let at = *acc;
            *acc += ((w[1] - w[0]) as usize).saturating_sub(2);
            Some(at)
        })
        .collect();
    let mut names: Vec<&str> = Vec::new();
    for (k, (first_face, name)) in tex.materials.iter().enumerate() {
        let end_face = tex
            .materials
            .get(k + 1)
            .map_or(faces.face_count(), |(f, _)| *f);
        let start = tris_before
            .get(*first_face)
            .copied()
            .unwrap_or(triangles.len());
        let end = tris_before
            .get(end_face)
            .copied()
            .unwrap_or(triangles.len());
        let m = match names.iter().position(|n| n == name) {
            Some(i) => i,
            None => {
                names.push(name);
                names.len() - 1
            }
        };
        if end > start {
            parts.push((start, end, m));
        }
    }
    let mut out_parts = Vec::new();
    let mut next = 0;
    for (start, end, m) in parts {
        if start > next {
            out_parts.push(Part {
                first_triangle: next,
                triangle_count: start - next,
                material: None,
            });
        }
        out_parts.push(Part {
            first_triangle: start,
            triangle_count: end - start,
            material: Some(m),
        });
        next = end;
    }
    if !out_parts.is_empty() && next < triangles.len() {
        out_parts.push(Part {
            first_triangle: next,
            triangle_count: triangles.len() - next,
            material: None,
        });
    }
    Layout {
        welded,
        triangles,
        corners: mesh.polygons.as_ref().map(|_| corners),
        uvs: vec![uv],
        colors: None,
        parts: out_parts,
    }
}

/// The materials the `usemtl` runs name (in order of first use), from the `.mtl` files
/// beside `path`; a missing library or texture is a note, not an error (OBJs often name
/// files that were not shipped with them).
///
/// # Errors
/// `confine`'s refusal of a library or texture.
pub(super) fn look(
    tex: &Texturing,
    path: &Path,
    confine: Confine,
    notes: &mut Vec<String>,
) -> Result<Option<Look>> {
    let mut names: Vec<&str> = Vec::new();
    for (_, n) in &tex.materials {
        if !names.contains(&n.as_str()) {
            names.push(n);
        }
    }
    if names.is_empty() {
        return Ok(None);
    }
    let dir = path.parent().unwrap_or(Path::new(""));
    // name -> (Kd, d, map_Kd)
    let mut defs: HashMap<String, ([f32; 3], f32, Option<String>)> = HashMap::new();
    for lib in &tex.libraries {
        let file = confine(&dir.join(lib))?;
        let Ok(text) = crate::io::read_bounded(&file, 16 << 20) else {
            notes.push(format!(
                "material library {lib:?} not found or unreadable: UVs kept, materials left out"
            ));
            continue;
        };
        let text = String::from_utf8_lossy(&text);
        let mut cur: Option<String> = None;
        for line in text.lines() {
            let line = line.trim();
            let (tag, rest) = line.split_once(char::is_whitespace).unwrap_or((line, ""));
            let rest = rest.trim();
            if tag == "newmtl" {
                cur = Some(rest.to_string());
                defs.entry(rest.to_string())
                    .or_insert(([1.0; 3], 1.0, None));
                continue;
            }
            let Some(d) = cur.as_ref().and_then(|c| defs.get_mut(c)) else {
                continue;
            };
            let nums: Vec<f32> = rest
                .split_ascii_whitespace()
                .filter_map(|x| x.parse().ok())
                .collect();
            match tag {
                "Kd" if nums.len() >= 3 => d.0 = [nums[0], nums[1], nums[2]],
                "d" if !nums.is_empty() => d.1 = nums[0],
                // The file name is the last word (options such as `-bm 1` come first).
                "map_Kd" => d.2 = rest.split_ascii_whitespace().last().map(str::to_string),
                _ => {}
            }
        }
    }
    let mut look = Look::default();
    let mut image_of: HashMap<String, usize> = HashMap::new();
    for name in names {
        let (kd, d, map) = defs.get(name).cloned().unwrap_or(([1.0; 3], 1.0, None));
        let mut pbr = json!({
            "baseColorFactor": [kd[0], kd[1], kd[2], d],
            "metallicFactor": 0.0,
            "roughnessFactor": 1.0,
        });
        if let Some(map) = map {
            let idx = match image_of.get(&map) {
                Some(&i) => Some(i),
                None => {
                    let file = confine(&dir.join(&map))?;
                    match crate::io::read_bounded(&file, MAX_IMAGE_BYTES) {
                        Ok(bytes) => {
                            let lower = map.to_ascii_lowercase();
                            let mime = if lower.ends_with(".jpg") || lower.ends_with(".jpeg") {
                                "image/jpeg"
                            } else {
                                "image/png"
                            };
                            look.images.push(Picture {
                                name: None,
                                mime: mime.into(),
                                bytes: Arc::new(bytes),
                                source: ImageSource::External {
                                    uri: map.clone(),
                                    path: file,
                                },
                            });
                            look.textures
                                .push(json!({ "source": look.images.len() - 1 }));
                            image_of.insert(map.clone(), look.textures.len() - 1);
                            Some(look.textures.len() - 1)
                        }
                        Err(_) => {
                            notes.push(format!(
                                "texture {map:?} of material {name:?} not found or unreadable: left out"
                            ));
                            None
                        }
                    }
                }
            };
            if let Some(i) = idx {
                pbr["baseColorTexture"] = json!({ "index": i });
            }
        }
        let mut m = json!({ "name": name, "pbrMetallicRoughness": pbr });
        if d < 1.0 {
            m["alphaMode"] = json!("BLEND");
        }
        look.materials.push(m);
    }
    Ok(Some(look))
}
