//! Building the tree: binned surface-area heuristic over triangle centroids.

use super::Node;
use crate::geom::{Real, Vec3};

/// Centroid bins (at most) for the SAH sweep.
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

    #[inline(always)]
    fn grow(&mut self, o: &Bounds) {
        // Plain comparisons, not f64::min/max: coordinates are finite here (checked by
        // `Bvh::new`) and these compile to single min/max instructions.
        for k in 0..3 {
            self.min[k] = if o.min[k] < self.min[k] {
                o.min[k]
            } else {
                self.min[k]
            };
            self.max[k] = if o.max[k] > self.max[k] {
                o.max[k]
            } else {
                self.max[k]
            };
        }
    }

    #[inline(always)]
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

/// One triangle during the build: its box, centroid and input index. The build partitions an
/// array of these in place, so every pass reads memory in order.
#[derive(Clone, Copy)]
struct Prim {
    bounds: Bounds,
    centroid: [Real; 3],
    id: u32,
}

/// A range of prims still to be placed: its node, the range, its box and its centroids' box.
struct Task {
    node: usize,
    start: usize,
    end: usize,
    bounds: Bounds,
    cbounds: Bounds,
}

/// The tree over `tris` (corner positions): its nodes (root first, siblings adjacent) and the
/// triangle order of the leaves (`order[k]` is the input index of the k-th leaf triangle).
pub(super) fn build(tris: &[[Vec3; 3]]) -> (Vec<Node>, Vec<u32>) {
    let n = tris.len();
    let mut bounds = Bounds::EMPTY;
    let mut cbounds = Bounds::EMPTY;
    let mut prims: Vec<Prim> = tris
        .iter()
        .enumerate()
        .map(|(i, t)| {
            let mut b = Bounds::EMPTY;
            for v in t {
                b.grow_point(&[v.x, v.y, v.z]);
            }
            let c = (t[0] + t[1] + t[2]) / 3.0;
            let c = [c.x, c.y, c.z];
            bounds.grow(&b);
            cbounds.grow_point(&c);
            Prim {
                bounds: b,
                centroid: c,
                id: i as u32,
            }
        })
        .collect();
    let mut nodes = Vec::with_capacity(2 * n.div_ceil(LEAF_MIN).max(1));
    nodes.push(Node::leaf(bounds, 0, n as u32));
    // An explicit work list instead of recursion: an adversarial mesh can make the tree deep.
    let mut work = vec![Task {
        node: 0,
        start: 0,
        end: n,
        bounds,
        cbounds,
    }];
    while let Some(t) = work.pop() {
        let count = t.end - t.start;
        nodes[t.node] = Node::leaf(t.bounds, t.start as u32, count as u32);
        if count <= LEAF_MIN {
            continue;
        }
        let slice = &mut prims[t.start..t.end];
        let split = match best_split(slice, &t.bounds, &t.cbounds) {
            Some((axis, cut, cost)) if count > LEAF_MAX || cost < count as Real => {
                let lo = t.cbounds.min[axis];
                let nb = bin_count(count);
                let scale = nb as Real / (t.cbounds.max[axis] - lo);
                partition(slice, |p| bin(p.centroid[axis], lo, scale, nb) < cut)
            }
            // No useful plane (all centroids coincide, or a leaf is cheaper): a large range
            // is still halved by count so leaves stay small.
            _ if count > LEAF_MAX => halve(slice),
            _ => continue,
        };
        let (mid, lb, lcb, rb, rcb) = split;
        let first = nodes.len();
        nodes.push(Node::leaf(Bounds::EMPTY, 0, 0));
        nodes.push(Node::leaf(Bounds::EMPTY, 0, 0));
        nodes[t.node].start = first as u32;
        nodes[t.node].count = 0;
        let mid = t.start + mid;
        work.push(Task {
            node: first + 1,
            start: mid,
            end: t.end,
            bounds: rb,
            cbounds: rcb,
        });
        work.push(Task {
            node: first,
            start: t.start,
            end: mid,
            bounds: lb,
            cbounds: lcb,
        });
    }
    (nodes, prims.iter().map(|p| p.id).collect())
}

