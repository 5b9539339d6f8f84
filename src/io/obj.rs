//! Wavefront OBJ in and out.
//!
//! Read by hand rather than with tobj: tobj renumbers vertices in order of first use and drops
//! unreferenced ones, which breaks the vertex-index correspondence that landmark sidecars,
//! truth files and normalized models rely on, and its errors carry no line numbers. This reader
//! keeps the file's vertex order exactly, keeps polygons, groups and corner normals, and names
//! the line of every problem.

use super::{MAX_FACES, MAX_MODEL_BYTES, MAX_VERTICES, model_name, read_bounded};
use crate::error::{Error, Location, Result};
use crate::geom::Vec3;
use crate::mesh::{Group, Mesh, Normals, Polygons};
use crate::model::Model;
use std::fmt::Write as _;
use std::path::Path;

/// Reads an OBJ file into a model named after the file.
///
/// # Errors
/// [`Error::Io`], or [`Error::Format`] with the 1-based line for a malformed number, a
/// non-finite coordinate, a face with fewer than 3 vertices or an index out of range.
pub fn read(path: &Path) -> Result<Model> {
    let bytes = read_bounded(path, MAX_MODEL_BYTES)?;
    let mesh = parse(&bytes, path)?;
    Ok(Model::new(model_name(path), mesh))
}

