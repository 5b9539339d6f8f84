//! From world triangles to screen triangles: projection, near-plane clipping, two-sided
//! Lambert shading with a key and a fill light, and the wireframe edge flags.

use super::camera::{Basis, Camera, Projection};
use super::normals::{PAR_MIN, ShadingNormals, map_range};
use super::raster::{ceil_i, floor_i};
use crate::geom::{Real, Vec3};
use rayon::prelude::*;

/// A triangle ready for the rasterizer: screen position and depth key per corner, colour per
/// corner, and which edges are drawn as wire.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Tri {
    /// `[x, y, key]` per corner; x right and y down in (supersampled) pixels; the key is
    /// larger for nearer points and linear in screen space (1/depth or -depth).
    pub v: [[f32; 3]; 3],
    /// RGB per corner.
    pub c: [[u8; 3]; 3],
    /// Bit `i` set: the edge from corner `i` to corner `i + 1` is a wireframe edge.
    pub wire: u8,
    /// The texture the colour is multiplied by (index + 1 into the frame's textures; 0: none).
    pub tex: u16,
    /// Texture coordinates per corner (when `tex` is not 0).
    pub uv: [[f32; 2]; 3],
}

/// Maps world points to the screen of a `width` x `height` image.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Projector {
    pub basis: Basis,
    pub perspective: bool,
    /// Pixels per unit of x/depth (perspective) or per metre (orthographic).
    pub scale: Real,
    pub half_w: Real,
    pub half_h: Real,
    pub near: Real,
}

/// A point in camera coordinates: right, up, depth along the view direction.
pub(crate) type ViewPoint = [Real; 3];

impl Projector {
    pub fn new(camera: &Camera, width: u32, height: u32) -> Self {
        let half_h = height as Real * 0.5;
        let (perspective, scale) = match camera.projection {
            Projection::Perspective { fov_y } => (true, half_h / (fov_y * 0.5).tan()),
            Projection::Orthographic { height: h } => (false, height as Real / h.max(1e-12)),
        };
        Projector {
            basis: camera.basis(),
            perspective,
            scale,
            half_w: width as Real * 0.5,
            half_h,
            near: camera.near.max(1e-9),
        }
    }

    #[inline]
    pub fn view_point(&self, p: &Vec3) -> ViewPoint {
        let q = p - self.basis.eye;
        [
            q.dot(&self.basis.right),
            q.dot(&self.basis.up),
            q.dot(&self.basis.forward),
        ]
    }

    /// Screen position and key of a camera-space point in front of the near plane.
    #[inline]
    pub fn screen(&self, v: &ViewPoint) -> [f32; 3] {
        if self.perspective {
            let k = self.scale / v[2];
            [
                (self.half_w + v[0] * k) as f32,
                (self.half_h - v[1] * k) as f32,
                (1.0 / v[2]) as f32,
            ]
        } else {
            [
                (self.half_w + v[0] * self.scale) as f32,
                (self.half_h - v[1] * self.scale) as f32,
                (-v[2]) as f32,
            ]
        }
    }

    /// The screen position and key of a world point, or `None` behind the near plane.
    pub fn project(&self, p: &Vec3) -> Option<[f32; 3]> {
        let v = self.view_point(p);
        (v[2] >= self.near).then(|| self.screen(&v))
    }

    /// The depth (metres from the eye along the view direction) of a key.
    pub fn depth_of_key(&self, key: f32) -> Real {
        if self.perspective {
            1.0 / key as Real
        } else {
            -key as Real
        }
    }
}

/// The lights, fixed to the camera so every view is lit the same way.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Lights {
    key: Vec3,
    fill: Vec3,
}

const AMBIENT: f32 = 0.2;
const KEY: f32 = 0.72;
const FILL: f32 = 0.28;

impl Lights {
    pub fn new(b: &Basis) -> Self {
        let toward_viewer = -b.forward;
        let dir =
            |x: Real, y: Real, z: Real| (b.right * x + b.up * y + toward_viewer * z).normalize();
        Lights {
            key: dir(-0.45, 0.65, 0.62),
            fill: dir(0.75, -0.05, 0.45),
        }
    }

