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
    let key = content_hash(positions, triangles, crease);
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
    let n = Arc::new(ShadingNormals::new(positions, triangles, crease));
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

/// A 64-bit hash of the mesh content (FxHash-style mixing of the bit patterns); about
/// 0.1 ms for a 13k-vertex body, against 1-2 ms for the normals.
fn content_hash(positions: &[Vec3], triangles: &[[u32; 3]], crease: Real) -> u64 {
    const K: u64 = 0x517c_c1b7_2722_0a95;
    let mix = |h: u64, w: u64| (h.rotate_left(5) ^ w).wrapping_mul(K);
    let mut h = mix(mix(0, positions.len() as u64), triangles.len() as u64);
    h = mix(h, crease.to_bits());
    for p in positions {
        h = mix(mix(mix(h, p.x.to_bits()), p.y.to_bits()), p.z.to_bits());
    }
    for t in triangles {
        h = mix(h, (t[0] as u64) | ((t[1] as u64) << 32));
        h = mix(h, t[2] as u64);
    }
    h
}

/// Face and vertex normals of a mesh, and what is needed for per-corner normals.
pub(crate) struct ShadingNormals {
    /// Unit normal per triangle (zero when degenerate or out of range).
    face: Vec<Vec3>,
    /// Area-weighted (unnormalized) normal per triangle.
    weighted: Vec<Vec3>,
    /// Area-weighted unit normal per vertex.
    vertex: Vec<Vec3>,
    /// Vertices no two of whose faces bend more than the crease angle: every corner there
    /// averages all the faces, which is `vertex`.
    smooth: Vec<bool>,
    /// Triangles around each vertex (compressed rows), for the vertices that are not smooth.
    offsets: Vec<u32>,
    incident: Vec<u32>,
    cos_crease: Real,
    /// Every distinct shading normal: the vertex normals, then one per corner at a vertex
    /// that is not smooth.
    pool: Vec<Vec3>,
    /// Per triangle, the index into `pool` of each corner's normal.
    corners: Vec<[u32; 3]>,
}

impl ShadingNormals {
    pub fn new(positions: &[Vec3], triangles: &[[u32; 3]], crease: Real) -> Self {
        let n = positions.len();
        let valid = |t: &[u32; 3]| t.iter().all(|&i| (i as usize) < n);
        let par = triangles.len() >= PAR_MIN;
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
        let mut vertex = vec![Vec3::zeros(); n];
        let mut offsets = vec![0u32; n + 1];
        for (t, w) in triangles.iter().zip(&weighted) {
            if valid(t) {
                for &i in t {
                    vertex[i as usize] += w;
                    offsets[i as usize + 1] += 1;
                }
            }
        }
        for i in 0..n {
            offsets[i + 1] += offsets[i];
        }
        let mut next = offsets.clone();
        let mut incident = vec![0u32; offsets[n] as usize];
        for (k, t) in triangles.iter().enumerate() {
            if valid(t) {
                for &i in t {
                    let slot = &mut next[i as usize];
                    incident[*slot as usize] = k as u32;
                    *slot += 1;
                }
            }
        }
        for v in &mut vertex {
            *v = v.try_normalize(0.0).unwrap_or_else(Vec3::zeros);
        }
        let cos_crease = crease.cos();
        let cos_half = (crease * 0.5).cos();
        let smooth: Vec<bool> = map_range(n, par, |v| {
            let faces = incident[offsets[v] as usize..offsets[v + 1] as usize]
                .iter()
                .map(|&t| face[t as usize])
                .filter(|f| *f != Vec3::zeros());
            // Within half the crease of the vertex normal: any two faces are within the
            // crease. Otherwise test the pairs: smooth when no two faces bend more.
            if faces.clone().all(|f| vertex[v].dot(&f) >= cos_half) {
                return true;
            }
            let all: Vec<Vec3>;
            let mut few = [Vec3::zeros(); 12];
            let fs: &[Vec3] = if offsets[v + 1] - offsets[v] <= 12 {
                let mut k = 0;
                for f in faces {
                    few[k] = f;
                    k += 1;
                }
                &few[..k]
            } else {
                all = faces.collect();
                &all
            };
            fs.iter()
                .enumerate()
                .all(|(i, a)| fs[i + 1..].iter().all(|b| a.dot(b) >= cos_crease))
        });
        let mut sn = ShadingNormals {
            face,
            weighted,
            vertex,
            smooth,
            offsets,
            incident,
            cos_crease,
            pool: Vec::new(),
            corners: Vec::new(),
        };
        // Corner normals at creased vertices, computed once here so a frame only looks
        // them up.
        let creased_of = |t: usize| {
            let sn = &sn;
            let tri = triangles[t];
            (0..3u8).filter_map(move |j| {
                let v = tri[j as usize] as usize;
                (v < n && !sn.smooth[v]).then(|| (t as u32, j, sn.corner(t, v)))
            })
        };
        let creased: Vec<(u32, u8, Vec3)> = if par {
            (0..triangles.len())
                .into_par_iter()
                .with_min_len(2048)
                .flat_map_iter(creased_of)
                .collect()
        } else {
            (0..triangles.len()).flat_map(creased_of).collect()
        };
        let mut corners: Vec<[u32; 3]> = triangles
            .iter()
            .map(|t| t.map(|v| if (v as usize) < n { v } else { 0 }))
            .collect();
        let mut pool = sn.vertex.clone();
        for (t, j, nrm) in creased {
            corners[t as usize][j as usize] = pool.len() as u32;
            pool.push(nrm);
        }
        sn.pool = pool;
        sn.corners = corners;
        sn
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
        (self.face.len() + self.weighted.len() + self.vertex.len()) * std::mem::size_of::<Vec3>()
            + self.smooth.len()
            + (self.offsets.len() + self.incident.len()) * 4
            + self.pool.len() * std::mem::size_of::<Vec3>()
            + self.corners.len() * 12
    }

    /// The unit normal of triangle `t`.
    pub fn face(&self, t: usize) -> Vec3 {
        self.face[t]
    }

    /// The shading normal of vertex `v` in triangle `t`.
    fn corner(&self, t: usize, v: usize) -> Vec3 {
        let f = self.face[t];
        if self.smooth[v] {
            return self.vertex[v];
        }
        let mut acc = Vec3::zeros();
        for &o in &self.incident[self.offsets[v] as usize..self.offsets[v + 1] as usize] {
            if self.face[o as usize].dot(&f) >= self.cos_crease {
                acc += self.weighted[o as usize];
            }
        }
        acc.try_normalize(0.0).unwrap_or(f)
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