/// Parses OBJ text; `path` only labels errors.
///
/// # Errors
/// As [`read`].
pub fn parse(bytes: &[u8], path: &Path) -> Result<Mesh> {
    let err =
        |line: usize, msg: String, hint: &str| Error::format(path, Location::Line(line), msg, hint);
    let mut positions: Vec<Vec3> = Vec::new();
    let mut normals: Vec<Vec3> = Vec::new();
    let mut polys = Polygons::new();
    let mut corner_normals: Vec<u32> = Vec::new();
    let mut all_corners_have_normals = true;
    let mut face_lines: Vec<u32> = Vec::new();
    let mut groups: Vec<Group> = Vec::new();
    let mut texcoords = 0usize;
    let mut face = Vec::with_capacity(8);
    let mut face_n = Vec::with_capacity(8);

    for (ln0, raw) in bytes.split(|&b| b == b'\n').enumerate() {
        let line_no = ln0 + 1;
        let line = std::str::from_utf8(raw).map_err(|_| {
            err(
                line_no,
                "the line is not valid UTF-8 text".into(),
                "is this really an OBJ file?",
            )
        })?;
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let mut it = line.split_ascii_whitespace();
        let tag = it.next().unwrap_or("");
        match tag {
            "v" | "vn" => {
                let mut xyz = [0.0f64; 3];
                for (k, c) in xyz.iter_mut().enumerate() {
                    let tok = it.next().ok_or_else(|| {
                        err(
                            line_no,
                            format!("`{tag}` needs 3 coordinates, found {k}"),
                            "write `v x y z`",
                        )
                    })?;
                    *c = tok.parse::<f64>().map_err(|_| {
                        err(
                            line_no,
                            format!("coordinate {tok:?} is not a number"),
                            "fix or re-export the model",
                        )
                    })?;
                    if !c.is_finite() {
                        return Err(err(
                            line_no,
                            format!("coordinate {tok:?} is not finite"),
                            "the exporter wrote NaN or infinity; fix the model's geometry",
                        ));
                    }
                }
                let v = Vec3::new(xyz[0], xyz[1], xyz[2]);
                if tag == "v" {
                    positions.push(v);
                    if positions.len() > MAX_VERTICES {
                        return Err(Error::limit(
                            path.display().to_string(),
                            "too many vertices",
                            MAX_VERTICES,
                            "decimate the model; game characters need far fewer",
                        ));
                    }
                } else {
                    normals.push(v);
                }
            }
            "vt" => texcoords += 1,
            "f" => {
                face.clear();
                face_n.clear();
                for tok in it {
                    let mut parts = tok.split('/');
                    let vi = parse_index(parts.next().unwrap_or(""), positions.len()).ok_or_else(
                        || {
                            err(
                                line_no,
                                format!("face corner {tok:?} is not a valid index"),
                                "use `f a b c` with 1-based or negative indices",
                            )
                        },
                    )?;
                    let _vt = parts.next();
                    let ni = match parts.next() {
                        Some(s) if !s.is_empty() => {
                            Some(parse_index(s, normals.len()).ok_or_else(|| {
                                err(
                                    line_no,
                                    format!("normal index in {tok:?} is not valid"),
                                    "fix the face's normal indices",
                                )
                            })?)
                        }
                        _ => None,
                    };
                    face.push(vi);
                    match ni {
                        Some(n) => face_n.push(n),
                        None => all_corners_have_normals = false,
                    }
                }
                if face.len() < 3 {
                    return Err(err(
                        line_no,
                        format!("face has {} vertices; faces need at least 3", face.len()),
                        "remove the face or fix its indices",
                    ));
                }
                for (k, &i) in face.iter().enumerate() {
                    if i < 0 {
                        return Err(err(
                            line_no,
                            format!(
                                "face index {} points before the first vertex",
                                face_token(line, k)
                            ),
                            "fix the relative (negative) index",
                        ));
                    }
                }
                let idx: Vec<u32> = face.iter().map(|&i| i as u32).collect();
                polys.push(&idx);
                face_lines.push(line_no as u32);
                if face_n.len() == face.len() {
                    corner_normals.extend(face_n.iter().map(|&n| n.max(0) as u32));
                }
                if polys.face_count() > MAX_FACES {
                    return Err(Error::limit(
                        path.display().to_string(),
                        "too many faces",
                        MAX_FACES,
                        "decimate the model; game characters need far fewer",
                    ));
                }
            }
            "g" | "o" => {
                let name = line[tag.len()..].trim().to_string();
                let first = polys.face_count();
                if let Some(last) = groups.last_mut()
                    && last.face_count == 0
                    && last.first_face == first
                {
                    groups.pop();
                }
                if let Some(last) = groups.last_mut() {
                    last.face_count = first - last.first_face;
                }
                groups.push(Group {
                    name,
                    first_face: first,
                    face_count: 0,
                });
            }
            // Materials, smoothing groups, lines and points carry nothing populace uses.
            _ => {}
        }
    }
    let _ = texcoords;
    if let Some(last) = groups.last_mut() {
        last.face_count = polys.face_count() - last.first_face;
        if last.face_count == 0 {
            groups.pop();
        }
    }
    if positions.is_empty() {
        return Err(Error::format(
            path,
            Location::File,
            "no vertices (`v` lines) found",
            "is this an OBJ file? export the model again",
        ));
    }
    if polys.face_count() == 0 {
        return Err(Error::format(
            path,
            Location::File,
            "no faces (`f` lines) found",
            "populace needs a surface, not a point cloud; export faces too",
        ));
    }
    // Positive indices may refer to vertices defined later in the file, so range is checked
    // once everything is read.
    let n = positions.len() as u32;
    for (f, &line) in polys.iter().zip(&face_lines) {
        if let Some(&bad) = f.iter().find(|&&i| i >= n) {
            return Err(err(
                line as usize,
                format!(
                    "face index {} is out of range: the file has {n} vertices",
                    bad + 1
                ),
                "the face refers to a vertex that does not exist; re-export the model",
            ));
        }
    }
    let nn = normals.len() as u32;
    let normals = if all_corners_have_normals
        && corner_normals.len() == polys.indices.len()
        && corner_normals.iter().all(|&c| c < nn)
    {
        Some(Normals::PerCorner {
            values: normals,
            corners: corner_normals,
        })
    } else {
        None
    };
    let all_tris = polys.iter().all(|f| f.len() == 3);
    let mut mesh = Mesh::from_polygons(positions, polys);
    if all_tris {
        mesh.polygons = None;
    }
    mesh.normals = normals;
    mesh.groups = groups;
    Ok(mesh)
}

fn face_token(line: &str, k: usize) -> String {
    line.split_ascii_whitespace()
        .nth(k + 1)
        .unwrap_or("?")
        .to_string()
}

/// Parses a 1-based (or negative, relative) OBJ index into a 0-based one; `count` is the
/// number of elements defined so far. Negative results mean "before the first element".
fn parse_index(s: &str, count: usize) -> Option<i64> {
    let i: i64 = s.parse().ok()?;
    match i {
        0 => None,
        i if i > 0 => Some(i - 1),
        i => Some(count as i64 + i),
    }
}

/// Writes a number with up to 8 decimals, trailing zeros trimmed (10 nm resolution).
fn num(out: &mut String, x: f64) {
    let start = out.len();
    let _ = write!(out, "{x:.8}");
    let s = &out[start..];
    if s.contains('.') {
        let trimmed = s.trim_end_matches('0').trim_end_matches('.').len();
        out.truncate(start + trimmed);
    }
    if &out[start..] == "-0" {
        out.truncate(start);
        out.push('0');
    }
}

