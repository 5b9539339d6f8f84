//! The example's surface as the detector sees it: the largest connected piece of the mesh,
//! turned so the body faces +Z, with its edge graph, vertex areas and a ray/closest-point tree.

use crate::bvh::Bvh;
use crate::error::{Error, Result};
use crate::geom::{Mat3, Real, Vec3};
use crate::mesh::Mesh;

/// Smallest height of a body the detector follows, as a fraction of its largest horizontal
/// extent (a T-pose's arm span is about its height).
const MIN_UPRIGHT: Real = 0.25;

/// A mesh prepared for detection.
#[derive(Debug, Clone)]
pub struct Surface {
    /// Vertex positions in the detector's frame (see [`Surface::to_world`]).
    pub positions: Vec<Vec3>,
    /// Triangles of the largest connected component (indices into `positions`).
    pub triangles: Vec<[u32; 3]>,
    /// Compressed-row neighbour lists: neighbours of `v` are
    /// `neighbors[offsets[v]..offsets[v + 1]]`, with edge lengths in `lengths`.
    pub offsets: Vec<u32>,
    /// Neighbour vertex indices.
    pub neighbors: Vec<u32>,
    /// Edge lengths parallel to `neighbors`.
    pub lengths: Vec<Real>,
    /// A third of the area of the triangles around each vertex (0 outside the component).
    pub areas: Vec<Real>,
    /// Closest-point and ray tree over `triangles` in the detector's frame.
    pub bvh: Bvh,
    /// World = `rotation * detector`: the turn about +Y that made the body face +Z.
    pub rotation: Mat3,
    /// Lowest and highest vertex height.
    pub y_range: [Real; 2],
}

