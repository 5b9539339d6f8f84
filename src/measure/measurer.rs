//! [`Measurer`]: the measurements of one topology (the reference's), precomputed once: the
//! landmark and contour vertices, and per contour the band of triangles its tape may cut.

use super::*;
/// Measurements of one topology (the reference's), precomputed for speed.
#[derive(Debug, Clone)]
pub struct Measurer {
    pub(super) defs: Vec<Definition>,
    pub(super) triangles: Vec<[u32; 3]>,
    pub(super) landmarks: BTreeMap<String, u32>,
    pub(super) contours: BTreeMap<String, Vec<u32>>,
    pub(super) bands: BTreeMap<String, Band>,
    /// Vertices that can be the lowest of a body in the rest pose ([`sparse::FLOOR_BAND`]).
    pub(super) floor: Vec<u32>,
}

/// The triangles around a contour that its tape may cut, over their own vertices.
#[derive(Debug, Clone)]
pub(super) struct Band {
    /// The mesh's vertices the band uses: those of its triangles, then the rest of their
    /// neighbours' (so every band vertex gets the normal it has on the whole mesh).
    pub(super) vertices: Vec<u32>,
    /// Triangles the tape may cut, indexing `vertices`.
    pub(super) triangles: Vec<[u32; 3]>,
    /// `triangles`, then every other triangle touching one of their vertices: what the
    /// vertex normals are taken over.
    pub(super) around: Vec<[u32; 3]>,
    /// Each cut triangle's subdivisions, from the rest mesh.
    pub(super) subdivisions: Vec<u8>,
    /// Row starts of `incident`, one per band vertex and one past the end.
    pub(super) incident_offsets: Vec<u32>,
    /// The `around` triangles at each band vertex, ascending ([`section::Incidence`]).
    pub(super) incident: Vec<u32>,
}

impl Band {
    /// The band of `cut` (mesh indices) in `mesh` at rest, whose vertex normals are `normals`.
    pub(super) fn new(mesh: &Mesh, normals: &[Vec3], cut: Vec<[u32; 3]>) -> Band {
        let mut inner: Vec<u32> = cut.iter().flatten().copied().collect();
        inner.sort_unstable();
        inner.dedup();
        let touches = |t: &[u32; 3]| t.iter().any(|v| inner.binary_search(v).is_ok());
        let is_cut: std::collections::HashSet<[u32; 3]> = cut.iter().copied().collect();
        let mut around = cut.clone();
        around.extend(
            mesh.triangles
                .iter()
                .filter(|t| touches(t) && !is_cut.contains(*t))
                .copied(),
        );
        let mut vertices: Vec<u32> = around.iter().flatten().copied().collect();
        vertices.sort_unstable();
        vertices.dedup();
        let local = |v: u32| vertices.binary_search(&v).unwrap_or(0) as u32;
        let subdivisions = cut
            .iter()
            .map(|t| {
                let p = t.map(|v| mesh.positions[v as usize]);
                let n = t.map(|v| normals[v as usize]);
                smooth::subdivisions(&p, &n) as u8
            })
            .collect();
        let around: Vec<[u32; 3]> = around.iter().map(|t| t.map(local)).collect();
        let (incident_offsets, incident) = incidence(vertices.len(), &around);
        Band {
            triangles: cut.iter().map(|t| t.map(local)).collect(),
            around,
            vertices,
            subdivisions,
            incident_offsets,
            incident,
        }
    }
}

/// The triangles at each of `vertices` vertices, as [`section::Incidence`]'s rows.
pub(super) fn incidence(vertices: usize, triangles: &[[u32; 3]]) -> (Vec<u32>, Vec<u32>) {
    let mut offsets = vec![0u32; vertices + 1];
    for t in triangles {
        for &v in t {
            offsets[v as usize + 1] += 1;
        }
    }
    for v in 0..vertices {
        offsets[v + 1] += offsets[v];
    }
    let mut next: Vec<u32> = offsets[..vertices].to_vec();
    let mut rows = vec![0u32; offsets[vertices] as usize];
    for (ti, t) in triangles.iter().enumerate() {
        for &v in t {
            rows[next[v as usize] as usize] = ti as u32;
            next[v as usize] += 1;
        }
    }
    (offsets, rows)
}

/// Half-thickness (m) of the slab around a contour's rest plane whose triangles are cut.
pub(super) const BAND_SLAB: Real = 0.08;
/// Radius of the band around a contour's centre, in multiples of the contour's own radius.
pub(super) const BAND_RADIUS: Real = 2.5;

