//! What a primitive carries besides geometry and skin (texture coordinates, vertex colours,
//! its material), and welding the file's split vertices into one surface.

use super::checks::{self, Want};
use crate::error::{Error, Location, Result};
use crate::geom::{Real, Vec3};
use crate::io::MAX_VERTICES;
use crate::model::layout::{Layout, Part, weld};
use std::path::Path;

/// Most texture coordinate sets kept (`TEXCOORD_0` .. `TEXCOORD_3`).
pub(super) const MAX_UV_SETS: u32 = 4;

/// The UVs, colours and materials of the primitives read so far, per file vertex.
#[derive(Default)]
pub(super) struct Extras {
    uvs: Vec<Option<Vec<[f32; 2]>>>,
    colors: Option<Vec<[f32; 4]>>,
    parts: Vec<Part>,
    vertices: usize,
}

impl Extras {
    /// Reads one primitive's `TEXCOORD_n` and `COLOR_0` (`vertices` new vertices) and records
    /// its `triangle_count` triangles as a part with its material.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn primitive<'a, 's, F>(
        &mut self,
        prim: &gltf::Primitive<'a>,
        reader: &gltf::mesh::Reader<'a, 's, F>,
        check: &impl Fn(&gltf::Accessor, &Want) -> Result<()>,
        vertices: usize,
        triangle_count: usize,
        path: &Path,
    ) -> Result<()>
    where
        F: Clone + Fn(gltf::Buffer<'a>) -> Option<&'s [u8]>,
    {
        use gltf::accessor::Dimensions::{Vec2, Vec3 as V3, Vec4};
        let short = |a: &gltf::Accessor, n: usize| {
            Error::format(
                path,
                Location::Accessor(a.index()),
                format!("the accessor has {n} elements but the primitive has {vertices} vertices"),
                "every attribute needs one element per vertex; export the mesh again",
            )
        };
        for set in 0..MAX_UV_SETS {
            let Some(acc) = prim.get(&gltf::Semantic::TexCoords(set)) else {
                continue;
            };
            check(
                &acc,
                &Want {
                    what: "TEXCOORD",
                    types: checks::WEIGHT,
                    dims: &[Vec2],
                    max_count: MAX_VERTICES,
                },
            )?;
            let uv: Vec<[f32; 2]> = reader
                .read_tex_coords(set)
                .map(|t| t.into_f32().collect())
                .unwrap_or_default();
            if uv.len() != vertices {
                return Err(short(&acc, uv.len()));
            }
            let k = set as usize;
            if self.uvs.len() <= k {
                self.uvs.resize(k + 1, None);
            }
            let dst = self.uvs[k].get_or_insert_with(|| vec![[0.0; 2]; self.vertices]);
            dst.resize(self.vertices, [0.0; 2]);
            dst.extend(uv);
        }
        if let Some(acc) = prim.get(&gltf::Semantic::Colors(0)) {
            check(
                &acc,
                &Want {
                    what: "COLOR_0",
                    types: checks::WEIGHT,
                    dims: &[V3, Vec4],
                    max_count: MAX_VERTICES,
                },
            )?;
            let c: Vec<[f32; 4]> = reader
                .read_colors(0)
                .map(|c| c.into_rgba_f32().collect())
                .unwrap_or_default();
            if c.len() != vertices {
                return Err(short(&acc, c.len()));
            }
            let dst = self
                .colors
                .get_or_insert_with(|| vec![[1.0; 4]; self.vertices]);
            dst.resize(self.vertices, [1.0; 4]);
            dst.extend(c);
        }
        self.vertices += vertices;
        let first_triangle = self.parts.iter().map(|p| p.triangle_count).sum();
        self.parts.push(Part {
            first_triangle,
            triangle_count,
            material: prim.material().index(),
        });
        Ok(())
    }

    /// True when there is anything to keep besides the geometry.
    fn any(&self) -> bool {
        self.uvs.iter().any(Option::is_some)
            || self.colors.is_some()
            || self.parts.iter().any(|p| p.material.is_some())
            || self.parts.len() > 1
    }
}

/// The file's surface, welded: the per-vertex attributes of the file (`positions`,
/// `normals`, `influences`, `morphs`) are replaced by those of each welded vertex's first
/// copy and `triangles` are renumbered; the returned layout maps back. `None` (and nothing
/// changed) when the file has no copies and nothing but geometry to keep.
pub(super) fn weld_file(
    extras: Extras,
    positions: &mut Vec<Vec3>,
    triangles: &mut [[u32; 3]],
    normals: &mut Vec<Vec3>,
    influences: &mut Vec<Vec<(u16, Real)>>,
    morphs: &mut [Vec<Vec3>],
) -> Option<Layout> {
    let w = weld(positions, triangles);
    if w.is_identity() && !extras.any() {
        return None;
    }
    let nf = positions.len();
    let file_triangles = triangles.to_vec();
    for t in triangles.iter_mut() {
        *t = t.map(|v| w.map[v as usize]);
    }
    let pick = |v: &mut Vec<Vec3>| {
        if v.len() == nf {
            *v = w.first.iter().map(|&f| v[f as usize]).collect();
        }
    };
    pick(normals);
    for m in morphs.iter_mut() {
        pick(m);
    }
    if influences.len() == nf {
        *influences = w
            .first
            .iter()
            .map(|&f| std::mem::take(&mut influences[f as usize]))
            .collect();
    }
    *positions = w.positions;
    let uvs = extras
        .uvs
        .into_iter()
        .map(|s| {
            let mut s = s.unwrap_or_default();
            s.resize(nf, [0.0; 2]);
            s
        })
        .collect();
    let colors = extras.colors.map(|mut c| {
        c.resize(nf, [1.0; 4]);
        c
    });
    let parts = if extras.parts.len() == 1 && extras.parts[0].material.is_none() {
        Vec::new()
    } else {
        extras.parts
    };
    Some(Layout {
        welded: w.map,
        triangles: file_triangles,
        corners: None,
        uvs,
        colors,
        parts,
    })
}