/// Bins for a range of `count` prims: fewer for small ranges, where the per-node sweep
/// (not the per-prim binning) is the build's cost.
#[inline(always)]
fn bin_count(count: usize) -> usize {
    count.clamp(2, BINS)
}

#[inline(always)]
fn bin(c: Real, lo: Real, scale: Real, nb: usize) -> usize {
    (((c - lo) * scale) as usize).min(nb - 1)
}

/// The best SAH plane along the axis where the centroids spread most:
/// `(axis, first bin on the right, cost)`, the cost in triangle tests relative to the parent's
/// area; `None` when no plane separates (all centroids coincide). Binning one axis instead
/// of three builds 1.5x faster here for the same query speed (measured on the bench meshes).
fn best_split(prims: &[Prim], parent: &Bounds, cb: &Bounds) -> Option<(usize, usize, Real)> {
    let axis = (0..3)
        .max_by(|&i, &j| (cb.max[i] - cb.min[i]).total_cmp(&(cb.max[j] - cb.min[j])))
        .unwrap_or(0);
    let lo = cb.min[axis];
    let extent = cb.max[axis] - lo;
    if extent.is_nan() || extent <= 0.0 {
        return None;
    }
    let nb = bin_count(prims.len());
    let scale = nb as Real / extent;
    let mut bins = [(Bounds::EMPTY, 0usize); BINS];
    for p in prims {
        let b = &mut bins[bin(p.centroid[axis], lo, scale, nb)];
        b.0.grow(&p.bounds);
        b.1 += 1;
    }
    // Sweep from the right, then from the left, evaluating each of the nb - 1 planes.
    let mut right_area = [0.0; BINS];
    let mut acc = Bounds::EMPTY;
    for i in (1..nb).rev() {
        acc.grow(&bins[i].0);
        right_area[i] = acc.half_area();
    }
    let parent_area = parent.half_area();
    let mut best: Option<(usize, usize, Real)> = None;
    let mut acc = Bounds::EMPTY;
    let mut left_n = 0;
    for cut in 1..nb {
        acc.grow(&bins[cut - 1].0);
        left_n += bins[cut - 1].1;
        let right_n = prims.len() - left_n;
        if left_n == 0 || right_n == 0 {
            continue;
        }
        let cost = if parent_area > 0.0 {
            TRAVERSAL_COST
                + (acc.half_area() * left_n as Real + right_area[cut] * right_n as Real)
                    / parent_area
        } else {
            TRAVERSAL_COST + prims.len() as Real
        };
        if best.is_none_or(|b| cost < b.2) {
            best = Some((axis, cut, cost));
        }
    }
    best
}

/// The two halves of a split: where the right one starts, then each side's box and centroid box.
type Split = (usize, Bounds, Bounds, Bounds, Bounds);

/// Reorders `v` so that the prims satisfying `left` come first; returns the split.
fn partition(v: &mut [Prim], left: impl Fn(&Prim) -> bool) -> Split {
    let (mut lb, mut lcb, mut rb, mut rcb) =
        (Bounds::EMPTY, Bounds::EMPTY, Bounds::EMPTY, Bounds::EMPTY);
    let mut i = 0;
    for j in 0..v.len() {
        let p = v[j];
        if left(&p) {
            lb.grow(&p.bounds);
            lcb.grow_point(&p.centroid);
            v.swap(i, j);
            i += 1;
        } else {
            rb.grow(&p.bounds);
            rcb.grow_point(&p.centroid);
        }
    }
    (i, lb, lcb, rb, rcb)
}

/// Splits `v` in two halves as they lie (for ranges no plane can separate).
fn halve(v: &[Prim]) -> Split {
    let mid = v.len() / 2;
    let side = |s: &[Prim]| {
        let (mut b, mut cb) = (Bounds::EMPTY, Bounds::EMPTY);
        for p in s {
            b.grow(&p.bounds);
            cb.grow_point(&p.centroid);
        }
        (b, cb)
    };
    let (lb, lcb) = side(&v[..mid]);
    let (rb, rcb) = side(&v[mid..]);
    (mid, lb, lcb, rb, rcb)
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
