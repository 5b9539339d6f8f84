//! Shading normals with a crease angle ("auto smooth"): a corner's normal averages only the
//! faces around its vertex that bend less than the crease angle from its own face, so a
//! cube keeps sharp edges while a body shades smooth.

use crate::geom::{Real, Vec3};
use rayon::prelude::*;
use std::cell::RefCell;
use std::sync::Arc;

/// Below this many elements, work runs on the calling thread: handing a few milliseconds of
/// work to the pool costs more than it saves, most of all on a busy machine.
pub(crate) const PAR_MIN: usize = 50_000;

/// `f` over `0..n`, in parallel when `par`, in order either way.
pub(crate) fn map_range<T: Send>(
    n: usize,
    par: bool,
    f: impl Fn(usize) -> T + Sync + Send,
) -> Vec<T> {
    if par {
        (0..n).into_par_iter().with_min_len(1024).map(f).collect()
    } else {
        (0..n).map(f).collect()
    }
}

/// Meshes whose normals each thread keeps.
const CACHED: usize = 4;
/// Largest total size of the kept normals per thread (bytes).
const CACHE_BYTES: usize = 64 << 20;

thread_local! {
    static CACHE: RefCell<Vec<(u64, Arc<ShadingNormals>)>> = const { RefCell::new(Vec::new()) };
}

/// The shading normals of a mesh, from this thread's cache when the same positions,
/// triangles and crease angle were rendered recently: a preview orbiting one mesh computes
/// them once. The key is a hash of the whole content, so an edited mesh is never served
/// stale normals.
pub(crate) fn shading_normals(
    positions: &[Vec3],
    triangles: &[[u32; 3]],
    crease: Real,
) -> Arc<ShadingNormals> {
    let tri_hash = triangle_hash(positions.len(), triangles);
    let key = content_hash(tri_hash, positions, crease);
    let hit = CACHE.with(|c| {
        let mut c = c.borrow_mut();
        let i = c.iter().position(|(k, _)| *k == key)?;
        let e = c.remove(i);
        let n = e.1.clone();
        c.insert(0, e);
        Some(n)
    });
    if let Some(n) = hit {
        return n;
    }
    let inc = incidence(positions.len(), triangles, tri_hash);
    let n = Arc::new(ShadingNormals::with(positions, triangles, crease, &inc));
    let bytes = n.bytes();
    if bytes <= CACHE_BYTES {
        CACHE.with(|c| {
            let mut c = c.borrow_mut();
            c.insert(0, (key, n.clone()));
            let mut total = 0;
            let keep = c
                .iter()
                .take_while(|(_, e)| {
                    total += e.bytes();
                    total <= CACHE_BYTES
                })
                .count()
                .min(CACHED);
            c.truncate(keep);
        });
    }
    n
}

/// FxHash-style mixing of 64-bit words.
fn mix(h: u64, w: u64) -> u64 {
    const K: u64 = 0x517c_c1b7_2722_0a95;
    (h.rotate_left(5) ^ w).wrapping_mul(K)
}

/// A 64-bit hash of a topology: the vertex count and the triangles.
fn triangle_hash(vertices: usize, triangles: &[[u32; 3]]) -> u64 {
    let mut h = mix(mix(0, vertices as u64), triangles.len() as u64);
    for t in triangles {
        h = mix(h, (t[0] as u64) | ((t[1] as u64) << 32));
        h = mix(h, t[2] as u64);
    }
    h
}

/// A 64-bit hash of the mesh content: its topology's hash, the crease and the bit patterns
/// of the positions; about 0.1 ms for a 13k-vertex body, against 1-2 ms for the normals.
fn content_hash(tri_hash: u64, positions: &[Vec3], crease: Real) -> u64 {
    let mut h = mix(tri_hash, crease.to_bits());
    for p in positions {
        h = mix(mix(mix(h, p.x.to_bits()), p.y.to_bits()), p.z.to_bits());
    }
    h
}

/// The triangles around each vertex and each one's corner there. It depends on the topology
/// only, so a body whose shape changes every frame (a slider move) builds it once.
pub(crate) struct Incidence {
    /// Vertex count it was built for.
    vertices: usize,
    /// Triangles around vertex `v`: `incident[offsets[v]..offsets[v + 1]]`.
    offsets: Vec<u32>,
    incident: Vec<u32>,
    /// Per slot of `incident`, which corner (0..3) of that triangle the vertex is.
    corner: Vec<u8>,
}