    #[inline]
    fn intensity(&self, n: &Vec3) -> f32 {
        let k = n.dot(&self.key).max(0.0) as f32;
        let f = n.dot(&self.fill).max(0.0) as f32;
        AMBIENT + KEY * k + FILL * f
    }
}

/// One shaded mesh to set up.
pub(crate) struct LitMesh<'a> {
    pub positions: &'a [Vec3],
    pub normals: &'a ShadingNormals,
    pub triangles: &'a [[u32; 3]],
    /// Wire flags per triangle (all zero when no wireframe).
    pub wire: &'a [u8],
    pub color: [f32; 3],
    pub cull: bool,
    /// Per triangle, the texture it shows (index + 1 into the frame's textures, 0: none),
    /// its corners' UVs, and per texture the colour it is multiplied by; empty: untextured.
    pub tex: &'a [u16],
    pub uvs: &'a [[[f32; 2]; 3]],
    pub tex_colors: &'a [[f32; 3]],
}

/// Unlit triangles with per-vertex colours (floor, shadow, ground line).
pub(crate) struct Flat<'a> {
    pub positions: &'a [Vec3],
    pub colors: &'a [[f32; 3]],
    pub triangles: &'a [[u32; 3]],
}

/// A corner in camera space with its colour and whether the edge to the next corner is wire.
#[derive(Debug, Clone, Copy)]
struct Corner {
    v: ViewPoint,
    c: [f32; 3],
    wire: bool,
    uv: [f32; 2],
}

/// A triangle's texture (index + 1, 0: none) and corner UVs.
type TexCorners = (u16, [[f32; 2]; 3]);
const NO_TEX: TexCorners = (0, [[0.0; 2]; 3]);

/// Camera-space and screen positions of every vertex; the screen position is NaN for a
/// vertex behind the near plane (its triangles go through clipping).
fn project_vertices(positions: &[Vec3], proj: &Projector) -> Vec<(ViewPoint, [f32; 3])> {
    map_range(positions.len(), positions.len() >= PAR_MIN, |i| {
        let v = proj.view_point(&positions[i]);
        let ok = v[2] >= proj.near && v.iter().all(|x| x.is_finite());
        (v, if ok { proj.screen(&v) } else { [f32::NAN; 3] })
    })
}

/// A triangle of projected vertices: into its `slot` when all three are in front of the
/// near plane, through [`emit`]'s clipping into `extra` otherwise (the slot stays empty).
#[inline]
fn place(
    pv: &[(ViewPoint, [f32; 3]); 3],
    c: [[f32; 3]; 3],
    wire: u8,
    (tex, uv): TexCorners,
    proj: &Projector,
    slot: &mut Tri,
    extra: &mut Vec<Tri>,
) {
    if pv.iter().all(|(_, s)| !s[0].is_nan()) {
        // No pixel centre inside the box: nothing to draw (most triangles of a dense
        // mesh in a small image).
        let xs = [pv[0].1[0], pv[1].1[0], pv[2].1[0]];
        let ys = [pv[0].1[1], pv[1].1[1], pv[2].1[1]];
        let (x0, x1) = (xs[0].min(xs[1]).min(xs[2]), xs[0].max(xs[1]).max(xs[2]));
        let (y0, y1) = (ys[0].min(ys[1]).min(ys[2]), ys[0].max(ys[1]).max(ys[2]));
        if ceil_i(x0 - 0.5) > floor_i(x1 - 0.5) || ceil_i(y0 - 0.5) > floor_i(y1 - 0.5) {
            return;
        }
        *slot = Tri {
            v: pv.map(|(_, s)| s),
            c: c.map(pack),
            wire,
            tex,
            uv,
        };
    } else {
        let corners = [0, 1, 2].map(|j| Corner {
            v: pv[j].0,
            c: c[j],
            wire: wire & (1 << j) != 0,
            uv: uv[j],
        });
        emit(&corners, tex, proj, extra);
    }
}

const CHUNK: usize = 2048;

impl Tri {
    /// A triangle the rasterizer skips (its corners are NaN).
    pub const EMPTY: Tri = Tri {
        v: [[f32::NAN; 3]; 3],
        c: [[0; 3]; 3],
        wire: 0,
        tex: 0,
        uv: [[0.0; 2]; 3],
    };
}

