//! Surface nets: the zero set of a [`BodyShape`] sampled on a (rotated, shifted) grid, as
//! quads. Each grid cell the surface crosses gets one vertex (the mean of its edge crossings,
//! then pulled onto the surface); each grid edge with a sign change gets one quad joining the
//! four cells around it, facing from inside to outside.

use super::shape::{BodyShape, FAR};
use crate::geom::{Aabb, Mat3, Real, Vec3};
use rayon::prelude::*;

/// How the field is sampled.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid {
    /// Cell size (m).
    pub cell: Real,
    /// Grid-to-world rotation: the grid's axes are its columns.
    pub rotation: Mat3,
    /// Shift of the grid origin, in cells (each in [0, 1)).
    pub shift: Vec3,
}

/// Points per block side: the field is evaluated block by block with only the parts that
/// reach the block.
const BLOCK: usize = 8;

/// The field sampled on a grid: values at `origin + (i, j, k) * cell` (grid frame), index
/// `i + nx * (j + ny * k)`.
pub(crate) struct Samples {
    pub values: Vec<Real>,
    pub n: [usize; 3],
    pub origin: Vec3,
}

/// Samples `shape` on `grid`, with two cells of outside margin on every side.
pub(crate) fn sample(shape: &BodyShape, grid: &Grid) -> Samples {
    let h = grid.cell;
    let rot = grid.rotation;
    let rt = rot.transpose();
    let mut local = Aabb::empty();
    for c in 0..8 {
        let b = &shape.bounds;
        let p = Vec3::new(
            if c & 1 == 0 { b.min.x } else { b.max.x },
            if c & 2 == 0 { b.min.y } else { b.max.y },
            if c & 4 == 0 { b.min.z } else { b.max.z },
        );
        local.grow(&(rt * p));
    }
    let origin = local.min - Vec3::repeat(2.0 * h) + grid.shift * h;
    let ext = local.max - origin;
    let n = [0, 1, 2].map(|i| (ext[i] / h).ceil() as usize + 3);
    let (nx, ny, nz) = (n[0], n[1], n[2]);
    let point = |i: usize, j: usize, k: usize| -> Vec3 {
        rot * (origin + Vec3::new(i as Real, j as Real, k as Real) * h)
    };
    let mut values = vec![FAR; nx * ny * nz];
    let slab = nx * ny * BLOCK;
    values
        .par_chunks_mut(slab)
        .enumerate()
        .for_each(|(bz, chunk)| {
            let k0 = bz * BLOCK;
            let k1 = (k0 + BLOCK).min(nz);
            let mut subset: Vec<u16> = Vec::with_capacity(shape.parts.len());
            for j0 in (0..ny).step_by(BLOCK) {
                let j1 = (j0 + BLOCK).min(ny);
                for i0 in (0..nx).step_by(BLOCK) {
                    let i1 = (i0 + BLOCK).min(nx);
                    let mut bx = Aabb::empty();
                    for c in 0..8 {
                        bx.grow(&point(
                            if c & 1 == 0 { i0 } else { i1 - 1 },
                            if c & 2 == 0 { j0 } else { j1 - 1 },
                            if c & 4 == 0 { k0 } else { k1 - 1 },
                        ));
                    }
                    subset.clear();
                    for (pi, part) in shape.parts.iter().enumerate() {
                        let r = &part.reach;
                        if r.min.x <= bx.max.x
                            && r.max.x >= bx.min.x
                            && r.min.y <= bx.max.y
                            && r.max.y >= bx.min.y
                            && r.min.z <= bx.max.z
                            && r.max.z >= bx.min.z
                        {
                            subset.push(pi as u16);
                        }
                    }
                    if subset.is_empty() {
                        continue;
                    }
                    for k in k0..k1 {
                        for j in j0..j1 {
                            for i in i0..i1 {
                                let mut d = shape.distance_subset(&subset, &point(i, j, k));
                                // A sample exactly on the surface counts as outside, so every
                                // edge has a well-defined sign change or none.
                                if d == 0.0 {
                                    d = 1e-12;
                                }
                                chunk[i + nx * (j + ny * (k - k0))] = d;
                            }
                        }
                    }
                }
            }
        });
    Samples { values, n, origin }
}

