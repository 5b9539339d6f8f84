//! X3D out: the thesis's export format (an `IndexedFaceSet` in a `Shape`).

use crate::mesh::Mesh;
use std::fmt::Write as _;

/// Escapes text for an XML attribute.
fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The X3D document of `mesh`: its polygons (or triangles) as an `IndexedFaceSet` with
/// per-vertex normals, counter-clockwise and solid=false (examples are not always closed).
pub fn to_string(mesh: &Mesh, name: &str) -> String {
    let mut s = String::with_capacity(mesh.vertex_count() * 40 + mesh.face_count() * 24 + 512);
    s.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    s.push_str("<!DOCTYPE X3D PUBLIC \"ISO//Web3D//DTD X3D 3.3//EN\" \"http://www.web3d.org/specifications/x3d-3.3.dtd\">\n");
    s.push_str("<X3D profile=\"Interchange\" version=\"3.3\">\n");
    let _ = writeln!(
        s,
        "  <head><meta name=\"generator\" content=\"populace {}\"/></head>",
        env!("CARGO_PKG_VERSION")
    );
    s.push_str("  <Scene>\n");
    let _ = writeln!(s, "    <Shape DEF=\"{}\">", xml_escape(&sanitize(name)));
    s.push_str("      <Appearance><Material diffuseColor=\"0.8 0.7 0.6\"/></Appearance>\n");
    s.push_str(
        "      <IndexedFaceSet solid=\"false\" ccw=\"true\" normalPerVertex=\"true\" coordIndex=\"",
    );
    let faces = mesh.export_faces();
    for (k, f) in faces.iter().enumerate() {
        if k > 0 {
            s.push(' ');
        }
        for &v in f {
            let _ = write!(s, "{v} ");
        }
        s.push_str("-1");
    }
    s.push_str("\">\n        <Coordinate point=\"");
    for (k, p) in mesh.positions.iter().enumerate() {
        if k > 0 {
            s.push_str(", ");
        }
        let _ = write!(s, "{:.6} {:.6} {:.6}", p.x, p.y, p.z);
    }
    s.push_str("\"/>\n        <Normal vector=\"");
    for (k, n) in mesh.vertex_normals().iter().enumerate() {
        if k > 0 {
            s.push_str(", ");
        }
        let _ = write!(s, "{:.5} {:.5} {:.5}", n.x, n.y, n.z);
    }
    s.push_str("\"/>\n      </IndexedFaceSet>\n    </Shape>\n  </Scene>\n</X3D>\n");
    s
}

/// X3D DEF names must be XML NMTOKEN-like: letters, digits, `_` and `-`, not starting with a digit.
fn sanitize(name: &str) -> String {
    let mut s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if s.is_empty() || s.starts_with(|c: char| c.is_ascii_digit() || c == '-') {
        s.insert(0, '_');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::fixtures::cube;

    #[test]
    fn cube_x3d_has_six_faces_and_eight_points() {
        let x = to_string(&cube(), "1 cube<&>");
        assert_eq!(x.matches("-1").count(), 6);
        assert!(x.contains("DEF=\"_1_cube___\""));
        let pts = x
            .split("point=\"")
            .nth(1)
            .unwrap()
            .split('"')
            .next()
            .unwrap();
        assert_eq!(pts.split(", ").count(), 8);
    }
}
