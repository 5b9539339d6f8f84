//! The file's own vertex layout of a surface: vertices split where the UV map has a seam (or
//! where attributes differ), each a copy of one vertex of the welded surface that every
//! algorithm works on.
//!
//! A textured asset stores a vertex once per distinct (position, UV, ...) combination, so the
//! surface it describes is torn along every seam. populace welds those copies by position into
//! [`crate::model::Model::mesh`] (one vertex per point of the surface, what the fit, the PCA,
//! the measurements and the renderer's shading read) and keeps the split layout here; writers
//! expand every per-vertex quantity of the welded surface back to the file's vertices, so all
//! copies of a vertex get the same position, normal and skin weights, and a seam never opens.

use crate::error::{Error, Result};
use crate::geom::Vec3;
use std::collections::HashMap;

/// A range of triangles drawn with one material (a glTF primitive, an OBJ `usemtl` run).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Part {
    /// First triangle (index into [`crate::mesh::Mesh::triangles`]).
    pub first_triangle: usize,
    /// Number of triangles.
    pub triangle_count: usize,
    /// Index into [`crate::model::Look::materials`], or `None` for the default material.
    pub material: Option<usize>,
}

/// The file's vertices and what they carry besides the geometry.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Layout {
    /// For each file vertex, the welded vertex it is a copy of (index into the mesh's
    /// positions).
    pub welded: Vec<u32>,
    /// The triangles over file vertices, parallel to the mesh's triangles (triangle `i` here
    /// is triangle `i` of the mesh with each corner mapped through `welded`).
    pub triangles: Vec<[u32; 3]>,
    /// For a mesh that keeps polygons, the file vertex of each polygon corner (parallel to
    /// [`crate::mesh::Polygons::indices`]).
    pub corners: Option<Vec<u32>>,
    /// Texture coordinate sets (`TEXCOORD_0`, `TEXCOORD_1`, ...), one `[u, v]` per file
    /// vertex, in glTF's convention (v grows downwards from the image's top).
    pub uvs: Vec<Vec<[f32; 2]>>,
    /// Vertex colours (`COLOR_0`), linear RGBA per file vertex.
    pub colors: Option<Vec<[f32; 4]>>,
    /// The triangles' materials, in triangle order; empty means one part with no material.
    pub parts: Vec<Part>,
}

/// The result of [`weld`]: the welded surface and the map from the file's vertices to it.
#[derive(Debug, Clone, PartialEq)]
pub struct Welded {
    /// One position per welded vertex, in order of first appearance in the file.
    pub positions: Vec<Vec3>,
    /// For each file vertex, its welded vertex.
    pub map: Vec<u32>,
    /// For each welded vertex, the first file vertex that is a copy of it.
    pub first: Vec<u32>,
}

impl Welded {
    /// True when no two file vertices were merged.
    pub fn is_identity(&self) -> bool {
        self.positions.len() == self.map.len()
    }
}

