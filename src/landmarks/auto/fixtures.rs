//! Small meshes the detector's unit tests cut, walk and analyze: grids, tubes, caps.

use crate::geom::{Real, Vec3};
use crate::mesh::Mesh;
use std::f64::consts::TAU;

/// Positions and triangles being put together.
#[derive(Default)]
pub struct Build {
    pub positions: Vec<Vec3>,
    pub triangles: Vec<[u32; 3]>,
}

impl Build {
    /// Two triangles for each of `cols` x `rows` quads whose corners are `at(i, j)`.
    fn quads(&mut self, cols: u32, rows: u32, at: impl Fn(u32, u32) -> u32) {
        for j in 0..rows {
            for i in 0..cols {
                self.triangles
                    .push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
                self.triangles
                    .push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
            }
        }
    }

    /// A flat grid of `n` x `n` unit squares in the XY plane from the origin; vertex `(i, j)`
    /// is the returned base plus `j * (n + 1) + i`.
    pub fn grid(&mut self, n: u32) -> u32 {
        let base = self.positions.len() as u32;
        for j in 0..=n {
            for i in 0..=n {
                self.positions.push(Vec3::new(i as Real, j as Real, 0.0));
            }
        }
        self.quads(n, n, |i, j| base + j * (n + 1) + i);
        base
    }

    /// An open tube along +Y from `foot`, of semi-axes `radii` (along X and Z), `height`
    /// tall, `sides` around and `rows` up; vertex `(i, j)` is [`Build::ring`]`(base, sides,
    /// i, j)` of the returned base.
    pub fn tube(
        &mut self,
        foot: Vec3,
        radii: [Real; 2],
        height: Real,
        sides: u32,
        rows: u32,
    ) -> u32 {
        let base = self.positions.len() as u32;
        for j in 0..=rows {
            for i in 0..sides {
                let a = i as Real / sides as Real * TAU;
                let y = height * j as Real / rows as Real;
                self.positions
                    .push(foot + Vec3::new(radii[0] * a.cos(), y, radii[1] * a.sin()));
            }
        }
        self.quads(sides, rows, |i, j| Build::ring(base, sides, i, j));
        base
    }

    /// Vertex `i` of ring `j` of a tube at `base`.
    pub fn ring(base: u32, sides: u32, i: u32, j: u32) -> u32 {
        base + j * sides + i % sides
    }

    /// Closes ring `j` of the tube at `base` with a fan to a new vertex at `apex` (facing
    /// down when `down`); returns the apex's index.
    pub fn cap(&mut self, base: u32, sides: u32, j: u32, apex: Vec3, down: bool) -> u32 {
        let c = self.positions.len() as u32;
        self.positions.push(apex);
        for i in 0..sides {
            let (a, b) = (
                Build::ring(base, sides, i, j),
                Build::ring(base, sides, i + 1, j),
            );
            self.triangles
                .push(if down { [c, b, a] } else { [c, a, b] });
        }
        c
    }

    /// A loose triangle (an eye, a prop) at `p`.
    pub fn loose(&mut self, p: Vec3) {
        let k = self.positions.len() as u32;
        self.positions.extend([
            p,
            p + Vec3::new(0.1, 0.0, 0.0),
            p + Vec3::new(0.0, 0.1, 0.0),
        ]);
        self.triangles.push([k, k + 1, k + 2]);
    }

    /// The mesh.
    pub fn mesh(self) -> Mesh {
        Mesh::from_triangles(self.positions, self.triangles)
    }
}