impl Measurer {
    /// Prepares `defs` for meshes with `mesh`'s topology and `landmarks` (vertex anchors;
    /// point anchors are snapped to the nearest vertex of `mesh`).
    ///
    /// # Errors
    /// [`Error::Invalid`] when the landmarks do not fit the mesh.
    pub fn new(mesh: &Mesh, landmarks: &Landmarks, defs: Vec<Definition>) -> Result<Measurer> {
        landmarks.check(mesh.vertex_count())?;
        let nearest = |p: &Vec3| -> u32 {
            crate::landmarks::auto::edit::nearest_vertex(mesh, p).unwrap_or(0)
        };
        let lms: BTreeMap<String, u32> = landmarks
            .landmarks
            .iter()
            .map(|(n, a)| {
                (
                    n.clone(),
                    match a {
                        Anchor::Vertex(v) => *v,
                        Anchor::Point(p) => nearest(p),
                    },
                )
            })
            .collect();
        let contours: BTreeMap<String, Vec<u32>> = landmarks
            .contours
            .iter()
            .map(|(n, c)| {
                (
                    n.clone(),
                    match c {
                        Contour::Vertices(v) => v.clone(),
                        Contour::Points(p) => p.iter().map(nearest).collect(),
                    },
                )
            })
            .collect();
        // A band of triangles around each contour, wide enough that the contour's plane still
        // cuts inside it when the body changes shape: within BAND_SLAB of the plane at rest
        // and BAND_RADIUS times the contour's radius of its centre.
        let mut bands = BTreeMap::new();
        let normals = mesh.vertex_normals();
        let whole = Surface {
            positions: &mesh.positions,
            normals: Some(&normals),
            triangles: &mesh.triangles,
            around: &mesh.triangles,
            subdivisions: None,
            incident: None,
        };
        let landmark = |n: &str| {
            lms.get(n)
                .and_then(|&v| mesh.positions.get(v as usize).copied())
        };
        let pieces = |p: &Plane| section::section_pieces(&whole, p);
        for (name, verts) in &contours {
            let pts: Vec<Vec3> = verts.iter().map(|&v| mesh.positions[v as usize]).collect();
            if pts.is_empty() {
                continue;
            }
            let Some(plane) = axis::girth_plane(name, &pts, &landmark, &pieces) else {
                continue;
            };
            let c = pts.iter().sum::<Vec3>() / pts.len() as Real;
            let r = pts.iter().map(|p| (p - c).norm()).fold(0.0, Real::max) * BAND_RADIUS;
            let near = |v: u32| {
                let p = mesh.positions[v as usize];
                plane.distance(&p).abs() < BAND_SLAB && (p - c).norm() < r + BAND_SLAB
            };
            let band: Vec<[u32; 3]> = mesh
                .triangles
                .iter()
                .filter(|t| t.iter().any(|&v| near(v)))
                .copied()
                .collect();
            bands.insert(name.clone(), Band::new(mesh, &normals, band));
        }
        Ok(Measurer {
            defs,
            triangles: mesh.triangles.clone(),
            landmarks: lms,
            contours,
            bands,
            floor: sparse::floor_vertices(&mesh.positions),
        })
    }
}

impl Measurer {
    /// The definitions, in the order of [`Measurer::measure`]'s values.
    pub fn definitions(&self) -> &[Definition] {
        &self.defs
    }

    /// Measures `positions` (this topology).
    ///
    /// # Performance
    /// O(V + F) for volume plus the contour bands: about 0.3 ms for the 13k-vertex reference.
    pub fn measure(&self, positions: &[Vec3]) -> Measurements {
        self.measure_selected(positions, None)
    }

    /// Measures only the definitions marked in `which` (others are NaN); the mappings'
    /// searches measure only what they compare.
    pub fn measure_selected(&self, positions: &[Vec3], which: Option<&[bool]>) -> Measurements {
        Measurements {
            definitions: self.defs.clone(),
            values: self.values_with(positions, which, None),
        }
    }

    pub(super) fn values_with(
        &self,
        positions: &[Vec3],
        which: Option<&[bool]>,
        floor: Option<&[u32]>,
    ) -> Vec<Real> {
        struct Fixed<'a> {
            m: &'a Measurer,
            p: &'a [Vec3],
        }
        impl Source for Fixed<'_> {
            fn landmark(&self, name: &str) -> Option<Vec3> {
                self.m
                    .landmarks
                    .get(name)
                    .and_then(|&v| self.p.get(v as usize).copied())
            }
            fn contour(&self, name: &str) -> Option<Vec<Vec3>> {
                self.m
                    .contours
                    .get(name)
                    .map(|v| v.iter().map(|&i| self.p[i as usize]).collect())
            }
            fn surface(&self, name: &str, f: &mut dyn FnMut(&Surface)) {
                let Some(b) = self.m.bands.get(name) else {
                    return;
                };
                let positions: Vec<Vec3> = b.vertices.iter().map(|&v| self.p[v as usize]).collect();
                f(&Surface {
                    positions: &positions,
                    normals: None,
                    triangles: &b.triangles,
                    around: &b.around,
                    subdivisions: Some(&b.subdivisions),
                    incident: Some(section::Incidence {
                        offsets: &b.incident_offsets,
                        triangles: &b.incident,
                    }),
                });
            }
        }
        let src = Fixed {
            m: self,
            p: positions,
        };
        evaluate(&self.defs, &src, positions, &self.triangles, which, floor)
    }
}
