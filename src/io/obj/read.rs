//! Reading OBJ, line by line: from a byte slice, or streamed from a file so that neither a
//! huge file nor an endless stream is ever held in memory (the vertex and face limits stop it).

use crate::error::{Error, Location, Result};
use crate::geom::Vec3;
use crate::io::{MAX_FACES, MAX_VERTICES};
use crate::mesh::{Group, Mesh, Normals, Polygons};
use std::io::BufRead;
use std::path::Path;

/// Longest line accepted (bytes). Real OBJ lines are short; a longer one is not OBJ text, and
/// refusing it keeps the line buffer small on a file with no newlines.
pub(super) const MAX_LINE: usize = 1 << 20;
/// Most `vn` normals kept.
const MAX_NORMALS: usize = 2 * MAX_VERTICES;
/// Most face corners in all (quads at the face limit).
const MAX_CORNERS: usize = 4 * MAX_FACES;

/// What an OBJ says about texturing: its `vt` pool, each polygon corner's `vt` (parallel to
/// the polygons' indices; `u32::MAX` for a corner without one), the `usemtl` runs (first
/// face, material name) and the `mtllib` files.
#[derive(Debug, Clone, PartialEq, Default)]
pub(super) struct Texturing {
    pub uvs: Vec<[f32; 2]>,
    pub corners: Vec<u32>,
    pub materials: Vec<(usize, String)>,
    pub libraries: Vec<String>,
}

/// Parses OBJ text read from `r`, stopping with [`Error::Limit`] once more than `byte_limit`
/// bytes came in; `path` labels errors.
pub(super) fn parse_stream(r: &mut impl BufRead, path: &Path, byte_limit: u64) -> Result<Mesh> {
    parse_textured(r, path, byte_limit).map(|(m, _)| m)
}

/// [`parse_stream`], with the texturing when the file has `vt` corners.
pub(super) fn parse_textured(
    r: &mut impl BufRead,
    path: &Path,
    byte_limit: u64,
) -> Result<(Mesh, Option<Texturing>)> {
    let mut p = Parser::new(path);
    let mut buf = Vec::with_capacity(256);
    let mut total = 0u64;
    let mut line_no = 0usize;
    loop {
        buf.clear();
        let mut line = std::io::Read::take(&mut *r, MAX_LINE as u64 + 1);
        let n = line
            .read_until(b'\n', &mut buf)
            .map_err(|e| Error::io(path, e))?;
        if n == 0 {
            break;
        }
        line_no += 1;
        total += n as u64;
        if total > byte_limit {
            return Err(crate::io::too_large(
                path,
                "the stream is longer than the limit",
                byte_limit,
            ));
        }
        if buf.len() > MAX_LINE {
            return Err(p.err(
                line_no,
                format!("line longer than {MAX_LINE} bytes"),
                "this is not OBJ text (or the file lost its line breaks); export it again",
            ));
        }
        let raw = buf.strip_suffix(b"\n").unwrap_or(&buf);
        p.line(line_no, raw)?;
    }
    if total == 0 {
        return Err(Error::format(
            path,
            Location::File,
            "the file is empty",
            "the export or copy that made it failed; export it again",
        ));
    }
    p.finish()
}

/// The reader's state between lines.
struct Parser<'p> {
    path: &'p Path,
    positions: Vec<Vec3>,
    normals: Vec<Vec3>,
    polys: Polygons,
    corner_normals: Vec<u32>,
    all_corners_have_normals: bool,
    face_lines: Vec<u32>,
    groups: Vec<Group>,
    face: Vec<i64>,
    face_n: Vec<i64>,
    face_t: Vec<i64>,
    tex: Texturing,
}

impl<'p> Parser<'p> {
    fn new(path: &'p Path) -> Self {
        Parser {
            path,
            positions: Vec::new(),
            normals: Vec::new(),
            polys: Polygons::new(),
            corner_normals: Vec::new(),
            all_corners_have_normals: true,
            face_lines: Vec::new(),
            groups: Vec::new(),
            face: Vec::with_capacity(8),
            face_n: Vec::with_capacity(8),
            face_t: Vec::with_capacity(8),
            tex: Texturing::default(),
        }
    }

    fn err(&self, line: usize, msg: String, hint: &str) -> Error {
        Error::format(self.path, Location::Line(line), msg, hint)
    }

    fn limit(&self, what: &str, limit: usize) -> Error {
        Error::limit(
            self.path.display().to_string(),
            format!("too many {what}"),
            limit,
            "decimate the model; game characters need far fewer",
        )
    }