impl Surface {
    /// Prepares `mesh` (world frame, +Y up). The rotation is the identity until
    /// [`Surface::turned`] is called with the body's front.
    ///
    /// # Errors
    /// [`Error::Invalid`] when the mesh has no triangles or non-finite positions, or its
    /// largest piece is too small to be a body.
    pub fn new(mesh: &Mesh) -> Result<Surface> {
        if mesh.triangles.is_empty() {
            return Err(Error::invalid(
                "automatic landmarks",
                "the mesh has no triangles",
                "give a closed humanoid mesh (OBJ or GLB)",
            ));
        }
        if let Some(i) = mesh
            .positions
            .iter()
            .position(|p| !p.iter().all(|x| x.is_finite()))
        {
            return Err(Error::invalid(
                format!("automatic landmarks, vertex {i}"),
                "the vertex has a non-finite coordinate",
                "fix or remove the vertex (`populace inspect` validates meshes)",
            ));
        }
        let n = mesh.positions.len();
        if let Some(t) = mesh
            .triangles
            .iter()
            .find(|t| t.iter().any(|&i| i as usize >= n))
        {
            return Err(Error::invalid(
                "automatic landmarks",
                format!("triangle {t:?} refers past the mesh's {n} vertices"),
                "validate the mesh first (`populace inspect` lists bad faces)",
            ));
        }
        // The body is the largest piece (by vertex count); loose eyes, teeth or props are not.
        let (label, count) = mesh.connected_components();
        let mut size = vec![0usize; count];
        for t in &mesh.triangles {
            size[label[t[0] as usize] as usize] += 1;
        }
        let body = (0..count).max_by_key(|&c| size[c]).unwrap_or(0) as u32;
        let triangles: Vec<[u32; 3]> = mesh
            .triangles
            .iter()
            .filter(|t| label[t[0] as usize] == body)
            .copied()
            .collect();
        if triangles.len() < 100 {
            return Err(Error::invalid(
                "automatic landmarks",
                format!(
                    "the largest connected piece of the mesh has only {} triangles",
                    triangles.len()
                ),
                "give a humanoid body mesh (at least a few hundred triangles)",
            ));
        }
        let positions = mesh.positions.clone();
        let mut nb: Vec<Vec<u32>> = vec![Vec::new(); n];
        let mut areas = vec![0.0; n];
        for t in &triangles {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                nb[a as usize].push(b);
                nb[b as usize].push(a);
            }
            let [a, b, c] = t.map(|i| positions[i as usize]);
            let area = (b - a).cross(&(c - a)).norm() / 6.0;
            for &i in t {
                areas[i as usize] += area;
            }
        }
        let mut offsets = Vec::with_capacity(n + 1);
        let mut neighbors = Vec::new();
        offsets.push(0u32);
        for list in &mut nb {
            list.sort_unstable();
            list.dedup();
            neighbors.extend_from_slice(list);
            offsets.push(neighbors.len() as u32);
        }
        let mut s = Surface {
            positions,
            triangles,
            offsets,
            neighbors,
            lengths: Vec::new(),
            areas,
            bvh: Bvh::new(&[Vec3::zeros(); 3], &[[0, 1, 2]])?,
            rotation: Mat3::identity(),
            y_range: [0.0, 0.0],
        };
        s.refresh()?;
        s.check_upright()?;
        Ok(s)
    }

    /// Refuses a flat or degenerate mesh, or one that does not stand along +Y, before the
    /// detector steps along it in fractions of its height (a height of 0 would make every
    /// step 0).
    fn check_upright(&self) -> Result<()> {
        let b = self.bvh.bounds();
        let size = b.max - b.min;
        let (h, across) = (size.y, size.x.max(size.z));
        let hint = "give a humanoid body standing along +Y (a model exported Z-up must be turned first, e.g. re-export it with +Y up)";
        if !(h.is_finite() && h > 1e-9 * across.max(1e-300)) {
            return Err(Error::invalid(
                "automatic landmarks",
                format!(
                    "the mesh is flat: its height along +Y is {h} (it spans {:.3} x {:.3} across)",
                    size.x, size.z
                ),
                hint,
            ));
        }
        if h < MIN_UPRIGHT * across {
            return Err(Error::invalid(
                "automatic landmarks",
                format!(
                    "the mesh is {h:.3} high along +Y but {across:.3} across: it does not stand along +Y"
                ),
                hint,
            ));
        }
        Ok(())
    }

    /// Recomputes edge lengths, the tree and the height range after positions changed.
    fn refresh(&mut self) -> Result<()> {
        let mut lengths = Vec::with_capacity(self.neighbors.len());
        for v in 0..self.positions.len() {
            for &u in self.neighbors_of(v) {
                lengths.push((self.positions[u as usize] - self.positions[v]).norm());
            }
        }
        self.lengths = lengths;
        self.bvh = Bvh::new(&self.positions, &self.triangles)?;
        let b = self.bvh.bounds();
        self.y_range = [b.min.y, b.max.y];
        Ok(())
    }

    /// The same surface turned about +Y so that `front` (horizontal, world frame) becomes +Z.
    ///
    /// # Errors
    /// As [`Bvh::new`] (cannot happen for a surface that was built once).
    pub fn turned(mut self, front: &Vec3) -> Result<Surface> {
        let f = Vec3::new(front.x, 0.0, front.z)
            .try_normalize(1e-12)
            .unwrap_or(Vec3::z());
        // Columns: where the detector's X (left), Y and Z (front) point in the world.
        let left = Vec3::y().cross(&f);
        let world_from_new = Mat3::from_columns(&[left, Vec3::y(), f]);
        // Positions are in the old frame (world = old * p); the new frame has world = new * q.
        let to_new = world_from_new.transpose() * self.rotation;
        for p in &mut self.positions {
            *p = to_new * *p;
        }
        self.rotation = world_from_new;
        self.refresh()?;
        Ok(self)
    }

    /// A point of the detector's frame in the mesh's own frame.
    pub fn to_world(&self, p: &Vec3) -> Vec3 {
        self.rotation * p
    }

    /// Neighbours of vertex `v`.
    pub fn neighbors_of(&self, v: usize) -> &[u32] {
        &self.neighbors[self.offsets[v] as usize..self.offsets[v + 1] as usize]
    }

    /// Body height (extent along +Y).
    pub fn height(&self) -> Real {
        self.y_range[1] - self.y_range[0]
    }

    /// True when vertex `v` belongs to the body (has triangles).
    pub fn is_body(&self, v: usize) -> bool {
        self.offsets[v + 1] > self.offsets[v]
    }

    /// The body vertex nearest to `p` (the corner of the closest triangle nearest to it).
    pub fn nearest_vertex(&self, p: &Vec3) -> u32 {
        let hit = self.bvh.closest(p);
        let t = self.triangles_of_hit(hit.triangle);
        t.into_iter()
            .min_by(|&a, &b| {
                (self.positions[a as usize] - p)
                    .norm_squared()
                    .total_cmp(&(self.positions[b as usize] - p).norm_squared())
            })
            .unwrap_or(t[0])
    }

    /// The corners of body triangle `t` (the tree's triangle index).
    pub fn triangles_of_hit(&self, t: u32) -> [u32; 3] {
        self.triangles[t as usize]
    }

    /// The area-weighted centroid of the body's surface.
    pub fn centroid(&self) -> Vec3 {
        let mut c = Vec3::zeros();
        let mut w = 0.0;
        for (p, a) in self.positions.iter().zip(&self.areas) {
            c += p * *a;
            w += a;
        }
        c / w.max(Real::MIN_POSITIVE)
    }
}

