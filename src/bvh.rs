//! Bounding volume hierarchies: binned-SAH build and the flattened node layout that the CPU path
//! and the WGSL kernel traverse alike. One BVH per mesh (built once, shared by its instances).

use crate::geometry::{max_axis, Aabb};
use glam::DVec3;

/// A node: a leaf when `count > 0` (primitives `start..start + count`), else an interior node
/// whose children are `start` and `start + 1`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BvhNode {
    pub min: DVec3,
    pub max: DVec3,
    pub start: u32,
    pub count: u32,
}

/// Deep enough for any SAH tree of a mesh that fits a GPU buffer; traversal stacks are this big.
pub const MAX_TREE_DEPTH: usize = 48;
pub const STACK_SIZE: usize = MAX_TREE_DEPTH + 2;
/// How big a build lets its leaves grow: nodes over more than `split_above` primitives are
/// split, and the SAH may keep up to `sah_up_to` in a leaf where no split is cheaper.
#[derive(Debug, Clone, Copy)]
pub struct Leaves {
    pub split_above: usize,
    pub sah_up_to: usize,
}

/// A mesh BVH's: a triangle test costs about a box test.
pub const TRIANGLE_LEAVES: Leaves = Leaves {
    split_above: 4,
    sah_up_to: 16,
};

/// The top-level BVH's, one instance to a leaf: an instance test (its transform, then its shape
/// or its mesh's walk) costs several box tests, so every box that can skip one pays.
pub const INSTANCE_LEAVES: Leaves = Leaves {
    split_above: 1,
    sah_up_to: 1,
};
const BINS: usize = 16;

/// Subtrees over at least this many primitives are built in parallel with their siblings.
const PARALLEL_MIN: usize = 1 << 15;

/// The primitives a build splits: their bounds and centroids, and how big its leaves grow.
struct Prims<'a> {
    bounds: &'a [Aabb],
    centroids: Vec<DVec3>,
    leaves: Leaves,
}

impl Prims<'_> {
    fn of(bounds: &[Aabb], leaves: Leaves) -> Prims<'_> {
        Prims {
            bounds,
            centroids: bounds.iter().map(|b| 0.5 * (b.min + b.max)).collect(),
            leaves,
        }
    }
}

/// Builds over primitives given by their bounds, with leaves as `leaves` says (`TRIANGLE_LEAVES`,
/// `INSTANCE_LEAVES`); returns the nodes and the order in which the primitives must be stored
/// so that every leaf covers a contiguous range. Large subtrees are built in parallel: the same
/// splits, so the same tree, whatever the number of threads.
pub fn build(bounds: &[Aabb], leaves: Leaves) -> (Vec<BvhNode>, Vec<u32>) {
    let mut order: Vec<u32> = (0..bounds.len() as u32).collect();
    let nodes = subtree(&mut order, 0, 0, &Prims::of(bounds, leaves));
    (nodes, order)
}

/// Where a node's primitives are split, if they are: None makes a leaf.
fn split_of(order: &mut [u32], depth: usize, p: &Prims) -> Option<usize> {
    if order.len() <= p.leaves.split_above || depth >= MAX_TREE_DEPTH {
        None
    } else {
        sah_split(order, p)
    }
}

/// The subtree over `order`, the primitives from `offset` on of the whole, at `depth`: its root
/// first, its nodes numbered within it.
fn subtree(order: &mut [u32], offset: usize, depth: usize, p: &Prims) -> Vec<BvhNode> {
    if order.len() < PARALLEL_MIN {
        return sequential(order, offset, depth, p);
    }
    let b = union(order.iter().map(|&i| p.bounds[i as usize]));
    let Some(mid) = split_of(order, depth, p) else {
        return vec![BvhNode {
            min: b.min,
            max: b.max,
            start: offset as u32,
            count: order.len() as u32,
        }];
    };
    let (lo, hi) = order.split_at_mut(mid);
    let (left, right) = rayon::join(
        || subtree(lo, offset, depth + 1, p),
        || subtree(hi, offset + mid, depth + 1, p),
    );
    // [root, left root, right root, the rest of left, the rest of right]: children in pairs.
    let (left_base, right_base) = (3, 3 + left.len() - 1);
    let place = |local: u32, root: u32, base: usize| {
        if local == 0 {
            root
        } else {
            (base + local as usize - 1) as u32
        }
    };
    let moved = |n: &BvhNode, root: u32, base: usize| BvhNode {
        start: if n.count == 0 {
            place(n.start, root, base)
        } else {
            n.start
        },
        ..*n
    };
    let mut nodes = Vec::with_capacity(1 + left.len() + right.len());
    nodes.push(BvhNode {
        min: b.min,
        max: b.max,
        start: 1,
        count: 0,
    });
    nodes.push(moved(&left[0], 1, left_base));
    nodes.push(moved(&right[0], 2, right_base));
    nodes.extend(left[1..].iter().map(|n| moved(n, 1, left_base)));
    nodes.extend(right[1..].iter().map(|n| moved(n, 2, right_base)));
    nodes
}

