//! Wavefront OBJ in and out.
//!
//! Read by hand rather than with tobj: tobj renumbers vertices in order of first use and drops
//! unreferenced ones, which breaks the vertex-index correspondence that landmark sidecars,
//! truth files and normalized models rely on, and its errors carry no line numbers. This reader
//! keeps the file's vertex order exactly, keeps polygons, groups and corner normals, and names
//! the line of every problem.

mod read;
mod textured;
mod uv;

use super::{Confine, MAX_MODEL_BYTES, model_name, open_bounded};
use crate::error::Result;
use crate::mesh::{Mesh, Normals};
use crate::model::Model;
use std::fmt::Write as _;
use std::path::Path;

/// Reads an OBJ file into a model named after the file, streaming it: a regular file over
/// [`MAX_MODEL_BYTES`] is refused before reading, and a pipe or device is read only until a
/// limit is hit, so neither is ever held in memory whole.
///
/// # Errors
/// [`crate::Error::Io`]; [`crate::Error::Limit`] past [`MAX_MODEL_BYTES`], [`super::MAX_VERTICES`] or
/// [`super::MAX_FACES`]; [`crate::Error::Format`] with the 1-based line for a malformed number, a
/// non-finite coordinate, a face with fewer than 3 vertices or an index out of range.
///
/// # Performance
/// One pass; memory is the mesh being built plus one line.
pub fn read(path: &Path) -> Result<Model> {
    read_confined(path, &|p| Ok(p.to_path_buf()))
}

/// [`read`], with the texturing: `vt` corners become the model's layout (a vertex with
/// several `vt` is split, the mesh keeps one vertex per `v`), `usemtl` runs its parts, and the
/// `mtllib` files beside it (opened only as `confine` allows) its look, with the `map_Kd`
/// textures read.
///
/// # Errors
/// As [`read`], and `confine`'s refusal of a material library or texture.
pub fn read_confined(path: &Path, confine: Confine) -> Result<Model> {
    let file = open_bounded(path, MAX_MODEL_BYTES)?;
    let mut r = std::io::BufReader::with_capacity(1 << 16, file);
    let (mesh, tex) = read::parse_textured(&mut r, path, MAX_MODEL_BYTES)?;
    let mut model = Model::new(model_name(path), mesh);
    if let Some(tex) = tex {
        let mut layout = uv::layout(&model.mesh, &tex);
        let look = uv::look(&tex, path, confine, &mut model.notes)?;
        if look.is_none() {
            layout.parts.clear();
        }
        model.layout = Some(layout);
        model.look = look;
    }
    Ok(model)
}

/// The OBJ text of `model` to be written at `path`: with UVs, `vt` and faces `v/vt`, and
/// with a look, `NAME.mtl` beside `path` naming each material's base colour texture (the
/// caller writes the textures: [`crate::io::save`] does); without, [`to_string`].
///
/// # Errors
/// [`crate::Error::Io`] when the `.mtl` cannot be written.
pub fn write_textured(model: &Model, path: &Path) -> Result<Vec<u8>> {
    textured::write(model, path)
}

/// Parses OBJ text; `path` only labels errors.
///
/// # Errors
/// As [`read`].
pub fn parse(bytes: &[u8], path: &Path) -> Result<Mesh> {
    let mut r = bytes;
    read::parse_stream(&mut r, path, u64::MAX)
}

/// Writes one `TAG x y [z]` line (a `v`, `vt` or `vn`), numbers as [`num`] writes them.
fn line(out: &mut String, tag: &str, values: &[f64]) {
    out.push_str(tag);
    for &x in values {
        out.push(' ');
        num(out, x);
    }
    out.push('\n');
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
        line(&mut s, "v", &[p.x, p.y, p.z]);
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
            line(&mut s, "vn", &[n.x, n.y, n.z]);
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
    fn vt_splits_a_vertex_only_in_the_layout_and_round_trips() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("q.obj");
        // Two quads sharing the edge 2-3; vertex 3 has two UVs (a seam), vertex 2 one.
        let text = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvt 0.5 0.5\n\
                    f 1/1 2/2 3/3 4/4\nf 4/5 3/3 5/2\n";
        std::fs::write(&path, text).unwrap();
        let m = read(&path).unwrap();
        assert_eq!(m.mesh.vertex_count(), 5, "the mesh keeps one vertex per v");
        let l = m.layout.as_ref().unwrap();
        assert_eq!(l.welded, vec![0, 1, 2, 3, 4, 3]);
        assert_eq!(
            l.uvs[0][3],
            [0.0, 0.0],
            "v 4's first vt (0 1), v flipped to glTF's"
        );
        assert_eq!(l.uvs[0][5], [0.5, 0.5]);
        assert_eq!(l.corners.as_ref().unwrap(), &vec![0, 1, 2, 3, 5, 2, 4]);
        m.check_layout().unwrap();
        let out = dir.path().join("r.obj");
        crate::io::save(&m, &out).unwrap();
        let back = read(&out).unwrap();
        assert_eq!(back.mesh.positions, m.mesh.positions);
        assert_eq!(back.layout, m.layout);
        let e = parse(
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/2 3/1\n",
            Path::new("t.obj"),
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("t.obj:5: texture coordinate index 2 is out of range"),
            "{e}"
        );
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