#[cfg(test)]
mod tests {
    use super::super::fixtures::Build;
    use super::*;

    /// An upright box-like tube (`w` wide, `d` deep, 1.8 m tall, 16 sides, 12 rows), capped
    /// top and bottom, plus a loose triangle (an eye, a prop) off to the side.
    fn column(w: Real, d: Real) -> Mesh {
        let mut b = Build::default();
        let base = b.tube(Vec3::zeros(), [0.5 * w, 0.5 * d], 1.8, 16, 12);
        b.cap(base, 16, 0, Vec3::zeros(), true);
        b.cap(base, 16, 12, Vec3::new(0.0, 1.8, 0.0), false);
        b.loose(Vec3::new(3.0, 1.0, 0.0));
        b.mesh()
    }

    fn message(r: Result<Surface>) -> String {
        match r {
            Ok(_) => panic!("not refused"),
            Err(e) => e.to_string(),
        }
    }

    #[test]
    fn the_body_is_the_largest_piece_and_its_height_is_along_y() {
        let m = column(0.4, 0.25);
        let s = Surface::new(&m).unwrap();
        assert!((s.height() - 1.8).abs() < 1e-12);
        let loose = m.positions.len() - 1;
        assert!(s.is_body(0) && !s.is_body(loose));
        // Neighbour lists are symmetric and edge lengths match the positions.
        for v in 0..s.positions.len() {
            for (k, &u) in s.neighbors_of(v).iter().enumerate() {
                assert!(s.neighbors_of(u as usize).contains(&(v as u32)));
                let l = s.lengths[s.offsets[v] as usize + k];
                assert!((l - (s.positions[u as usize] - s.positions[v]).norm()).abs() < 1e-12);
            }
        }
        let c = s.centroid();
        assert!(
            c.x.abs() < 1e-9 && c.z.abs() < 1e-9 && (c.y - 0.9).abs() < 0.05,
            "{c:?}"
        );
        assert_eq!(
            s.nearest_vertex(&Vec3::new(0.0, 2.5, 0.0)) as usize,
            m.positions.len() - 4
        );
    }

    #[test]
    fn turning_puts_the_front_on_z_and_to_world_undoes_it() {
        let m = column(0.4, 0.25);
        let front = Vec3::new(1.0, 0.3, 1.0);
        let s = Surface::new(&m).unwrap().turned(&front).unwrap();
        let f = Vec3::new(1.0, 0.0, 1.0).normalize();
        for (p, q) in m.positions.iter().zip(&s.positions) {
            assert!((s.to_world(q) - p).norm() < 1e-12);
            assert!((q.z - p.dot(&f)).abs() < 1e-12 && (q.y - p.y).abs() < 1e-12);
        }
        assert!((s.height() - 1.8).abs() < 1e-12);
    }

    #[test]
    fn what_is_not_an_upright_body_is_refused_with_the_reason() {
        assert!(
            message(Surface::new(&Mesh::from_triangles(vec![], vec![]))).contains("no triangles")
        );
        let mut nan = column(0.4, 0.25);
        nan.positions[5].x = Real::NAN;
        assert!(message(Surface::new(&nan)).contains("vertex 5"));
        let mut past = column(0.4, 0.25);
        past.triangles.push([0, 1, 9999]);
        assert!(message(Surface::new(&past)).contains("refers past"));
        let mut lying = column(0.4, 0.25);
        for p in &mut lying.positions {
            *p = Vec3::new(p.y, p.x * 0.1, p.z);
        }
        assert!(message(Surface::new(&lying)).contains("does not stand along +Y"));
        let mut flat = column(0.4, 0.25);
        for p in &mut flat.positions {
            p.y = 0.0;
        }
        assert!(message(Surface::new(&flat)).contains("flat"));
        let tiny = Mesh::from_triangles(vec![Vec3::zeros(), Vec3::x(), Vec3::y()], vec![[0, 1, 2]]);
        assert!(message(Surface::new(&tiny)).contains("only 1 triangles"));
    }
}