/// The OBJ text of `mesh`: its polygons (or triangles), groups and loaded normals.
pub fn to_string(mesh: &Mesh, name: &str) -> String {
    let mut s = String::with_capacity(mesh.vertex_count() * 40 + mesh.face_count() * 24);
    let _ = writeln!(s, "# written by populace {}", env!("CARGO_PKG_VERSION"));
    let _ = writeln!(s, "# model {name}");
    for p in &mesh.positions {
        s.push_str("v ");
        num(&mut s, p.x);
        s.push(' ');
        num(&mut s, p.y);
        s.push(' ');
        num(&mut s, p.z);
        s.push('\n');
    }
    let faces = mesh.export_faces();
    let corner_normals = match &mesh.normals {
        Some(Normals::PerCorner { values, corners }) if corners.len() == faces.indices.len() => {
            Some((values.clone(), corners.clone()))
        }
        Some(Normals::PerVertex(v)) if v.len() == mesh.vertex_count() => {
            Some((v.clone(), faces.indices.clone()))
        }
        _ => None,
    };
    if let Some((values, _)) = &corner_normals {
        for n in values {
            s.push_str("vn ");
            num(&mut s, n.x);
            s.push(' ');
            num(&mut s, n.y);
            s.push(' ');
            num(&mut s, n.z);
            s.push('\n');
        }
    }
    let mut group_at = std::collections::BTreeMap::new();
    for g in &mesh.groups {
        group_at.insert(g.first_face, g.name.as_str());
    }
    for (fi, f) in faces.iter().enumerate() {
        if let Some(g) = group_at.get(&fi) {
            let _ = writeln!(s, "g {g}");
        }
        s.push('f');
        let base = faces.offsets[fi] as usize;
        for (k, &v) in f.iter().enumerate() {
            match &corner_normals {
                Some((_, c)) => {
                    let _ = write!(s, " {}//{}", v + 1, c[base + k] + 1);
                }
                None => {
                    let _ = write!(s, " {}", v + 1);
                }
            }
        }
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::fixtures::cube;

    fn p(text: &str) -> Result<Mesh> {
        parse(text.as_bytes(), Path::new("t.obj"))
    }

    #[test]
    fn round_trip_keeps_quads_groups_normals_and_order() {
        let text = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 5 5 5\nvn 0 0 1\ng front\nf 1//1 2//1 3//1 4//1\ng tri\nf -5//1 -4//1 -3//1\n";
        let m = p(text).unwrap();
        assert_eq!(m.vertex_count(), 5); // the unreferenced vertex is kept, in place
        assert_eq!(m.face_count(), 2);
        assert_eq!(m.triangle_count(), 3);
        assert_eq!(m.groups.len(), 2);
        assert_eq!(m.groups[1].name, "tri");
        assert!(matches!(m.normals, Some(Normals::PerCorner { .. })));
        let back = p(&to_string(&m, "t")).unwrap();
        assert_eq!(back, m);
    }

    #[test]
    fn cube_round_trip_exact() {
        let c = cube();
        assert_eq!(p(&to_string(&c, "cube")).unwrap(), c);
    }

    #[test]
    fn errors_name_the_line() {
        let e = p("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("t.obj:4: face index 9 is out of range"),
            "{e}"
        );
        let e = p("v 0 0 0\nv 1 nan 0\n").unwrap_err().to_string();
        assert!(
            e.starts_with("t.obj:2: coordinate \"nan\" is not finite"),
            "{e}"
        );
        let e = p("v 0 0 0\nv 1 x 0\n").unwrap_err().to_string();
        assert!(
            e.starts_with("t.obj:2: coordinate \"x\" is not a number"),
            "{e}"
        );
        let e = p("v 0 0 0\nv 1 0 0\nf 1 2\n").unwrap_err().to_string();
        assert!(e.contains(":3: face has 2 vertices"), "{e}");
        assert!(
            p("# nothing\n")
                .unwrap_err()
                .to_string()
                .contains("no vertices")
        );
        assert!(p("v 0 0 0\n").unwrap_err().to_string().contains("no faces"));
    }

    #[test]
    fn numbers_are_compact() {
        let mut s = String::new();
        num(&mut s, 1.5);
        s.push(' ');
        num(&mut s, -0.0000000001);
        s.push(' ');
        num(&mut s, 0.123456789);
        assert_eq!(s, "1.5 0 0.12345679");
    }
}