/// A subtree built on this thread, depth first.
fn sequential(order: &mut [u32], offset: usize, depth: usize, p: &Prims) -> Vec<BvhNode> {
    let empty = BvhNode {
        min: DVec3::ZERO,
        max: DVec3::ZERO,
        start: 0,
        count: 0,
    };
    let mut nodes = vec![empty];
    // (node, start, end, depth) still to split, within `order`.
    let mut todo = vec![(0usize, 0usize, order.len(), depth)];
    while let Some((node, start, end, depth)) = todo.pop() {
        let b = union(order[start..end].iter().map(|&i| p.bounds[i as usize]));
        nodes[node].min = b.min;
        nodes[node].max = b.max;
        match split_of(&mut order[start..end], depth, p) {
            None => {
                nodes[node].start = (offset + start) as u32;
                nodes[node].count = (end - start) as u32;
            }
            Some(mid) => {
                let left = nodes.len();
                nodes[node].start = left as u32;
                nodes[node].count = 0;
                nodes.extend([empty, empty]);
                todo.push((left, start, start + mid, depth + 1));
                todo.push((left + 1, start + mid, end, depth + 1));
            }
        }
    }
    nodes
}

/// Checks a BVH over primitives stored in leaf order (`bounds[i]` is the i-th stored): a tree
/// from node 0 no deeper than `MAX_TREE_DEPTH`, every primitive in exactly one leaf, and every
/// node inside its parent with its primitives inside it. For trees built elsewhere.
pub fn validate(nodes: &[BvhNode], bounds: &[Aabb]) -> Result<(), String> {
    let inside = |inner: (DVec3, DVec3), outer: &BvhNode| {
        inner.0.cmpge(outer.min).all() && inner.1.cmple(outer.max).all()
    };
    if nodes.is_empty() {
        return Err("a BVH needs a root node".into());
    }
    let mut seen = vec![0u32; bounds.len()];
    let mut visited = 0usize;
    let mut stack = vec![(0usize, 0usize)];
    while let Some((i, depth)) = stack.pop() {
        visited += 1;
        if depth > MAX_TREE_DEPTH || visited > nodes.len() {
            return Err(format!(
                "node {i}: deeper than {MAX_TREE_DEPTH} or not a tree"
            ));
        }
        let n = nodes[i];
        let (start, end) = (n.start as usize, n.start as usize + n.count as usize);
        if n.count > 0 {
            if end > bounds.len() {
                return Err(format!(
                    "leaf {i}: primitives {start}..{end} of {}",
                    bounds.len()
                ));
            }
            for (p, b) in bounds.iter().enumerate().take(end).skip(start) {
                seen[p] += 1;
                if !inside((b.min, b.max), &n) {
                    return Err(format!("leaf {i}: primitive {p} outside its bounds"));
                }
            }
        } else {
            for c in [start, start + 1] {
                if c >= nodes.len() || c <= i {
                    return Err(format!("node {i}: child {c} is not a later node"));
                }
                if !inside((nodes[c].min, nodes[c].max), &n) {
                    return Err(format!("node {i}: child {c} outside its bounds"));
                }
                stack.push((c, depth + 1));
            }
        }
    }
    match seen.iter().position(|&s| s != 1) {
        Some(p) => Err(format!("primitive {p} is in {} leaves", seen[p])),
        None => Ok(()),
    }
}

fn union(boxes: impl Iterator<Item = Aabb>) -> Aabb {
    boxes.fold(
        Aabb {
            min: DVec3::INFINITY,
            max: DVec3::NEG_INFINITY,
        },
        |a, b| a.union(&b),
    )
}

fn half_area(b: &Aabb) -> f64 {
    let e = (b.max - b.min).max(DVec3::ZERO);
    e.x * e.y + e.y * e.z + e.z * e.x
}