    /// One line (without its `\n`).
    fn line(&mut self, line_no: usize, raw: &[u8]) -> Result<()> {
        let line = std::str::from_utf8(raw).map_err(|_| {
            self.err(
                line_no,
                "the line is not valid UTF-8 text".into(),
                "is this really an OBJ file?",
            )
        })?;
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            return Ok(());
        }
        let mut it = line.split_ascii_whitespace();
        let tag = it.next().unwrap_or("");
        match tag {
            "v" | "vn" => {
                let mut xyz = [0.0f64; 3];
                for (k, c) in xyz.iter_mut().enumerate() {
                    let tok = it.next().ok_or_else(|| {
                        self.err(
                            line_no,
                            format!("`{tag}` needs 3 coordinates, found {k}"),
                            "write `v x y z`",
                        )
                    })?;
                    *c = tok.parse::<f64>().map_err(|_| {
                        self.err(
                            line_no,
                            format!("coordinate {tok:?} is not a number"),
                            "fix or re-export the model",
                        )
                    })?;
                    if !c.is_finite() {
                        return Err(self.err(
                            line_no,
                            format!("coordinate {tok:?} is not finite"),
                            "the exporter wrote NaN or infinity; fix the model's geometry",
                        ));
                    }
                }
                let v = Vec3::new(xyz[0], xyz[1], xyz[2]);
                if tag == "v" {
                    if self.positions.len() >= MAX_VERTICES {
                        return Err(self.limit("vertices", MAX_VERTICES));
                    }
                    self.positions.push(v);
                } else {
                    // Smooth exports have one normal per vertex, flat ones one per face;
                    // twice the vertex limit allows both without unbounded memory.
                    if self.normals.len() >= MAX_NORMALS {
                        return Err(self.limit("normals", MAX_NORMALS));
                    }
                    self.normals.push(v);
                }
            }
            "f" => self.face(line_no, line, it)?,
            "g" | "o" => {
                let name = line[tag.len()..].trim().to_string();
                let first = self.polys.face_count();
                if let Some(last) = self.groups.last_mut()
                    && last.face_count == 0
                    && last.first_face == first
                {
                    self.groups.pop();
                }
                if let Some(last) = self.groups.last_mut() {
                    last.face_count = first - last.first_face;
                }
                self.groups.push(Group {
                    name,
                    first_face: first,
                    face_count: 0,
                });
            }
            "vt" => {
                let mut uv = [0.0f32; 2];
                for (k, c) in uv.iter_mut().enumerate() {
                    let tok = it.next().unwrap_or(if k == 1 { "0" } else { "" });
                    *c = tok
                        .parse::<f32>()
                        .ok()
                        .filter(|x| x.is_finite())
                        .ok_or_else(|| {
                            self.err(
                                line_no,
                                format!("texture coordinate {tok:?} is not a finite number"),
                                "write `vt u v`; fix or re-export the model's UVs",
                            )
                        })?;
                }
                if self.tex.uvs.len() >= MAX_NORMALS {
                    return Err(self.limit("texture coordinates", MAX_NORMALS));
                }
                // OBJ's v grows upwards from the image's bottom; populace keeps glTF's.
                self.tex.uvs.push([uv[0], 1.0 - uv[1]]);
            }
            "usemtl" => {
                let name = line[tag.len()..].trim().to_string();
                self.tex.materials.push((self.polys.face_count(), name));
            }
            "mtllib" => {
                let name = line[tag.len()..].trim();
                if !name.is_empty() && self.tex.libraries.len() < 16 {
                    self.tex.libraries.push(name.to_string());
                }
            }
            // Smoothing groups, lines and points carry nothing populace uses.
            _ => {}
        }
        Ok(())
    }

    fn face<'a>(
        &mut self,
        line_no: usize,
        line: &str,
        tokens: impl Iterator<Item = &'a str>,
    ) -> Result<()> {
        self.face.clear();
        self.face_n.clear();
        self.face_t.clear();
        for tok in tokens {
            let mut parts = tok.split('/');
            let vi =
                parse_index(parts.next().unwrap_or(""), self.positions.len()).ok_or_else(|| {
                    self.err(
                        line_no,
                        format!("face corner {tok:?} is not a valid index"),
                        "use `f a b c` with 1-based or negative indices",
                    )
                })?;
            match parts.next() {
                Some(t) if !t.is_empty() => self.face_t.push(
                    parse_index(t, self.tex.uvs.len())
                        .filter(|&i| i >= 0)
                        .ok_or_else(|| {
                            self.err(
                                line_no,
                                format!("texture coordinate index in {tok:?} is not valid"),
                                "fix the face's vt indices",
                            )
                        })?,
                ),
                _ => self.face_t.push(-1),
            }
            let ni = match parts.next() {
                Some(s) if !s.is_empty() => {
                    Some(parse_index(s, self.normals.len()).ok_or_else(|| {
                        self.err(
                            line_no,
                            format!("normal index in {tok:?} is not valid"),
                            "fix the face's normal indices",
                        )
                    })?)
                }
                _ => None,
            };
            self.face.push(vi);
            match ni {
                Some(n) => self.face_n.push(n),
                None => self.all_corners_have_normals = false,
            }
        }
        if self.face.len() < 3 {
            return Err(self.err(
                line_no,
                format!(
                    "face has {} vertices; faces need at least 3",
                    self.face.len()
                ),
                "remove the face or fix its indices",
            ));
        }
        // Indices are kept as u32: anything at or past the vertex limit can never be in range.
        for (k, &i) in self.face.iter().enumerate() {
            if i < 0 {
                return Err(self.err(
                    line_no,
                    format!(
                        "face index {} points before the first vertex",
                        face_token(line, k)
                    ),
                    "fix the relative (negative) index",
                ));
            }
            if i >= MAX_VERTICES as i64 {
                return Err(self.err(
                    line_no,
                    format!(
                        "face index {} is beyond the {MAX_VERTICES}-vertex limit",
                        face_token(line, k)
                    ),
                    "the face refers to a vertex that cannot exist; re-export the model",
                ));
            }
        }
        if self.polys.face_count() >= MAX_FACES {
            return Err(self.limit("faces", MAX_FACES));
        }
        if self.polys.indices.len() + self.face.len() > MAX_CORNERS {
            return Err(self.limit("face corners", MAX_CORNERS));
        }
        let idx: Vec<u32> = self.face.iter().map(|&i| i as u32).collect();
        self.polys.push(&idx);
        self.face_lines.push(line_no as u32);
        for &t in &self.face_t {
            if t >= self.tex.uvs.len() as i64 {
                return Err(self.err(
                    line_no,
                    format!(
                        "texture coordinate index {} is out of range: {} `vt` lines come before it",
                        t + 1,
                        self.tex.uvs.len()
                    ),
                    "the face refers to a texture coordinate that does not exist; re-export the model",
                ));
            }
        }
        // Texture corners are kept only from the first face that has one (earlier corners get
        // "none"): an untextured file of millions of faces keeps no per-corner array.
        if !self.tex.corners.is_empty() || self.face_t.iter().any(|&t| t >= 0) {
            if self.tex.corners.is_empty() {
                let before = self.polys.indices.len() - self.face.len();
                self.tex.corners.resize(before, u32::MAX);
            }
            self.tex.corners.extend(
                self.face_t
                    .iter()
                    .map(|&t| u32::try_from(t).unwrap_or(u32::MAX)),
            );
        }
        if self.face_n.len() == self.face.len() {
            self.corner_normals.extend(
                self.face_n
                    .iter()
                    .map(|&n| n.clamp(0, u32::MAX as i64) as u32),
            );
        }
        Ok(())
    }

    fn finish(mut self) -> Result<(Mesh, Option<Texturing>)> {
        let path = self.path;
        if let Some(last) = self.groups.last_mut() {
            last.face_count = self.polys.face_count() - last.first_face;
            if last.face_count == 0 {
                self.groups.pop();
            }
        }
        if self.positions.is_empty() {
            return Err(Error::format(
                path,
                Location::File,
                "no vertices (`v` lines) found",
                "is this an OBJ file? export the model again",
            ));
        }
        if self.polys.face_count() == 0 {
            return Err(Error::format(
                path,
                Location::File,
                "no faces (`f` lines) found",
                "populace needs a surface, not a point cloud; export faces too",
            ));
        }
        // Positive indices may refer to vertices defined later in the file, so range is
        // checked once everything is read.
        let n = self.positions.len() as u32;
        for (f, &line) in self.polys.iter().zip(&self.face_lines) {
            if let Some(&bad) = f.iter().find(|&&i| i >= n) {
                return Err(self.err(
                    line as usize,
                    format!(
                        "face index {} is out of range: the file has {n} vertices",
                        u64::from(bad) + 1
                    ),
                    "the face refers to a vertex that does not exist; re-export the model",
                ));
            }
        }
        let nn = self.normals.len() as u32;
        let normals = if self.all_corners_have_normals
            && self.corner_normals.len() == self.polys.indices.len()
            && self.corner_normals.iter().all(|&c| c < nn)
        {
            Some(Normals::PerCorner {
                values: self.normals,
                corners: self.corner_normals,
            })
        } else {
            None
        };
        let all_tris = self.polys.iter().all(|f| f.len() == 3);
        let mut mesh = Mesh::from_polygons(self.positions, self.polys);
        if all_tris {
            mesh.polygons = None;
        }
        mesh.normals = normals;
        mesh.groups = self.groups;
        let has_uv = self.tex.corners.iter().any(|&c| c != u32::MAX);
        Ok((mesh, has_uv.then_some(self.tex)))
    }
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
        // checked: `i64::MIN` would overflow the sum below.
        i => (count as i64).checked_add(i),
    }
}
