//! Building the tree: binned surface-area heuristic over triangle centroids.

use super::Node;
use crate::geom::{Real, Vec3};

/// Centroid bins per axis for the SAH sweep.
const BINS: usize = 16;
/// Ranges this small always become a leaf.
const LEAF_MIN: usize = 2;
/// Ranges larger than this are always split.
const LEAF_MAX: usize = 8;
/// Cost of visiting a node relative to one triangle test (the SAH's traversal constant).
const TRAVERSAL_COST: Real = 1.0;

/// A box as two corners, kept as plain arrays (this is the build's hot data).
#[derive(Clone, Copy)]
struct Bounds {
    min: [Real; 3],
    max: [Real; 3],
}

impl Bounds {
    const EMPTY: Bounds = Bounds {
        min: [Real::INFINITY; 3],
        max: [Real::NEG_INFINITY; 3],
    };

    #[inline]
    fn grow(&mut self, o: &Bounds) {
        for k in 0..3 {
            self.min[k] = self.min[k].min(o.min[k]);
            self.max[k] = self.max[k].max(o.max[k]);
        }
    }

    #[inline]
    fn grow_point(&mut self, p: &[Real; 3]) {
        self.grow(&Bounds { min: *p, max: *p });
    }

    /// Half the surface area (the SAH only compares areas).
    #[inline]
    fn half_area(&self) -> Real {
        let d = [
            self.max[0] - self.min[0],
            self.max[1] - self.min[1],
            self.max[2] - self.min[2],
        ];
        if d[0] < 0.0 {
            0.0
        } else {
            d[0] * d[1] + d[1] * d[2] + d[2] * d[0]
        }
    }
}

/// The tree over `tris` (corner positions): its nodes (root first, siblings adjacent) and the
/// triangle order of the leaves (`order[k]` is the input index of the k-th leaf triangle).
pub(super) fn build(tris: &[[Vec3; 3]]) -> (Vec<Node>, Vec<u32>) {
    let n = tris.len();
    let mut boxes = Vec::with_capacity(n);
    let mut centroids = Vec::with_capacity(n);
    for t in tris {
        let mut b = Bounds::EMPTY;
        for v in t {
            b.grow_point(&[v.x, v.y, v.z]);
        }
        boxes.push(b);
        let c = (t[0] + t[1] + t[2]) / 3.0;
        centroids.push([c.x, c.y, c.z]);
    }
    let mut order: Vec<u32> = (0..n as u32).collect();
    let mut nodes = Vec::with_capacity(2 * n.div_ceil(LEAF_MIN).max(1));
    nodes.push(Node::leaf(Bounds::EMPTY, 0, n as u32));
    // An explicit work list instead of recursion: an adversarial mesh can make the tree deep.
    let mut work = vec![(0usize, 0usize, n)];
    while let Some((node, start, end)) = work.pop() {
        let mut bounds = Bounds::EMPTY;
        let mut cbounds = Bounds::EMPTY;
        for &t in &order[start..end] {
            bounds.grow(&boxes[t as usize]);
            cbounds.grow_point(&centroids[t as usize]);
        }
        let count = end - start;
        nodes[node] = Node::leaf(bounds, start as u32, count as u32);
        if count <= LEAF_MIN {
            continue;
        }
        let mid = match best_split(&order[start..end], &boxes, &centroids, &cbounds) {
            Some((axis, cut, cost)) if count > LEAF_MAX || cost < count as Real => {
                let lo = cbounds.min[axis];
                let scale = BINS as Real / (cbounds.max[axis] - lo);
                let slice = &mut order[start..end];
                let left = partition(slice, |t| bin(centroids[t as usize][axis], lo, scale) < cut);
                start + left
            }
            // No useful plane (all centroids coincide, or a leaf is cheaper): a large range
            // is still halved by count so leaves stay small.
            _ if count > LEAF_MAX => start + count / 2,
            _ => continue,
        };
        let first = nodes.len();
        nodes.push(Node::leaf(Bounds::EMPTY, 0, 0));
        nodes.push(Node::leaf(Bounds::EMPTY, 0, 0));
        nodes[node].start = first as u32;
        nodes[node].count = 0;
        work.push((first + 1, mid, end));
        work.push((first, start, mid));
    }
    (nodes, order)
}

#[inline]
fn bin(c: Real, lo: Real, scale: Real) -> usize {
    (((c - lo) * scale) as usize).min(BINS - 1)
}

/// The best SAH plane over the three axes: `(axis, first bin on the right, cost)`, with the
/// cost in triangle tests relative to the parent's area; `None` when no plane separates.
fn best_split(
    ids: &[u32],
    boxes: &[Bounds],
    centroids: &[[Real; 3]],
    cb: &Bounds,
) -> Option<(usize, usize, Real)> {
    let mut parent = Bounds::EMPTY;
    for &t in ids {
        parent.grow(&boxes[t as usize]);
    }
    let parent_area = parent.half_area();
    let mut best: Option<(usize, usize, Real)> = None;
    for axis in 0..3 {
        let lo = cb.min[axis];
        let extent = cb.max[axis] - lo;
        if extent.is_nan() || extent <= 0.0 {
            continue;
        }
        let scale = BINS as Real / extent;
        let mut bins = [(Bounds::EMPTY, 0usize); BINS];
        for &t in ids {
            let b = &mut bins[bin(centroids[t as usize][axis], lo, scale)];
            b.0.grow(&boxes[t as usize]);
            b.1 += 1;
        }
        // Sweep from the right, then from the left, evaluating each of the BINS - 1 planes.
        let mut right_area = [0.0; BINS];
        let mut acc = Bounds::EMPTY;
        for i in (1..BINS).rev() {
            acc.grow(&bins[i].0);
            right_area[i] = acc.half_area();
        }
        let mut acc = Bounds::EMPTY;
        let mut left_n = 0;
        for cut in 1..BINS {
            acc.grow(&bins[cut - 1].0);
            left_n += bins[cut - 1].1;
            let right_n = ids.len() - left_n;
            if left_n == 0 || right_n == 0 {
                continue;
            }
            let cost = if parent_area > 0.0 {
                TRAVERSAL_COST
                    + (acc.half_area() * left_n as Real + right_area[cut] * right_n as Real)
                        / parent_area
            } else {
                TRAVERSAL_COST + ids.len() as Real
            };
            if best.is_none_or(|b| cost < b.2) {
                best = Some((axis, cut, cost));
            }
        }
    }
    best
}

/// Reorders `v` so that the elements satisfying `left` come first; returns how many do.
fn partition(v: &mut [u32], left: impl Fn(u32) -> bool) -> usize {
    let mut i = 0;
    for j in 0..v.len() {
        if left(v[j]) {
            v.swap(i, j);
            i += 1;
        }
    }
    i
}

impl Node {
    fn leaf(b: Bounds, start: u32, count: u32) -> Node {
        Node {
            min: b.min,
            max: b.max,
            start,
            count,
        }
    }
}