/// Welds vertices at exactly the same position (bit for bit: the copies a seam makes are
/// exact, while two distinct vertices of a surface never share a position), numbering the
/// welded vertices in order of first appearance. Vertices that one of `triangles` joins are
/// never welded (a seam's copies lie on different sides of it; a triangle whose corners
/// coincide is degenerate geometry, kept as it is).
///
/// # Performance
/// Two hash lookups per vertex and a pass over the triangles: about a millisecond for 15k
/// vertices.
pub fn weld(positions: &[Vec3], triangles: &[[u32; 3]]) -> Welded {
    let key = |p: &Vec3| {
        // +0.0 and -0.0 are the same point.
        [p.x + 0.0, p.y + 0.0, p.z + 0.0].map(f64::to_bits)
    };
    let number = |apart: &dyn Fn(usize, u32) -> bool| {
        let mut seen: HashMap<([u64; 3], u32), u32> = HashMap::with_capacity(positions.len());
        let mut out = Welded {
            positions: Vec::with_capacity(positions.len()),
            map: Vec::with_capacity(positions.len()),
            first: Vec::with_capacity(positions.len()),
        };
        for (i, p) in positions.iter().enumerate() {
            let next = out.positions.len() as u32;
            // A vertex kept apart is its own key.
            let own = if apart(i, next) { i as u32 } else { u32::MAX };
            let w = *seen.entry((key(p), own)).or_insert(next);
            if w == next {
                out.positions.push(*p);
                out.first.push(i as u32);
            }
            out.map.push(w);
        }
        out
    };
    let first = number(&|_, _| false);
    let mut apart = vec![false; first.positions.len()];
    for t in triangles {
        let w = t.map(|v| first.map.get(v as usize).copied().unwrap_or(u32::MAX));
        for (a, b) in [(0, 1), (1, 2), (2, 0)] {
            if w[a] == w[b] && t[a] != t[b] && w[a] != u32::MAX {
                apart[w[a] as usize] = true;
            }
        }
    }
    if !apart.contains(&true) {
        return first;
    }
    number(&|i, _| apart[first.map[i] as usize])
}

impl Layout {
    /// Number of the file's vertices.
    pub fn file_vertex_count(&self) -> usize {
        self.welded.len()
    }

    /// For each welded vertex (of `welded_count`), the first file vertex that is a copy of it.
    pub fn first_copies(&self, welded_count: usize) -> Vec<u32> {
        let mut first = vec![u32::MAX; welded_count];
        for (i, &w) in self.welded.iter().enumerate().rev() {
            if let Some(f) = first.get_mut(w as usize) {
                *f = i as u32;
            }
        }
        first
    }

    /// Number of welded vertices that the file stores more than once (the seams' vertices),
    /// and the number of extra copies in all.
    pub fn seams(&self, welded_count: usize) -> (usize, usize) {
        let mut copies = vec![0u32; welded_count];
        for &w in &self.welded {
            if let Some(c) = copies.get_mut(w as usize) {
                *c += 1;
            }
        }
        let split = copies.iter().filter(|&&c| c > 1).count();
        (split, self.welded.len().saturating_sub(welded_count))
    }

    /// A per-welded-vertex quantity expanded to the file's vertices.
    pub fn expand<T: Clone>(&self, per_welded: &[T]) -> Vec<T> {
        self.welded
            .iter()
            .map(|&w| per_welded[w as usize].clone())
            .collect()
    }

    /// The parts to write: the stored ones, or one part of every triangle with no material.
    pub fn parts_or_whole(&self) -> Vec<Part> {
        if self.parts.is_empty() {
            vec![Part {
                first_triangle: 0,
                triangle_count: self.triangles.len(),
                material: None,
            }]
        } else {
            self.parts.clone()
        }
    }