impl Incidence {
    pub fn new(vertices: usize, triangles: &[[u32; 3]]) -> Self {
        let n = vertices;
        let valid = |t: &[u32; 3]| t.iter().all(|&i| (i as usize) < n);
        let mut offsets = vec![0u32; n + 1];
        for t in triangles.iter().filter(|t| valid(t)) {
            for &i in t {
                offsets[i as usize + 1] += 1;
            }
        }
        for i in 0..n {
            offsets[i + 1] += offsets[i];
        }
        let mut next = offsets.clone();
        let mut incident = vec![0u32; offsets[n] as usize];
        let mut corner = vec![0u8; offsets[n] as usize];
        for (k, t) in triangles.iter().enumerate() {
            if valid(t) {
                for (j, &i) in t.iter().enumerate() {
                    let slot = &mut next[i as usize];
                    incident[*slot as usize] = k as u32;
                    corner[*slot as usize] = j as u8;
                    *slot += 1;
                }
            }
        }
        Incidence {
            vertices,
            offsets,
            incident,
            corner,
        }
    }

    fn slots(&self, v: usize) -> std::ops::Range<usize> {
        self.offsets[v] as usize..self.offsets[v + 1] as usize
    }
}

/// From this many vertices the per-vertex passes run on all threads: each is about a
/// millisecond for a 13k-vertex body, worth one hand-off to the pool.
const VERTEX_PAR_MIN: usize = 8_000;

thread_local! {
    static TOPOLOGY: RefCell<Option<(u64, Arc<Incidence>)>> = const { RefCell::new(None) };
}

/// The incidence of `triangles` over `vertices` vertices, from this thread's last one when
/// the topology is the same (`tri_hash` from [`triangle_hash`]).
fn incidence(vertices: usize, triangles: &[[u32; 3]], tri_hash: u64) -> Arc<Incidence> {
    let hit = TOPOLOGY.with(|c| {
        c.borrow()
            .as_ref()
            .filter(|(k, i)| *k == tri_hash && i.vertices == vertices)
            .map(|(_, i)| i.clone())
    });
    hit.unwrap_or_else(|| {
        let i = Arc::new(Incidence::new(vertices, triangles));
        TOPOLOGY.with(|c| *c.borrow_mut() = Some((tri_hash, i.clone())));
        i
    })
}

/// Face and vertex normals of a mesh, and its per-corner shading normals.
pub(crate) struct ShadingNormals {
    /// Unit normal per triangle (zero when degenerate or out of range).
    face: Vec<Vec3>,
    /// Every distinct shading normal: the vertex normals (area-weighted), then, for each
    /// vertex two of whose faces bend more than the crease angle, one per triangle around it.
    pool: Vec<Vec3>,
    /// Per triangle, the index into `pool` of each corner's normal.
    corners: Vec<[u32; 3]>,
}

impl ShadingNormals {
    /// The normals of a mesh whose incidence is not cached (tests).
    #[cfg(test)]
    pub fn new(positions: &[Vec3], triangles: &[[u32; 3]], crease: Real) -> Self {
        Self::with(
            positions,
            triangles,
            crease,
            &Incidence::new(positions.len(), triangles),
        )
    }