/// Extracts the surface of `shape` on `grid`: vertex positions (world) and outward quads.
///
/// # Performance
/// O(grid points) field evaluations, each over only the parts near its block; blocks of
/// slabs run in parallel (the values are independent, so the result does not depend on the
/// thread count).
pub fn surface_nets(shape: &BodyShape, grid: &Grid) -> (Vec<Vec3>, Vec<[u32; 4]>) {
    let h = grid.cell;
    let rot = grid.rotation;
    let Samples {
        mut values,
        n,
        origin,
    } = sample(shape, grid);
    disambiguate(&mut values, n, h);
    let (nx, ny, nz) = (n[0], n[1], n[2]);
    let idx = |i: usize, j: usize, k: usize| i + nx * (j + ny * k);
    let (cx, cy, cz) = (nx - 1, ny - 1, nz - 1);
    let cell_idx = |i: usize, j: usize, k: usize| i + cx * (j + cy * k);
    let mut cell_vertex = vec![u32::MAX; cx * cy * cz];
    let mut positions = Vec::new();
    for k in 0..cz {
        for j in 0..cy {
            for i in 0..cx {
                let mut vals = [0.0; 8];
                let mut inside = 0u8;
                for (c, val) in vals.iter_mut().enumerate() {
                    *val = values[idx(i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1))];
                    if *val < 0.0 {
                        inside |= 1 << c;
                    }
                }
                if inside == 0 || inside == 0xff {
                    continue;
                }
                let mut sum = Vec3::zeros();
                let mut count = 0.0;
                for c in 0..8usize {
                    for bit in [1usize, 2, 4] {
                        if c & bit != 0 {
                            continue;
                        }
                        let d = c | bit;
                        let (a, b) = (vals[c], vals[d]);
                        if (a < 0.0) == (b < 0.0) {
                            continue;
                        }
                        let t = a / (a - b);
                        let pa = Vec3::new(
                            (c & 1) as Real,
                            ((c >> 1) & 1) as Real,
                            ((c >> 2) & 1) as Real,
                        );
                        let pb = Vec3::new(
                            (d & 1) as Real,
                            ((d >> 1) & 1) as Real,
                            ((d >> 2) & 1) as Real,
                        );
                        sum += pa + (pb - pa) * t;
                        count += 1.0;
                    }
                }
                let q = origin + (Vec3::new(i as Real, j as Real, k as Real) + sum / count) * h;
                cell_vertex[cell_idx(i, j, k)] = positions.len() as u32;
                positions.push(rot * q);
            }
        }
    }
    // Pull the vertices onto the surface (at most half a cell: the net keeps its shape).
    positions
        .par_iter_mut()
        .for_each(|p| *p = shape.project(p, 0.5 * h, None));
    let mut quads = Vec::with_capacity(positions.len());
    for k in 1..nz - 1 {
        for j in 1..ny - 1 {
            for i in 1..nx - 1 {
                let inside = values[idx(i, j, k)] < 0.0;
                for axis in 0..3 {
                    let (ni, nj, nk) = match axis {
                        0 => (i + 1, j, k),
                        1 => (i, j + 1, k),
                        _ => (i, j, k + 1),
                    };
                    if ni >= nx || nj >= ny || nk >= nz {
                        continue;
                    }
                    if (values[idx(ni, nj, nk)] < 0.0) == inside {
                        continue;
                    }
                    // The four cells around the edge, counter-clockwise about the axis.
                    let cells: [[usize; 3]; 4] = match axis {
                        0 => [[i, j - 1, k - 1], [i, j, k - 1], [i, j, k], [i, j - 1, k]],
                        1 => [[i - 1, j, k - 1], [i - 1, j, k], [i, j, k], [i, j, k - 1]],
                        _ => [[i - 1, j - 1, k], [i, j - 1, k], [i, j, k], [i - 1, j, k]],
                    };
                    let mut q = [0u32; 4];
                    for (s, c) in cells.iter().enumerate() {
                        q[s] = cell_vertex[cell_idx(c[0], c[1], c[2])];
                    }
                    if !inside {
                        q.reverse();
                    }
                    quads.push(q);
                }
            }
        }
    }
    (positions, quads)
}

/// The cube's faces as corner cycles (corner bits: 1 = +x, 2 = +y, 4 = +z).
const FACES: [[usize; 4]; 6] = [
    [0, 2, 6, 4],
    [1, 3, 7, 5],
    [0, 1, 5, 4],
    [2, 3, 7, 6],
    [0, 1, 3, 2],
    [4, 5, 7, 6],
];

/// For every inside-corner mask of a cell: whether one vertex cannot stand for the surface
/// in it, because a face is ambiguous (signs alternate around it: the surface pieces on
/// either side cannot be told apart, and four quads would share one edge) or the inside or
/// the outside corners fall apart into two groups (two sheets would pinch at the vertex).
fn bad_masks() -> [bool; 256] {
    let mut table = [false; 256];
    for (mask, bad) in table.iter_mut().enumerate() {
        let inside = |c: usize| mask & (1 << c) != 0;
        let ambiguous = FACES.iter().any(|f| {
            inside(f[0]) == inside(f[2])
                && inside(f[1]) == inside(f[3])
                && inside(f[0]) != inside(f[1])
        });
        let mut parent = [0usize, 1, 2, 3, 4, 5, 6, 7];
        fn find(p: &mut [usize; 8], mut x: usize) -> usize {
            while p[x] != x {
                x = p[x];
            }
            x
        }
        for c in 0..8 {
            for bit in [1, 2, 4] {
                let d = c | bit;
                if c & bit == 0 && inside(c) == inside(d) {
                    let (a, b) = (find(&mut parent, c), find(&mut parent, d));
                    parent[a.max(b)] = a.min(b);
                }
            }
        }
        let mut groups = [0; 2];
        for c in 0..8 {
            if find(&mut parent, c) == c {
                groups[usize::from(inside(c))] += 1;
            }
        }
        *bad = ambiguous || groups[0] > 1 || groups[1] > 1;
    }
    table
}