/// Partitions `items` at the cheapest of the bin boundaries along the widest centroid axis;
/// None when no split beats a leaf.
fn sah_split(items: &mut [u32], p: &Prims) -> Option<usize> {
    let (bounds, centroids) = (p.bounds, &p.centroids);
    let c = union(items.iter().map(|&i| Aabb {
        min: centroids[i as usize],
        max: centroids[i as usize],
    }));
    let extent = c.max - c.min;
    let axis = max_axis(extent);
    if extent[axis] <= 0.0 {
        // Every centroid coincides: split in the middle of the list.
        return (items.len() > p.leaves.sah_up_to).then_some(items.len() / 2);
    }
    let bin_of = |i: u32| {
        (((centroids[i as usize][axis] - c.min[axis]) / extent[axis] * BINS as f64) as usize)
            .min(BINS - 1)
    };
    let mut count = [0usize; BINS];
    let mut bin_bounds = [Aabb {
        min: DVec3::INFINITY,
        max: DVec3::NEG_INFINITY,
    }; BINS];
    for &i in items.iter() {
        let b = bin_of(i);
        count[b] += 1;
        bin_bounds[b] = bin_bounds[b].union(&bounds[i as usize]);
    }
    // Sweep from the right to get the cost of every right side, then from the left.
    let mut right_cost = [0.0; BINS];
    let (mut acc, mut n) = (bin_bounds[BINS - 1], 0);
    for k in (1..BINS).rev() {
        acc = acc.union(&bin_bounds[k]);
        n += count[k];
        right_cost[k] = half_area(&acc) * n as f64;
    }
    let (mut acc, mut n) = (bin_bounds[0], 0);
    let mut best = (f64::INFINITY, 0);
    for k in 0..BINS - 1 {
        acc = acc.union(&bin_bounds[k]);
        n += count[k];
        let cost = half_area(&acc) * n as f64 + right_cost[k + 1];
        if n > 0 && n < items.len() && cost < best.0 {
            best = (cost, k);
        }
    }
    let whole = union(items.iter().map(|&i| bounds[i as usize]));
    // A leaf costs one test per primitive; a split one traversal step plus the children's tests.
    let leaf_cost = items.len() as f64 * half_area(&whole);
    if best.0 >= leaf_cost && items.len() <= p.leaves.sah_up_to {
        return None;
    }
    if best.0 == f64::INFINITY {
        return Some(items.len() / 2);
    }
    let mut mid = 0;
    for k in 0..items.len() {
        if bin_of(items[k]) <= best.1 {
            items.swap(k, mid);
            mid += 1;
        }
    }
    Some(mid)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn boxes(n: usize) -> Vec<Aabb> {
        let mut h = 7u32;
        (0..n)
            .map(|_| {
                let mut r = || {
                    h = crate::cpu::sampler::hash_u32(h);
                    crate::cpu::sampler::unit_f32(h) as f64
                };
                let p = DVec3::new(r(), r(), r()) * 10.0;
                Aabb {
                    min: p,
                    max: p + DVec3::new(r(), r(), r()) * 0.3,
                }
            })
            .collect()
    }

    #[test]
    fn every_primitive_is_in_exactly_one_leaf_inside_its_node() {
        let b = boxes(5000);
        let (nodes, order) = build(&b, TRIANGLE_LEAVES);
        let stored: Vec<Aabb> = order.iter().map(|&i| b[i as usize]).collect();
        assert_eq!(validate(&nodes, &stored), Ok(()));
        assert!(
            nodes.len() < b.len(),
            "{} nodes for {} primitives",
            nodes.len(),
            b.len()
        );
    }

    /// The check fails on each kind of broken tree.
    #[test]
    fn validate_finds_broken_trees() {
        let b = boxes(200);
        let (nodes, order) = build(&b, TRIANGLE_LEAVES);
        let stored: Vec<Aabb> = order.iter().map(|&i| b[i as usize]).collect();
        // Primitives out of leaf order: some fall outside their leaf's bounds.
        assert!(validate(&nodes, &b).is_err());
        let mut shrunk = nodes.clone();
        shrunk[0].max -= DVec3::splat(1.0);
        assert!(validate(&shrunk, &stored).is_err());
        let mut cycle = nodes.clone();
        let interior = cycle
            .iter()
            .position(|n| n.count == 0 && n.start > 0)
            .unwrap();
        cycle[interior].start = 0;
        assert!(validate(&cycle, &stored).is_err());
        assert!(validate(&nodes, &stored[..199]).is_err());
        assert!(validate(&[], &stored).is_err());
    }

    /// The parallel build makes the tree the sequential one makes: the same leaves, in the same
    /// order, under the same boxes.
    #[test]
    fn the_parallel_build_makes_the_sequential_tree() {
        let b = boxes(3 * PARALLEL_MIN);
        let mut order: Vec<u32> = (0..b.len() as u32).collect();
        let one = sequential(&mut order, 0, 0, &Prims::of(&b, TRIANGLE_LEAVES));
        let (parallel, parallel_order) = build(&b, TRIANGLE_LEAVES);
        assert_eq!(order, parallel_order);
        let stored: Vec<Aabb> = order.iter().map(|&i| b[i as usize]).collect();
        assert_eq!(validate(&parallel, &stored), Ok(()));
        // Walk both trees side by side, left child first.
        let (mut x, mut y) = (vec![0usize], vec![0usize]);
        while let (Some(i), Some(j)) = (x.pop(), y.pop()) {
            let (p, q) = (one[i], parallel[j]);
            assert_eq!((p.min, p.max, p.count), (q.min, q.max, q.count));
            if p.count > 0 {
                assert_eq!(p.start, q.start);
            } else {
                x.extend([p.start as usize + 1, p.start as usize]);
                y.extend([q.start as usize + 1, q.start as usize]);
            }
        }
        assert!(x.is_empty() && y.is_empty() && one.len() == parallel.len());
    }

    #[test]
    fn identical_primitives_still_build() {
        let b = vec![boxes(1)[0]; 1000];
        let (nodes, order) = build(&b, TRIANGLE_LEAVES);
        assert_eq!(order.len(), 1000);
        // A tree that holds every one of them, each once, in bounds.
        let stored: Vec<Aabb> = order.iter().map(|&i| b[i as usize]).collect();
        assert_eq!(validate(&nodes, &stored), Ok(()));
    }
}