    /// The normals with the triangles' incidence `inc` (built for `positions.len()`).
    fn with(positions: &[Vec3], triangles: &[[u32; 3]], crease: Real, inc: &Incidence) -> Self {
        let n = positions.len();
        let valid = |t: &[u32; 3]| t.iter().all(|&i| (i as usize) < n);
        let par = n >= VERTEX_PAR_MIN || triangles.len() >= PAR_MIN;
        let weighted: Vec<Vec3> = map_range(triangles.len(), par, |k| {
            let t = &triangles[k];
            if !valid(t) {
                return Vec3::zeros();
            }
            let [a, b, c] = t.map(|i| positions[i as usize]);
            let w = (b - a).cross(&(c - a));
            if w.iter().all(|x| x.is_finite()) {
                w
            } else {
                Vec3::zeros()
            }
        });
        let face: Vec<Vec3> = map_range(weighted.len(), par, |k| {
            weighted[k].try_normalize(0.0).unwrap_or_else(Vec3::zeros)
        });
        let vertex: Vec<Vec3> = map_range(n, par, |v| {
            inc.slots(v)
                .map(|s| weighted[inc.incident[s] as usize])
                .sum::<Vec3>()
                .try_normalize(0.0)
                .unwrap_or_else(Vec3::zeros)
        });
        let cos_crease = crease.cos();
        let cos_half = (crease * 0.5).cos();
        let smooth: Vec<bool> = map_range(n, par, |v| {
            let faces = inc
                .slots(v)
                .map(|s| face[inc.incident[s] as usize])
                .filter(|f| *f != Vec3::zeros());
            // Within half the crease of the vertex normal: any two faces are within the
            // crease. Otherwise test the pairs: smooth when no two faces bend more.
            if faces.clone().all(|f| vertex[v].dot(&f) >= cos_half) {
                return true;
            }
            let slots = inc.slots(v);
            let f = |s: usize| face[inc.incident[s] as usize];
            slots.clone().all(|a| {
                (a + 1..slots.end).all(|b| {
                    let (fa, fb) = (f(a), f(b));
                    fa == Vec3::zeros() || fb == Vec3::zeros() || fa.dot(&fb) >= cos_crease
                })
            })
        });
        // At a creased vertex, each triangle's corner averages the faces around the vertex
        // that bend less than the crease from its own.
        let creased: Vec<usize> = (0..n).filter(|&v| !smooth[v]).collect();
        let (face_r, weighted_r) = (&face, &weighted);
        let corner_normals = |v: usize| {
            let (face, weighted) = (face_r, weighted_r);
            inc.slots(v).map(move |s| {
                let f = face[inc.incident[s] as usize];
                inc.slots(v)
                    .map(|o| inc.incident[o] as usize)
                    .filter(|&o| face[o].dot(&f) >= cos_crease)
                    .map(|o| weighted[o])
                    .sum::<Vec3>()
                    .try_normalize(0.0)
                    .unwrap_or(f)
            })
        };
        let mut pool = vertex;
        if par {
            let extra: Vec<Vec3> = creased
                .par_iter()
                .with_min_len(256)
                .flat_map_iter(|&v| corner_normals(v))
                .collect();
            pool.extend(extra);
        } else {
            for &v in &creased {
                pool.extend(corner_normals(v));
            }
        }
        let mut corners: Vec<[u32; 3]> = triangles
            .iter()
            .map(|t| t.map(|v| if (v as usize) < n { v } else { 0 }))
            .collect();
        let mut next = n as u32;
        for &v in &creased {
            for s in inc.slots(v) {
                corners[inc.incident[s] as usize][inc.corner[s] as usize] = next;
                next += 1;
            }
        }
        ShadingNormals {
            face,
            pool,
            corners,
        }
    }

    /// Every shading normal (index with [`ShadingNormals::corners`]).
    pub fn pool(&self) -> &[Vec3] {
        &self.pool
    }

    /// The `pool` indices of triangle `t`'s corner normals.
    #[inline]
    pub fn corners(&self, t: usize) -> [u32; 3] {
        self.corners[t]
    }

    /// Heap size in bytes.
    fn bytes(&self) -> usize {
        (self.face.len() + self.pool.len()) * std::mem::size_of::<Vec3>() + self.corners.len() * 12
    }

    /// The unit normal of triangle `t`.
    pub fn face(&self, t: usize) -> Vec3 {
        self.face[t]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cache_serves_equal_content_and_never_stale_normals() {
        let c = cube();
        let a = shading_normals(&c.positions, &c.triangles, 0.7);
        let b = shading_normals(&c.positions, &c.triangles, 0.7);
        assert!(Arc::ptr_eq(&a, &b));
        let mut moved = c.positions.clone();
        moved[6].x += 0.5;
        let m = shading_normals(&moved, &c.triangles, 0.7);
        assert!(!Arc::ptr_eq(&a, &m));
        assert!(!Arc::ptr_eq(
            &a,
            &shading_normals(&c.positions, &c.triangles, 0.8)
        ));
    }
    use crate::mesh::fixtures::cube;
    use approx::assert_relative_eq;

    #[test]
    fn a_cube_keeps_its_faces_and_a_gentle_fold_smooths() {
        let c = cube();
        let n = ShadingNormals::new(&c.positions, &c.triangles, 40f64.to_radians());
        for t in 0..c.triangles.len() {
            for k in n.corners(t) {
                assert_relative_eq!(n.pool()[k as usize], n.face(t), epsilon = 1e-12);
            }
        }
        // Two triangles folded by 20°: the shared corners average both faces.
        let a = 10f64.to_radians();
        let pos = vec![
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(-a.cos(), 0.5, a.sin()),
            Vec3::new(a.cos(), 0.5, a.sin()),
        ];
        let tris = [[0, 1, 2], [1, 0, 3]];
        let n = ShadingNormals::new(&pos, &tris, 40f64.to_radians());
        let shared = n.pool()[n.corners(0)[0] as usize];
        assert_relative_eq!(shared, n.pool()[n.corners(1)[1] as usize], epsilon = 1e-12);
        assert!(shared.dot(&n.face(0)) < 0.9999);
    }
}