#[inline]
fn pack(c: [f32; 3]) -> [u8; 3] {
    // Float-to-int `as` saturates (and maps NaN to 0): no clamp needed.
    c.map(|x| (x + 0.5) as u8)
}

/// Runs `f(triangle index, triangle, slot, extra)` over `triangles`: for many, in parallel
/// chunks writing one slot per triangle at the end of `out` (no copying of the results),
/// then the triangles that clipping produced; for few, on this thread, keeping only the
/// triangles drawn.
fn fill<F>(triangles: &[[u32; 3]], out: &mut Vec<Tri>, f: F)
where
    F: Fn(usize, &[u32; 3], &mut Tri, &mut Vec<Tri>) + Sync,
{
    if triangles.len() < PAR_MIN {
        // On this thread: push only what is drawn, so binning never sees empty slots.
        for (i, t) in triangles.iter().enumerate() {
            let mut slot = Tri::EMPTY;
            f(i, t, &mut slot, out);
            if !slot.v[0][0].is_nan() {
                out.push(slot);
            }
        }
        return;
    }
    let start = out.len();
    out.resize(start + triangles.len(), Tri::EMPTY);
    let extra: Vec<Vec<Tri>> = out[start..]
        .par_chunks_mut(CHUNK)
        .zip(triangles.par_chunks(CHUNK))
        .enumerate()
        .map(|(chunk, (slots, ts))| {
            let mut extra = Vec::new();
            for (k, (slot, t)) in slots.iter_mut().zip(ts).enumerate() {
                f(chunk * CHUNK + k, t, slot, &mut extra);
            }
            extra
        })
        .collect();
    for e in extra {
        out.extend(e);
    }
}

/// Sets up every triangle of `mesh` (in parallel for large meshes), appending to `out`.
pub(crate) fn lit(mesh: &LitMesh, proj: &Projector, lights: &Lights, out: &mut Vec<Tri>) {
    let n = mesh.positions.len();
    let pv = project_vertices(mesh.positions, proj);
    // Each distinct shading normal is lit once per frame, for either side.
    let pool = mesh.normals.pool();
    let shade: Vec<[f32; 2]> = map_range(pool.len(), pool.len() >= PAR_MIN, |k| {
        [lights.intensity(&pool[k]), lights.intensity(&-pool[k])]
    });
    fill(mesh.triangles, out, |i, t, slot, extra| {
        let [a, b, c] = t.map(|x| x as usize);
        if a >= n || b >= n || c >= n {
            return;
        }
        let fnorm = mesh.normals.face(i);
        if fnorm == Vec3::zeros() {
            return;
        }
        // Facing is decided in world space; the screen winding can flip under near-plane
        // clipping, this cannot.
        let to_eye = if proj.perspective {
            proj.basis.eye - mesh.positions[a]
        } else {
            -proj.basis.forward
        };
        let front = fnorm.dot(&to_eye) >= 0.0;
        if mesh.cull && !front {
            return;
        }
        let side = usize::from(!front);
        let tex = mesh.tex.get(i).copied().unwrap_or(0);
        // A textured triangle is lit in its material's colour; the texture multiplies it
        // per pixel.
        let base = match tex {
            0 => mesh.color,
            k => mesh.tex_colors[k as usize - 1],
        };
        let cols = mesh.normals.corners(i).map(|k| {
            let s = shade[k as usize][side];
            base.map(|x| x * s)
        });
        let wire = mesh.wire.get(i).copied().unwrap_or(0);
        let uv = match tex {
            0 => NO_TEX,
            k => (k, mesh.uvs[i]),
        };
        place(&[pv[a], pv[b], pv[c]], cols, wire, uv, proj, slot, extra);
    });
}