/// Moves single outside samples (the one nearest the surface in each offending cell) a tenth
/// of a cell inside until no cell has a configuration of [`bad_masks`]. Samples only ever turn from
/// outside to inside, so this ends (at worst after one flip per sample); in practice a handful
/// of flips, where the surface passes a cell face as a saddle or two sheets come within a
/// cell of each other, each moving the surface by less than a cell. The net is then a closed
/// 2-manifold.
fn disambiguate(values: &mut [Real], n: [usize; 3], cell: Real) {
    let table = bad_masks();
    let (nx, ny, nz) = (n[0], n[1], n[2]);
    let idx = |i: usize, j: usize, k: usize| i + nx * (j + ny * k);
    let corner = |i: usize, j: usize, k: usize, c: usize| {
        idx(i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1))
    };
    let mask_of = |v: &[Real], i: usize, j: usize, k: usize| {
        (0..8).fold(0usize, |m, c| {
            m | (usize::from(v[corner(i, j, k, c)] < 0.0) << c)
        })
    };
    let mut todo: Vec<[usize; 3]> = Vec::new();
    for k in 0..nz - 1 {
        for j in 0..ny - 1 {
            for i in 0..nx - 1 {
                if table[mask_of(values, i, j, k)] {
                    todo.push([i, j, k]);
                }
            }
        }
    }
    while !todo.is_empty() {
        let mut next = Vec::new();
        for &[i, j, k] in &todo {
            if !table[mask_of(values, i, j, k)] {
                continue;
            }
            let c = (0..8)
                .filter(|&c| values[corner(i, j, k, c)] >= 0.0)
                .min_by(|&a, &b| {
                    values[corner(i, j, k, a)]
                        .abs()
                        .total_cmp(&values[corner(i, j, k, b)].abs())
                        .then(a.cmp(&b))
                })
                .unwrap_or(0);
            let at = corner(i, j, k, c);
            // A tenth of a cell inside: the new crossings sit clear of the sample, so the
            // cells around it do not get vertices piled on one spot.
            values[at] = -0.1 * cell;
            let (pi, pj, pk) = (i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1));
            for d in 0..8usize {
                let (ci, cj, ck) = (
                    pi.wrapping_sub(d & 1),
                    pj.wrapping_sub((d >> 1) & 1),
                    pk.wrapping_sub((d >> 2) & 1),
                );
                if ci < nx - 1 && cj < ny - 1 && ck < nz - 1 && table[mask_of(values, ci, cj, ck)] {
                    next.push([ci, cj, ck]);
                }
            }
        }
        next.sort_unstable_by_key(|c| (c[2], c[1], c[0]));
        next.dedup();
        todo = next;
    }
}

/// Rotates each quad so its shorter diagonal is `q[0]`-`q[2]` (what a fan triangulation
/// splits along): fewer slivers.
pub fn short_diagonals(positions: &[Vec3], quads: &mut [[u32; 4]]) {
    for q in quads.iter_mut() {
        let p = |k: usize| positions[q[k] as usize];
        if (p(0) - p(2)).norm_squared() > (p(1) - p(3)).norm_squared() {
            q.rotate_left(1);
        }
    }
}

/// Splits quads into triangles along `q[0]`-`q[2]`.
pub fn triangulate(quads: &[[u32; 4]]) -> Vec<[u32; 3]> {
    quads
        .iter()
        .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Mesh;
    use crate::samples::body::{BodyParams, Layout};

    #[test]
    fn reference_body_nets_to_a_closed_outward_surface() {
        let shape = BodyShape::new(&Layout::new(&BodyParams::reference()));
        let grid = Grid {
            cell: 0.02,
            rotation: Mat3::identity(),
            shift: Vec3::zeros(),
        };
        let (pos, quads) = surface_nets(&shape, &grid);
        let mesh = Mesh::from_triangles(pos, triangulate(&quads));
        assert!(mesh.edge_topology().is_closed());
        assert_eq!(mesh.connected_components().1, 1);
        assert!(
            mesh.signed_volume() > 0.03,
            "outward faces give positive volume"
        );
    }
}
