//! `populace inspect`.

use super::{Outcome, out};
use populace::io;
use populace::model::Model;
use serde_json::json;
use std::fmt::Write as _;
use std::path::Path;

mod database;

/// `populace inspect FILE [--json]`: a model, or a database (`.db`, `.safetensors`).
pub fn run(file: &Path, as_json: bool) -> Outcome {
    if database::is_database(file) {
        return database::run(file, as_json);
    }
    let model = io::load(file)?;
    if as_json {
        out(&(serde_json::to_string_pretty(&summary(&model))? + "\n"))
    } else {
        out(&text(&model, file))
    }
}

fn summary(m: &Model) -> serde_json::Value {
    let b = m.mesh.bounds();
    let topo = m.mesh.edge_topology();
    let (_, components) = m.mesh.connected_components();
    let mut v = json!({
        "name": m.name,
        "vertices": m.mesh.vertex_count(),
        "triangles": m.mesh.triangle_count(),
        "faces": m.mesh.face_count(),
        "bounds": { "min": [b.min.x, b.min.y, b.min.z], "max": [b.max.x, b.max.y, b.max.z] },
        "validation": m.mesh.validate(),
        "closed": topo.is_closed(),
        "boundary_edges": topo.boundary_edges(),
        "components": components,
        "groups": m.mesh.groups.iter().map(|g| json!({"name": g.name, "faces": g.face_count})).collect::<Vec<_>>(),
        "morph_targets": m.morphs.iter().map(|t| t.name.as_str()).collect::<Vec<_>>(),
        "notes": m.notes,
    });
    if let Some(l) = &m.layout {
        let (split, extra) = l.seams(m.mesh.vertex_count());
        v["layout"] = json!({
            "file_vertices": l.file_vertex_count(),
            "seam_vertices": split,
            "extra_copies": extra,
            "uv_sets": l.uvs.len(),
            "colors": l.colors.is_some(),
            "parts": l.parts.len().max(1),
        });
    }
    if let Some(k) = &m.look {
        v["look"] = json!({
            "materials": k.materials.iter().map(|x| x.get("name").cloned().unwrap_or_default()).collect::<Vec<_>>(),
            "textures": k.textures.len(),
            "images": k.images.iter().map(|p| json!({
                "name": p.name, "mime": p.mime, "bytes": p.bytes.len(),
                "embedded": matches!(p.source, populace::model::ImageSource::Embedded),
            })).collect::<Vec<_>>(),
        });
    }
    if let Some(rig) = &m.rig {
        let sk = &rig.skeleton;
        let heads = sk.rest_heads();
        v["skeleton"] = json!(
            sk.order()
                .iter()
                .map(|&b| json!({
                    "name": sk.bones()[b].name,
                    "parent": sk.bones()[b].parent.map(|p| sk.bones()[p].name.clone()),
                    "head": [heads[b].x, heads[b].y, heads[b].z],
                }))
                .collect::<Vec<_>>()
        );
        v["clips"] = json!(m.clips.iter().map(|c| json!({
            "name": c.name, "duration_s": c.duration(), "channels": c.channels.len(), "keys": c.key_count(),
        })).collect::<Vec<_>>());
    }
    if let Some(lm) = &m.landmarks {
        v["landmarks"] = json!({
            "landmarks": lm.landmarks.keys().collect::<Vec<_>>(),
            "contours": lm.contours.iter().map(|(n, c)| (n.clone(), c.len())).collect::<std::collections::BTreeMap<_, _>>(),
            "annotations": lm.annotations,
            "missing": lm.missing_standard(),
        });
    }
    v
}