/// Sets up unlit triangles (in parallel for many), appending to `out`.
pub(crate) fn flat(mesh: &Flat, proj: &Projector, out: &mut Vec<Tri>) {
    let n = mesh.positions.len().min(mesh.colors.len());
    let pv = project_vertices(&mesh.positions[..n], proj);
    fill(mesh.triangles, out, |_, t, slot, extra| {
        let [a, b, c] = t.map(|x| x as usize);
        if a >= n || b >= n || c >= n {
            return;
        }
        let cols = [mesh.colors[a], mesh.colors[b], mesh.colors[c]];
        place(&[pv[a], pv[b], pv[c]], cols, 0, NO_TEX, proj, slot, extra);
    });
}

/// Clips a camera-space triangle against the near plane and emits its screen triangles.
fn emit(corners: &[Corner; 3], tex: u16, proj: &Projector, out: &mut Vec<Tri>) {
    let near = proj.near;
    let inside = corners.iter().filter(|c| c.v[2] >= near).count();
    if inside == 0 || corners.iter().any(|c| !c.v.iter().all(|x| x.is_finite())) {
        return;
    }
    if inside == 3 {
        out.push(Tri {
            v: corners.map(|c| proj.screen(&c.v)),
            c: corners.map(|c| pack(c.c)),
            wire: corners
                .iter()
                .enumerate()
                .fold(0, |w, (j, c)| w | ((c.wire as u8) << j)),
            tex,
            uv: corners.map(|c| c.uv),
        });
        return;
    }
    // Sutherland-Hodgman against depth = near: at most 4 corners come out.
    let mut poly: Vec<Corner> = Vec::with_capacity(4);
    for j in 0..3 {
        let (a, b) = (corners[j], corners[(j + 1) % 3]);
        let (ia, ib) = (a.v[2] >= near, b.v[2] >= near);
        if ia {
            poly.push(a);
        }
        if ia != ib {
            let t = (near - a.v[2]) / (b.v[2] - a.v[2]);
            let lerp = |x: Real, y: Real| x + (y - x) * t;
            // Leaving the visible side, the next edge runs along the near plane and is no
            // mesh edge; entering it, the rest of the original edge follows.
            poly.push(Corner {
                v: [lerp(a.v[0], b.v[0]), lerp(a.v[1], b.v[1]), near],
                c: [0, 1, 2].map(|k| a.c[k] + (b.c[k] - a.c[k]) * t as f32),
                wire: a.wire && !ia,
                uv: [0, 1].map(|k| a.uv[k] + (b.uv[k] - a.uv[k]) * t as f32),
            });
        }
    }
    // Fan over the clipped polygon: of triangle (P0, Pk, Pk+1) only Pk-Pk+1 is always a
    // polygon edge; P0-Pk is one for the first triangle, Pk+1-P0 for the last.
    for k in 1..poly.len().saturating_sub(1) {
        let (a, b, c) = (poly[0], poly[k], poly[k + 1]);
        let wa = if k == 1 { a.wire } else { false };
        let wc = if k + 1 == poly.len() - 1 {
            c.wire
        } else {
            false
        };
        out.push(Tri {
            v: [a, b, c].map(|x| proj.screen(&x.v)),
            c: [pack(a.c), pack(b.c), pack(c.c)],
            wire: (wa as u8) | ((b.wire as u8) << 1) | ((wc as u8) << 2),
            tex,
            uv: [a.uv, b.uv, c.uv],
        });
    }
}

