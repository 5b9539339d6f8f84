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

#[cfg(test)]
mod tests {
    use crate::mesh::fixtures::tetra;
    use crate::model::{ImageSource, Layout, Look, Model, Part, Picture};
    use serde_json::json;
    use std::path::Path;
    use std::sync::Arc;

    /// A tetrahedron stored as a textured file stores it: vertex 0 twice (a seam), two
    /// materials, two UV sets and colours.
    fn textured_tetra() -> Model {
        let mut m = Model::new("t", tetra());
        m.layout = Some(Layout {
            welded: vec![0, 1, 2, 3, 0],
            triangles: vec![[0, 2, 1], [0, 1, 3], [4, 3, 2], [1, 2, 3]],
            corners: None,
            uvs: vec![
                (0..5).map(|i| [i as f32 * 0.25, 0.5]).collect(),
                vec![[0.5, 0.5]; 5],
            ],
            colors: Some((0..5).map(|i| [1.0, i as f32 * 0.25, 0.0, 1.0]).collect()),
            parts: vec![
                Part {
                    first_triangle: 0,
                    triangle_count: 3,
                    material: Some(1),
                },
                Part {
                    first_triangle: 3,
                    triangle_count: 1,
                    material: Some(0),
                },
            ],
        });
        m.look = Some(Look {
            materials: vec![
                json!({"name": "a"}),
                json!({"name": "b", "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}),
            ],
            textures: vec![json!({"source": 0, "sampler": 0})],
            samplers: vec![json!({"magFilter": 9729})],
            images: vec![Picture {
                name: Some("img".into()),
                mime: "image/png".into(),
                bytes: Arc::new(vec![137, 80, 78, 71, 1, 2, 3]),
                source: ImageSource::Embedded,
            }],
            extensions: Vec::new(),
        });
        m
    }

    #[test]
    fn a_textured_glb_round_trips_welded_with_its_layout_and_look() {
        let m = textured_tetra();
        m.check_layout().unwrap();
        let bytes = crate::io::glb::to_bytes(&m).unwrap();
        let back = crate::io::glb::parse(&bytes, Path::new("t.glb")).unwrap();
        assert_eq!(
            back.mesh.vertex_count(),
            4,
            "the seam's copies are one vertex"
        );
        assert_eq!(back.mesh.triangles, m.mesh.triangles);
        // The JSON objects come back with glTF's defaults spelt out; the images as they were.
        let (la, lb) = (back.look.as_ref().unwrap(), m.look.as_ref().unwrap());
        assert_eq!(la.images, lb.images);
        assert_eq!(la.materials[1]["name"], "b");
        assert_eq!(
            la.base_color(1).unwrap().texture.unwrap().0.name.as_deref(),
            Some("img")
        );
        // Each primitive holds its own vertices: the file has more of them (the second
        // material's triangle got copies), but every corner has its UVs and colour, the
        // parts their materials, and a second round trip changes nothing.
        let (a, b) = (back.layout.as_ref().unwrap(), m.layout.as_ref().unwrap());
        assert_eq!(a.parts, b.parts);
        assert_eq!(a.file_vertex_count(), 8);
        for (ta, tb) in a.triangles.iter().zip(&b.triangles) {
            for k in 0..3 {
                let (fa, fb) = (ta[k] as usize, tb[k] as usize);
                assert_eq!(a.welded[fa], b.welded[fb]);
                assert_eq!(a.uvs[0][fa], b.uvs[0][fb]);
                assert_eq!(a.uvs[1][fa], b.uvs[1][fb]);
                assert_eq!(
                    a.colors.as_ref().unwrap()[fa],
                    b.colors.as_ref().unwrap()[fb]
                );
            }
        }
        let again = crate::io::glb::parse(
            &crate::io::glb::to_bytes(&back).unwrap(),
            Path::new("t.glb"),
        )
        .unwrap();
        assert_eq!(again.layout, back.layout);
        assert_eq!(again.look, back.look);
        // Without a layout nothing changes: the plain tetrahedron reads back plain.
        let plain = Model::new("p", tetra());
        let back = crate::io::glb::parse(
            &crate::io::glb::to_bytes(&plain).unwrap(),
            Path::new("p.glb"),
        )
        .unwrap();
        assert!(back.layout.is_none() && back.look.is_none());
    }

    #[test]
    fn a_layout_that_does_not_match_its_mesh_is_refused_on_writing() {
        let mut m = textured_tetra();
        if let Some(l) = &mut m.layout {
            l.triangles[1] = [0, 3, 1];
        }
        let e = crate::io::glb::to_bytes(&m).unwrap_err().to_string();
        assert!(e.contains("file triangle 1 is not mesh triangle 1"), "{e}");
    }
}