fn text(m: &Model, file: &Path) -> String {
    let mut s = String::new();
    let b = m.mesh.bounds();
    let e = b.extent();
    let topo = m.mesh.edge_topology();
    let (_, components) = m.mesh.connected_components();
    let _ = writeln!(s, "{}", file.display());
    let _ = writeln!(
        s,
        "  mesh        {} vertices, {} triangles, {} faces{}",
        m.mesh.vertex_count(),
        m.mesh.triangle_count(),
        m.mesh.face_count(),
        if m.mesh.polygons.is_some() {
            " (polygons kept)"
        } else {
            ""
        }
    );
    let _ = writeln!(
        s,
        "  bounds      x {:.3}..{:.3}  y {:.3}..{:.3}  z {:.3}..{:.3}  (size {:.3} x {:.3} x {:.3} m)",
        b.min.x, b.max.x, b.min.y, b.max.y, b.min.z, b.max.z, e.x, e.y, e.z
    );
    let _ = writeln!(s, "  validation  {}", m.mesh.validate());
    let _ = writeln!(
        s,
        "  surface     {}, {} boundary edges, {} non-manifold edges, {} component(s)",
        if topo.is_closed() { "closed" } else { "open" },
        topo.boundary_edges(),
        topo.non_manifold_edges(),
        components
    );
    if let Some(l) = &m.layout {
        let _ = writeln!(s, "  layout      {}", layout_line(m, l));
    }
    if let Some(k) = &m.look {
        let _ = writeln!(s, "  look        {}", look_line(k));
    }
    if !m.mesh.groups.is_empty() {
        let g: Vec<String> = m
            .mesh
            .groups
            .iter()
            .map(|g| format!("{} ({})", g.name, g.face_count))
            .collect();
        let _ = writeln!(s, "  groups      {}", g.join(", "));
    }
    if !m.morphs.is_empty() {
        let g: Vec<&str> = m.morphs.iter().map(|t| t.name.as_str()).collect();
        let _ = writeln!(s, "  morphs      {}", g.join(", "));
    }
    if let Some(rig) = &m.rig {
        let _ = writeln!(s, "  skeleton    {} bones", rig.skeleton.bone_count());
        for line in rig.skeleton.tree().lines() {
            let _ = writeln!(s, "    {line}");
        }
        for c in &m.clips {
            let _ = writeln!(
                s,
                "  clip        {} ({:.3} s, {} channels, {} keys)",
                c.name,
                c.duration(),
                c.channels.len(),
                c.key_count()
            );
        }
    } else {
        let _ = writeln!(s, "  skeleton    none");
    }
    match &m.landmarks {
        Some(lm) => {
            let _ = writeln!(
                s,
                "  landmarks   {} landmarks, {} contours, annotations: {}",
                lm.landmarks.len(),
                lm.contours.len(),
                if lm.annotations.is_empty() {
                    "none".to_string()
                } else {
                    lm.annotations
                        .iter()
                        .map(|(k, v)| format!("{k}={v:.3}"))
                        .collect::<Vec<_>>()
                        .join(" ")
                }
            );
            let missing = lm.missing_standard();
            if !missing.is_empty() {
                let _ = writeln!(s, "  missing     {}", missing.join(", "));
            }
        }
        None => {
            let _ = writeln!(
                s,
                "  landmarks   none (no {} beside it)",
                io::sidecar_path(file).display()
            );
        }
    }
    for n in &m.notes {
        let _ = writeln!(s, "  note        {n}");
    }
    s
}

/// The file's own vertices against the welded surface shown above.
fn layout_line(m: &Model, l: &populace::model::Layout) -> String {
    let (split, extra) = l.seams(m.mesh.vertex_count());
    let mut attrs: Vec<String> = (0..l.uvs.len()).map(|k| format!("TEXCOORD_{k}")).collect();
    if l.colors.is_some() {
        attrs.push("COLOR_0".into());
    }
    let attrs = if attrs.is_empty() {
        String::new()
    } else {
        format!("; {}", attrs.join(", "))
    };
    format!(
        "{} file vertices: the surface above welded by position, {split} vertices split at seams ({extra} extra copies){attrs}",
        l.file_vertex_count()
    )
}

fn look_line(k: &populace::model::Look) -> String {
    let names: Vec<String> = k
        .materials
        .iter()
        .enumerate()
        .map(|(i, x)| {
            x.get("name")
                .and_then(|n| n.as_str())
                .map_or_else(|| format!("material {i}"), str::to_string)
        })
        .collect();
    let images: Vec<String> = k
        .images
        .iter()
        .map(|p| {
            let how = match &p.source {
                populace::model::ImageSource::Embedded => "embedded".to_string(),
                populace::model::ImageSource::External { uri, .. } => format!("file {uri}"),
            };
            format!(
                "{} ({}, {} bytes, {how})",
                p.name.as_deref().unwrap_or("unnamed"),
                p.mime,
                p.bytes.len()
            )
        })
        .collect();
    format!(
        "{} material(s) [{}], {} texture(s), image(s): {}",
        names.len(),
        names.join(", "),
        k.textures.len(),
        if images.is_empty() {
            "none".into()
        } else {
            images.join("; ")
        }
    )
}