    /// Checks the layout against a welded mesh of `welded_count` vertices with `triangles`
    /// (and `corners` polygon corners): every map entry in range, the triangles parallel to
    /// the mesh's, every UV set and the colours one per file vertex, the parts covering the
    /// triangles in order and naming materials below `materials`.
    ///
    /// # Errors
    /// [`Error::Invalid`] naming what does not match.
    pub fn check(
        &self,
        welded_count: usize,
        triangles: &[[u32; 3]],
        polygon_corners: Option<&[u32]>,
        materials: usize,
    ) -> Result<()> {
        let bad = |what: String| {
            Err(Error::invalid(
                "vertex layout",
                what,
                "the model's layout no longer matches its mesh; load the file again",
            ))
        };
        let nf = self.welded.len();
        if let Some(&w) = self.welded.iter().find(|&&w| w as usize >= welded_count) {
            return bad(format!(
                "a file vertex maps to welded vertex {w} of {welded_count}"
            ));
        }
        if self.triangles.len() != triangles.len() {
            return bad(format!(
                "{} file triangles for {} mesh triangles",
                self.triangles.len(),
                triangles.len()
            ));
        }
        for (i, (ft, t)) in self.triangles.iter().zip(triangles).enumerate() {
            if ft.iter().any(|&v| v as usize >= nf) || ft.map(|v| self.welded[v as usize]) != *t {
                return bad(format!("file triangle {i} is not mesh triangle {i}"));
            }
        }
        match (&self.corners, polygon_corners) {
            (Some(c), Some(p)) => {
                if c.len() != p.len()
                    || c.iter()
                        .zip(p)
                        .any(|(&f, &w)| f as usize >= nf || self.welded[f as usize] != w)
                {
                    return bad("the polygon corners do not match the mesh's polygons".into());
                }
            }
            (None, None) | (None, Some(_)) => {}
            (Some(_), None) => return bad("polygon corners for a mesh without polygons".into()),
        }
        for (k, set) in self.uvs.iter().enumerate() {
            if set.len() != nf {
                return bad(format!(
                    "TEXCOORD_{k} has {} entries for {nf} file vertices",
                    set.len()
                ));
            }
        }
        if let Some(c) = &self.colors
            && c.len() != nf
        {
            return bad(format!(
                "COLOR_0 has {} entries for {nf} file vertices",
                c.len()
            ));
        }
        let mut next = 0;
        for p in &self.parts {
            if p.first_triangle != next {
                return bad(format!("a part starts at triangle {}", p.first_triangle));
            }
            if let Some(m) = p.material
                && m >= materials
            {
                return bad(format!("a part names material {m} of {materials}"));
            }
            next += p.triangle_count;
        }
        if !self.parts.is_empty() && next != triangles.len() {
            return bad(format!(
                "the parts cover {next} of {} triangles",
                triangles.len()
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weld_merges_exact_copies_in_first_order() {
        let p = |x: f64| Vec3::new(x, 0.0, 0.0);
        let w = weld(&[p(1.0), p(2.0), p(1.0), p(-0.0), p(0.0), p(2.0)], &[]);
        assert_eq!(w.positions, vec![p(1.0), p(2.0), p(0.0)]);
        assert_eq!(w.map, vec![0, 1, 0, 2, 2, 1]);
        assert_eq!(w.first, vec![0, 1, 3]);
        assert!(!w.is_identity());
        assert!(weld(&[p(1.0), p(1.0 + 1e-12)], &[]).is_identity());
        // Copies that one triangle joins stay apart; the others still weld.
        let w = weld(&[p(0.0), p(0.0), p(1.0), p(1.0)], &[[0, 1, 2]]);
        assert_eq!(w.map, vec![0, 1, 2, 2]);
    }

    #[test]
    fn layout_expands_counts_and_checks() {
        let l = Layout {
            welded: vec![0, 1, 2, 0],
            triangles: vec![[0, 1, 2], [3, 2, 1]],
            uvs: vec![vec![[0.0, 0.0]; 4]],
            ..Default::default()
        };
        assert_eq!(l.expand(&['a', 'b', 'c']), vec!['a', 'b', 'c', 'a']);
        assert_eq!(l.first_copies(3), vec![0, 1, 2]);
        assert_eq!(l.seams(3), (1, 1));
        l.check(3, &[[0, 1, 2], [0, 2, 1]], None, 0).unwrap();
        assert!(l.check(3, &[[0, 1, 2], [1, 2, 0]], None, 0).is_err());
        assert!(l.check(2, &[[0, 1, 2], [0, 2, 1]], None, 0).is_err());
        let mut short = l.clone();
        short.uvs[0].pop();
        assert!(short.check(3, &[[0, 1, 2], [0, 2, 1]], None, 0).is_err());
        let mut parts = l.clone();
        parts.parts = vec![Part {
            first_triangle: 0,
            triangle_count: 2,
            material: Some(1),
        }];
        assert!(parts.check(3, &[[0, 1, 2], [0, 2, 1]], None, 1).is_err());
        parts.check(3, &[[0, 1, 2], [0, 2, 1]], None, 2).unwrap();
    }
}