/// Wire flags per triangle: every triangle edge, or, for a mesh that kept its polygons (fan
/// triangulated in order), only the polygon edges, so quads show as quads.
pub(crate) fn wire_flags(mesh: &crate::mesh::Mesh) -> Vec<u8> {
    let Some(polys) = &mesh.polygons else {
        return vec![0b111; mesh.triangles.len()];
    };
    let mut flags = Vec::with_capacity(mesh.triangles.len());
    for f in polys.iter() {
        let n = f.len();
        for k in 1..n.saturating_sub(1) {
            // Triangle [f0, fk, fk+1]: edge f0-fk is a polygon edge only for the first
            // triangle, fk-fk+1 always, fk+1-f0 only for the last.
            let first = (k == 1) as u8;
            let last = ((k + 1 == n - 1) as u8) << 2;
            flags.push(first | 0b010 | last);
        }
    }
    if flags.len() != mesh.triangles.len() {
        // Triangles not derived from the polygons: draw every edge.
        return vec![0b111; mesh.triangles.len()];
    }
    flags
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::fixtures::cube;

    fn cam() -> Camera {
        Camera::orbit(Vec3::zeros(), 0.0, 0.0, 2.0)
    }

    #[test]
    fn projection_centres_the_target_and_orders_depth() {
        let p = Projector::new(&cam(), 200, 100);
        let c = p.project(&Vec3::zeros()).unwrap();
        assert!((c[0] - 100.0).abs() < 1e-4 && (c[1] - 50.0).abs() < 1e-4);
        let near = p.project(&Vec3::new(0.0, 0.0, 0.5)).unwrap();
        assert!(near[2] > c[2], "nearer points have larger keys");
        let up = p.project(&Vec3::new(0.0, 0.3, 0.0)).unwrap();
        assert!(up[1] < c[1], "screen y grows downwards");
        assert!(p.project(&Vec3::new(0.0, 0.0, 5.0)).is_none());
        assert!((p.depth_of_key(c[2]) - 2.0).abs() < 1e-6);
    }

    #[test]
    fn near_plane_cuts_a_triangle_into_visible_pieces() {
        let mut c = cam();
        c.near = 1.0;
        let p = Projector::new(&c, 100, 100);
        let l = Lights::new(&p.basis);
        // One corner behind the eye: two triangles remain, all in front of the near plane.
        let pos = [
            Vec3::new(-0.5, -0.5, 0.0),
            Vec3::new(0.5, -0.5, 0.0),
            Vec3::new(0.0, 0.5, 3.0),
        ];
        let normals = ShadingNormals::new(&pos, &[[0, 1, 2]], 0.7);
        let m = LitMesh {
            positions: &pos,
            normals: &normals,
            triangles: &[[0, 1, 2]],
            wire: &[0b111],
            color: [200.0; 3],
            cull: false,
            tex: &[],
            uvs: &[],
            tex_colors: &[],
        };
        let mut out = Vec::new();
        lit(&m, &p, &l, &mut out);
        out.retain(|t| !t.v[0][0].is_nan());
        assert_eq!(out.len(), 2);
        for t in &out {
            for v in &t.v {
                assert!(p.depth_of_key(v[2]) >= 1.0 - 1e-6);
            }
        }
        // The cut edge along the near plane is not wire; the original edges still are.
        let wires: u32 = out.iter().map(|t| t.wire.count_ones()).sum();
        assert_eq!(wires, 3);
    }

    #[test]
    fn cube_quads_give_two_wire_edges_per_triangle() {
        let f = wire_flags(&cube());
        assert_eq!(f.len(), 12);
        assert!(f.iter().all(|w| w.count_ones() == 2));
        let tri = crate::mesh::fixtures::tetra();
        assert!(wire_flags(&tri).iter().all(|&w| w == 0b111));
    }

    #[test]
    fn back_faces_are_lit_from_their_visible_side() {
        let p = Projector::new(&cam(), 100, 100);
        let l = Lights::new(&p.basis);
        let pos = [
            Vec3::new(-0.5, -0.5, 0.0),
            Vec3::new(0.5, -0.5, 0.0),
            Vec3::new(0.0, 0.5, 0.0),
        ];
        let shade = |tris: &[[u32; 3]], cull: bool| {
            let normals = ShadingNormals::new(&pos, tris, 0.7);
            let m = LitMesh {
                positions: &pos,
                normals: &normals,
                triangles: tris,
                wire: &[],
                color: [200.0; 3],
                cull,
                tex: &[],
                uvs: &[],
                tex_colors: &[],
            };
            let mut out = Vec::new();
            lit(&m, &p, &l, &mut out);
            out.retain(|t| !t.v[0][0].is_nan());
            out
        };
        let front = shade(&[[0, 1, 2]], false);
        let back = shade(&[[0, 2, 1]], false);
        assert_eq!(front.len(), 1);
        assert_eq!(back.len(), 1);
        assert_eq!(front[0].c[0][0], back[0].c[0][0]);
        assert!(front[0].c[0][0] as f32 > 200.0 * AMBIENT + 1.0);
        assert!(shade(&[[0, 2, 1]], true).is_empty());
    }
}
