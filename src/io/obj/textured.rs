//! Writing a textured OBJ: `vt` per file vertex, faces `v/vt` (`v/vt/vn` with normals), one
//! `usemtl` run per material, and the `.mtl` naming each material's base colour texture.

use super::{line, to_string};
use crate::error::Result;
use crate::io::glb::look::file_name;
use crate::mesh::Normals;
use crate::model::{Layout, Look, Model};
use std::fmt::Write as _;
use std::path::Path;

/// The OBJ text of `model` to be written at `path`. With a layout holding UVs, also writes
/// `NAME.mtl` beside `path` when the model has a look (the textures it names are written by
/// the caller, under [`file_name`]).
///
/// # Errors
/// [`crate::Error::Io`] when the `.mtl` cannot be written.
pub(crate) fn write(model: &Model, path: &Path) -> Result<Vec<u8>> {
    let Some(layout) = model.layout.as_ref().filter(|l| !l.uvs.is_empty()) else {
        return Ok(to_string(&model.mesh, &model.name).into_bytes());
    };
    let stem = crate::io::model_name(path);
    let mtl = model
        .look
        .as_ref()
        .map(|look| (format!("{stem}.mtl"), look));
    if let Some((name, look)) = &mtl {
        crate::io::write_atomic(&path.with_file_name(name), mtl_text(look).as_bytes())?;
    }
    Ok(obj_text(model, layout, mtl.as_ref().map(|(n, l)| (n.as_str(), *l))).into_bytes())
}

fn material_name(look: &Look, m: usize) -> String {
    look.materials[m]
        .get("name")
        .and_then(|n| n.as_str())
        .filter(|n| !n.is_empty() && !n.contains(char::is_whitespace))
        .map_or_else(|| format!("material_{m}"), str::to_string)
}

/// The `.mtl` text: per material its diffuse colour, opacity and base colour texture.
fn mtl_text(look: &Look) -> String {
    let mut s = format!("# written by populace {}\n", env!("CARGO_PKG_VERSION"));
    for m in 0..look.materials.len() {
        let _ = writeln!(s, "\nnewmtl {}", material_name(look, m));
        let Some(b) = look.base_color(m) else {
            continue;
        };
        let [r, g, bl, a] = b.factor;
        let _ = writeln!(s, "Kd {r} {g} {bl}");
        if a < 1.0 {
            let _ = writeln!(s, "d {a}");
        }
        if let Some((img, _)) = b.texture {
            let i = look
                .images
                .iter()
                .position(|p| std::ptr::eq(p, img))
                .unwrap_or(0);
            let _ = writeln!(s, "map_Kd {}", file_name(img, i));
        }
    }
    s
}

fn obj_text(model: &Model, layout: &Layout, mtl: Option<(&str, &Look)>) -> String {
    let mesh = &model.mesh;
    let nf = layout.file_vertex_count();
    let mut s = String::with_capacity(mesh.vertex_count() * 40 + nf * 24 + mesh.face_count() * 32);
    let _ = writeln!(s, "# written by populace {}", env!("CARGO_PKG_VERSION"));
    let _ = writeln!(s, "# model {}", model.name);
    if let Some((name, _)) = mtl {
        let _ = writeln!(s, "mtllib {name}");
    }
    for p in &mesh.positions {
        line(&mut s, "v", &[p.x, p.y, p.z]);
    }
    // OBJ's v grows upwards from the image's bottom, glTF's downwards from its top.
    for uv in &layout.uvs[0] {
        line(&mut s, "vt", &[uv[0] as f64, 1.0 - uv[1] as f64]);
    }
    let per_vertex_normals = match &mesh.normals {
        Some(Normals::PerVertex(v)) if v.len() == mesh.vertex_count() => Some(v),
        _ => None,
    };
    if let Some(ns) = per_vertex_normals {
        for n in ns {
            line(&mut s, "vn", &[n.x, n.y, n.z]);
        }
    }
    // Faces over file vertices (kept polygons, or the triangles), with the triangle each
    // starts at (for the material runs).
    let faces: Vec<(usize, Vec<u32>)> = match (&mesh.polygons, &layout.corners) {
        (Some(p), Some(c)) => {
            let mut t = 0;
            p.offsets
                .windows(2)
                .map(|w| {
                    let f = c[w[0] as usize..w[1] as usize].to_vec();
                    let at = t;
                    t += f.len().saturating_sub(2);
                    (at, f)
                })
                .collect()
        }
        _ => layout
            .triangles
            .iter()
            .enumerate()
            .map(|(i, t)| (i, t.to_vec()))
            .collect(),
    };
    let mut group_at = std::collections::BTreeMap::new();
    for g in &mesh.groups {
        group_at.insert(g.first_face, g.name.as_str());
    }
    let parts = layout.parts_or_whole();
    let mut part = usize::MAX;
    for (fi, (tri, f)) in faces.iter().enumerate() {
        if let Some(g) = group_at.get(&fi) {
            let _ = writeln!(s, "g {g}");
        }
        if let Some((_, look)) = mtl {
            let p = parts
                .iter()
                .position(|p| {
                    *tri >= p.first_triangle && *tri < p.first_triangle + p.triangle_count
                })
                .unwrap_or(0);
            if p != part {
                part = p;
                if let Some(m) = parts[p].material.filter(|&m| m < look.materials.len()) {
                    let _ = writeln!(s, "usemtl {}", material_name(look, m));
                }
            }
        }
        s.push('f');
        for &v in f {
            let w = layout.welded[v as usize] + 1;
            match per_vertex_normals {
                Some(_) => {
                    let _ = write!(s, " {w}/{}/{w}", v + 1);
                }
                None => {
                    let _ = write!(s, " {w}/{}", v + 1);
                }
            }
        }
        s.push('\n');
    }
    s
}
