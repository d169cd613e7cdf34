//! Bounding volume hierarchy: built on the host with binned SAH (Wald, "On
//! fast Construction of SAH-based Bounding Volume Hierarchies", IEEE RT 2007;
//! small nodes by an exact sweep, MacDonald & Booth 1990),
//! held depth first in 32-byte host nodes (a node's left child follows it;
//! its right child index is stored; flatten lays them out for the device),
//! and a CPU twin of the shader's traversal used by tests to check the GPU
//! against brute force.

use glam::{BVec3, Mat4, Vec3, Vec4};

/// A node of the host's tree, depth first: an interior node (`count == 0`)
/// has its left child next and its right child at `left_or_first`; a leaf
/// holds primitives `left_or_first .. left_or_first + count` of the tree's
/// `order`. (The device's layout, 16 bytes a node with children side by
/// side, is flatten's: [`crate::gpu::GpuBvhNode`].)
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Node {
    pub min: [f32; 3],
    pub left_or_first: u32,
    pub max: [f32; 3],
    pub count: u32,
}

impl Node {
    /// The node's box.
    pub fn bounds(&self) -> Aabb {
        Aabb {
            min: Vec3::from(self.min),
            max: Vec3::from(self.max),
        }
    }
}

/// Axis-aligned box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    pub min: Vec3,
    pub max: Vec3,
}

impl Aabb {
    pub const EMPTY: Aabb = Aabb {
        min: Vec3::splat(f32::INFINITY),
        max: Vec3::splat(f32::NEG_INFINITY),
    };

    pub fn of_points(points: &[Vec3]) -> Aabb {
        points.iter().fold(Aabb::EMPTY, |b, &p| b.grow(p))
    }

    pub fn grow(self, p: Vec3) -> Aabb {
        Aabb {
            min: self.min.min(p),
            max: self.max.max(p),
        }
    }

    pub fn union(self, o: Aabb) -> Aabb {
        Aabb {
            min: self.min.min(o.min),
            max: self.max.max(o.max),
        }
    }

    /// Surface area (0 for an empty box).
    pub fn area(self) -> f32 {
        let d = (self.max - self.min).max(Vec3::ZERO);
        2.0 * (d.x * d.y + d.y * d.z + d.z * d.x)
    }

    pub fn center(self) -> Vec3 {
        0.5 * (self.min + self.max)
    }

    /// The box around this one's eight corners placed by `to_world`.
    pub fn transformed(self, to_world: &Mat4) -> Aabb {
        (0..8).fold(Aabb::EMPTY, |acc, c| {
            let corner = Vec3::select(BVec3::new(c & 1 != 0, c & 2 != 0, c & 4 != 0), self.max, self.min);
            acc.grow(to_world.transform_point3(corner))
        })
    }
}

/// Tree depth limit; the shader's traversal stack has this many slots, and a
/// depth-first traversal never holds more than one entry per level.
pub const MAX_DEPTH: usize = 64;
/// Most triangles in one leaf (SAH picks smaller leaves when cheaper).
pub const MAX_LEAF: usize = 8;
/// SAH bins per axis (Wald 2007 finds 16 within a few percent of a full sweep).
const BINS: usize = 16;
/// Nodes over fewer primitives than this bin them in [`SMALL_BINS`]: a
/// small node's binning is mostly the bins' fixed cost (clearing, sweeping
/// three axes), and halving them built the 871k dragon's tree 5-8% faster
/// for an SAH cost 0.06% higher (89.95 -> 90.00); below 128 it cost more
/// (90.13) for no further gain (measured).
const SMALL_BINNED: usize = 64;
const SMALL_BINS: usize = 8;
/// SAH cost of one node visit relative to one primitive test. On lavapipe a
/// visit (two child boxes, stack traffic, divergence) costs about two
/// watertight triangle tests: 2.0 renders the bunny and the 871k dragon 2%
/// faster than 1.0 with 40% fewer nodes, 0.5 is 5-8% slower (measured).
pub const TRAVERSAL_COST: f32 = 2.0;

/// A built hierarchy over primitives `0..n`.
#[derive(Clone, Debug, PartialEq)]
pub struct Bvh {
    /// Depth-first nodes; node 0 is the root.
    pub nodes: Vec<Node>,
    /// Primitive indices in leaf order: leaf `first..first + count` refers to
    /// `order[first..first + count]`. Flattening reorders primitives by it.
    pub order: Vec<u32>,
}

/// One primitive as the builder moves it: its box and index in one
/// contiguous 32-byte record (the index in the min corner's unused fourth
/// lane, as the bits of an f32: see [`INDEX_BIAS`]), partitioned in place:
/// no indirection through an index array while binning, and half the bytes
/// of a record that also stores its centroid (recomputed from the corners
/// where needed).
#[derive(Clone, Copy, Debug)]
struct Prim {
    min: Vec4,
    max: Vec4,
}

/// What a primitive's index is XORed with before its bits ride in a float
/// lane. The builder's vector arithmetic (centroids, bin coordinates) runs
/// over all four lanes, and an index's own bits below 2^23 make a denormal
/// float, which costs this CPU a slow path per operation: setting the
/// exponent's top bit makes every index below 2^30 a normal number (or an
/// infinity or NaN, both fast). Measured on the 871k dragon, one thread:
/// the tree 625 -> 480 ms, the same nodes.
const INDEX_BIAS: u32 = 0x4000_0000;

impl Prim {
    fn new(b: &Aabb, index: u32) -> Prim {
        Prim {
            min: b.min.extend(f32::from_bits(index ^ INDEX_BIAS)),
            max: b.max.extend(0.0),
        }
    }

    fn index(&self) -> u32 {
        self.min.w.to_bits() ^ INDEX_BIAS
    }

    /// Twice the centroid (the factor cancels in every use: bins and
    /// partitions compare centroids against centroid bounds built alike).
    fn centroid2(&self) -> Vec4 {
        self.min + self.max
    }
}

/// Subtrees over more primitives than this are built in parallel (rayon),
/// each into a node array of its own that the parent then appends: below
/// it the copy and task costs outweigh the parallel gain.
const PARALLEL_MIN: usize = 16_384;

/// Per axis, per bin: primitive count and their boxes' union (SIMD
/// vectors: a union is two instructions; the fourth lane is ignored).
#[derive(Clone, Copy)]
struct Bin {
    count: usize,
    min: Vec4,
    max: Vec4,
}

const EMPTY_BIN: Bin = Bin {
    count: 0,
    min: Vec4::INFINITY,
    max: Vec4::NEG_INFINITY,
};

impl Bin {
    fn add(&mut self, p: &Prim) {
        self.count += 1;
        self.min = self.min.min(p.min);
        self.max = self.max.max(p.max);
    }

    fn merge(self, o: Bin) -> Bin {
        Bin {
            count: self.count + o.count,
            min: self.min.min(o.min),
            max: self.max.max(o.max),
        }
    }

    fn bounds(&self) -> Aabb {
        Aabb {
            min: self.min.truncate(),
            max: self.max.truncate(),
        }
    }
}

/// Where a node splits: the binned plane (axis and first bin of the right
/// side) with the two sides' boxes.
struct Split {
    axis: usize,
    bin: usize,
    left: Aabb,
    right: Aabb,
}

/// Nodes over more primitives than this bin them in parallel chunks.
const PARALLEL_BINNING_MIN: usize = 65_536;

impl Bvh {
    /// Builds a binned-SAH BVH over primitive boxes (at least one) with
    /// leaves of at most `max_leaf` primitives (nodes of up to `SWEEP_MAX`
    /// primitives split by an exact sweep instead). Every axis is binned in one
    /// pass over contiguous primitive records, each side's box comes from
    /// its bins (no pass over the primitives to bound a child), and large
    /// subtrees are built in parallel; nodes are laid out depth-first in the
    /// same order whatever the thread count.
    pub fn build(bounds: &[Aabb], max_leaf: usize) -> Bvh {
        assert!(!bounds.is_empty(), "a BVH needs at least one primitive");
        let mut prims: Vec<Prim> = bounds.iter().enumerate().map(|(i, b)| Prim::new(b, i as u32)).collect();
        // Centroids are kept doubled (min + max) throughout.
        let (all, centroids) = prims.iter().fold((Aabb::EMPTY, Aabb::EMPTY), |(b, c), p| {
            (
                b.union(Aabb {
                    min: p.min.truncate(),
                    max: p.max.truncate(),
                }),
                c.grow(p.centroid2().truncate()),
            )
        });
        let mut nodes = Vec::with_capacity(bounds.len());
        build_node(&mut prims, 0, all, centroids, 0, max_leaf.max(1), &mut nodes);
        Bvh {
            nodes,
            order: prims.iter().map(Prim::index).collect(),
        }
    }

    /// A one-node "hierarchy": the root is a leaf holding everything.
    pub fn single_leaf(bounds: &[Aabb]) -> Bvh {
        assert!(!bounds.is_empty(), "a BVH needs at least one primitive");
        let b = bounds.iter().fold(Aabb::EMPTY, |acc, &b| acc.union(b));
        Bvh {
            nodes: vec![Node {
                min: b.min.to_array(),
                left_or_first: 0,
                max: b.max.to_array(),
                count: bounds.len() as u32,
            }],
            order: (0..bounds.len() as u32).collect(),
        }
    }

    /// The tree's SAH cost (Goldsmith & Salmon 1987; MacDonald & Booth
    /// 1990) in units of one primitive test: per node its area over the
    /// root's, times [`TRAVERSAL_COST`] for an interior node or its
    /// primitive count for a leaf. What the builder minimises greedily, so
    /// a deterministic measure of a build's quality, beside ray rates.
    pub fn sah_cost(&self) -> f64 {
        let area = |n: &Node| f64::from(n.bounds().area());
        let total: f64 = self
            .nodes
            .iter()
            .map(|n| {
                let weight = if n.count == 0 {
                    f64::from(TRAVERSAL_COST)
                } else {
                    f64::from(n.count)
                };
                weight * area(n)
            })
            .sum();
        total / area(&self.nodes[0]).max(f64::MIN_POSITIVE)
    }

    /// Deepest leaf (the root is depth 0).
    pub fn depth(&self) -> usize {
        fn go(nodes: &[Node], i: usize) -> usize {
            let n = &nodes[i];
            if n.count > 0 {
                0
            } else {
                1 + go(nodes, i + 1).max(go(nodes, n.left_or_first as usize))
            }
        }
        go(&self.nodes, 0)
    }
}

/// Appends to `out` the subtree over `prims` (which start at `offset` in the
/// final primitive order), bounded by `bounds` with centroids in
/// `centroids`; child indices are relative to `out`'s start.
fn build_node(
    prims: &mut [Prim],
    offset: usize,
    bounds: Aabb,
    centroids: Aabb,
    depth: usize,
    max_leaf: usize,
    out: &mut Vec<Node>,
) {
    let index = out.len();
    let n = prims.len();
    out.push(Node {
        min: bounds.min.to_array(),
        left_or_first: offset as u32,
        max: bounds.max.to_array(),
        count: n as u32,
    });
    if n == 1 || depth + 1 >= MAX_DEPTH {
        return;
    }
    // The binning's grid, which the partition below must share.
    let bins = if n < SMALL_BINNED { SMALL_BINS } else { BINS };
    let found = if n <= SWEEP_MAX {
        sweep_split(prims, bounds, max_leaf)
    } else if bins == SMALL_BINS {
        find_split::<SMALL_BINS>(prims, bounds, centroids, max_leaf)
    } else {
        find_split::<BINS>(prims, bounds, centroids, max_leaf)
    };
    let Some(split) = found else {
        return;
    };
    let (mid, centroids_left, centroids_right) = match split.axis {
        // All centroids coincide: no plane separates them.
        usize::MAX => (n / 2, centroids, centroids),
        // A sweep's split: `prims` are sorted along its axis, the first
        // `bin` of them go left; below SWEEP_MAX no child bins centroids.
        _ if n <= SWEEP_MAX => (split.bin, centroids, centroids),
        axis => {
            let (min, bin) = (centroids.min[axis], split.bin);
            let scale = bins as f32 / (centroids.max[axis] - min);
            match axis {
                0 => partition(prims, |c| bin_of(c.x, min, scale, bins) < bin),
                1 => partition(prims, |c| bin_of(c.y, min, scale, bins) < bin),
                _ => partition(prims, |c| bin_of(c.z, min, scale, bins) < bin),
            }
        }
    };
    let (left, right) = prims.split_at_mut(mid);
    let mut build_left = move |out: &mut Vec<Node>| {
        build_node(left, offset, split.left, centroids_left, depth + 1, max_leaf, out);
    };
    let mut build_right = move |out: &mut Vec<Node>| {
        let right_offset = offset + mid;
        build_node(
            right,
            right_offset,
            split.right,
            centroids_right,
            depth + 1,
            max_leaf,
            out,
        );
    };
    out[index].count = 0;
    if n >= PARALLEL_MIN {
        // The left subtree goes straight into `out`, where it lands anyway;
        // only the right one, built beside it, is copied after it.
        let ((), r) = rayon::join(
            || build_left(out),
            || {
                let mut r = Vec::new();
                build_right(&mut r);
                r
            },
        );
        out[index].left_or_first = out.len() as u32;
        append_shifted(out, &r);
    } else {
        build_left(out);
        out[index].left_or_first = out.len() as u32;
        build_right(out);
    }
}

/// Appends a subtree built on its own: its interior nodes' child indices
/// move by where it lands (leaves index primitives, which do not move).
fn append_shifted(out: &mut Vec<Node>, sub: &[Node]) {
    let base = out.len() as u32;
    out.extend(sub.iter().map(|n| Node {
        left_or_first: if n.count == 0 {
            n.left_or_first + base
        } else {
            n.left_or_first
        },
        ..*n
    }));
}

/// Nodes over at most this many primitives find their split by a full
/// sweep over the primitives sorted along each axis (exact SAH) instead of
/// binning: for small nodes the bins' fixed cost (48 bins to clear, fill and
/// sweep) dominates, and the sweep is exact.
const SWEEP_MAX: usize = 16;

/// The cheapest SAH split of a small set of `prims` by a sweep over each
/// axis's centroid order (MacDonald & Booth 1990), `None` when a leaf is
/// cheaper (and small enough). On return `prims` are sorted along the
/// split's axis, and the split's `bin` is how many of them go left.
fn sweep_split(prims: &mut [Prim], bounds: Aabb, max_leaf: usize) -> Option<Split> {
    let n = prims.len();
    // A split costs at least the traversal step: sets no larger than that
    // (and small enough for a leaf) stay leaves without a look.
    if n as f32 <= TRAVERSAL_COST && n <= max_leaf {
        return None;
    }
    let mut best: Option<(f32, usize, usize)> = None;
    let mut left_area = [0.0f32; SWEEP_MAX];
    // Per axis, the primitives' order along it as sort keys: the centroid
    // coordinate's bits made to order as unsigned integers, then the
    // position (ties go by position, so the order is the same every run).
    let mut keys = [[0u64; SWEEP_MAX]; 3];
    for (axis, keys) in keys.iter_mut().enumerate() {
        for (k, p) in prims.iter().enumerate() {
            keys[k] = u64::from(ordered_bits(p.centroid2()[axis])) << 8 | k as u64;
        }
        let keys = &mut keys[..n];
        keys.sort_unstable();
        let mut acc = EMPTY_BIN;
        for (k, &key) in keys.iter().enumerate().take(n - 1) {
            acc.add(&prims[(key & 0xff) as usize]);
            left_area[k] = acc.bounds().area();
        }
        let mut right = EMPTY_BIN;
        for k in (1..n).rev() {
            right.add(&prims[(keys[k] & 0xff) as usize]);
            // k primitives on the left, n - k on the right.
            let cost = left_area[k - 1] * k as f32 + right.bounds().area() * (n - k) as f32;
            if best.is_none_or(|b| cost < b.0) {
                best = Some((cost, axis, k));
            }
        }
    }
    let (cost, axis, mid) = best?;
    let split_cost = TRAVERSAL_COST + cost / bounds.area().max(f32::MIN_POSITIVE);
    if split_cost >= n as f32 && n <= max_leaf {
        return None;
    }
    // Reorder the primitives along the chosen axis; bound both sides.
    let mut sorted = [Prim {
        min: Vec4::ZERO,
        max: Vec4::ZERO,
    }; SWEEP_MAX];
    for (s, &key) in sorted.iter_mut().zip(&keys[axis][..n]) {
        *s = prims[(key & 0xff) as usize];
    }
    prims.copy_from_slice(&sorted[..n]);
    let side = |ps: &[Prim]| {
        ps.iter()
            .fold(EMPTY_BIN, |mut b, p| {
                b.add(p);
                b
            })
            .bounds()
    };
    Some(Split {
        axis,
        bin: mid,
        left: side(&prims[..mid]),
        right: side(&prims[mid..]),
    })
}

/// A float's bits, mapped so that unsigned order is the float's order
/// (`total_cmp`'s: negatives flipped whole, positives above them).
fn ordered_bits(x: f32) -> u32 {
    let b = x.to_bits();
    if b >> 31 == 1 {
        !b
    } else {
        b | 0x8000_0000
    }
}

/// The bin of a centroid coordinate `c` on an axis starting at `min`, of
/// `bins` bins `1 / scale` wide.
fn bin_of(c: f32, min: f32, scale: f32, bins: usize) -> usize {
    (((c - min) * scale) as usize).min(bins - 1)
}

/// The cheapest binned-SAH split of `prims` (`B` bins per axis) over all
/// three axes, from one pass; `None` when a leaf is cheaper (and small
/// enough). When every centroid coincides, a median split (axis
/// `usize::MAX`) of a set too big for a leaf.
fn find_split<const B: usize>(prims: &[Prim], bounds: Aabb, centroids: Aabb, max_leaf: usize) -> Option<Split> {
    let n = prims.len();
    let extent = centroids.max - centroids.min;
    let scale = Vec3::splat(B as f32) / extent;
    let bin_all = |chunk: &[Prim]| {
        let mut bins = [[EMPTY_BIN; B]; 3];
        for p in chunk {
            let k = ((p.centroid2() - centroids.min.extend(0.0)) * scale.extend(0.0)).as_uvec4();
            for axis in 0..3 {
                bins[axis][(k[axis] as usize).min(B - 1)].add(p);
            }
        }
        bins
    };
    let bins = if n >= PARALLEL_BINNING_MIN {
        use rayon::prelude::*;
        prims.par_chunks(PARALLEL_BINNING_MIN / 4).map(bin_all).reduce(
            || [[EMPTY_BIN; B]; 3],
            |a, b| std::array::from_fn(|axis| std::array::from_fn(|k| a[axis][k].merge(b[axis][k]))),
        )
    } else {
        bin_all(prims)
    };
    let mut best: Option<(f32, Split)> = None;
    for (axis, bins) in bins.iter().enumerate() {
        if extent[axis] <= 0.0 {
            continue;
        }
        // Sweep: each prefix's box and count, then each suffix's.
        let mut prefix = [EMPTY_BIN; B];
        let mut acc = EMPTY_BIN;
        for k in 0..B {
            acc = acc.merge(bins[k]);
            prefix[k] = acc;
        }
        let mut acc = EMPTY_BIN;
        for k in (1..B).rev() {
            acc = acc.merge(bins[k]);
            let left = prefix[k - 1];
            if left.count == 0 || acc.count == 0 {
                continue;
            }
            let cost = left.bounds().area() * left.count as f32 + acc.bounds().area() * acc.count as f32;
            if best.as_ref().is_none_or(|(c, _)| cost < *c) {
                let split = Split {
                    axis,
                    bin: k,
                    left: left.bounds(),
                    right: acc.bounds(),
                };
                best = Some((cost, split));
            }
        }
    }
    match best {
        Some((cost, split)) => {
            let split_cost = TRAVERSAL_COST + cost / bounds.area().max(f32::MIN_POSITIVE);
            (split_cost < n as f32 || n > max_leaf).then_some(split)
        }
        None if n <= max_leaf => None,
        None => {
            // Coincident centroids: halves with the same boxes.
            Some(Split {
                axis: usize::MAX,
                bin: 0,
                left: bounds,
                right: bounds,
            })
        }
    }
}

/// Partitions `prims` in place, those whose (doubled) centroid `left`
/// accepts first; returns their count and both sides' centroid boxes
/// (gathered on the way, so no child needs a pass of its own to bound its
/// centroids). Hoare's scheme: each primitive is tested once and only
/// misplaced pairs move (one swap per pair, where Lomuto's swaps every
/// left primitive); `left` is one closure per axis at the call, so the
/// coordinate is a fixed lane.
fn partition(prims: &mut [Prim], left: impl Fn(Vec4) -> bool) -> (usize, Aabb, Aabb) {
    let (mut cl, mut cr) = (
        (Vec4::INFINITY, Vec4::NEG_INFINITY),
        (Vec4::INFINITY, Vec4::NEG_INFINITY),
    );
    // From both ends inwards.
    let (mut i, mut j) = (0, prims.len());
    loop {
        while i < j {
            let c = prims[i].centroid2();
            if !left(c) {
                break;
            }
            cl = (cl.0.min(c), cl.1.max(c));
            i += 1;
        }
        while i < j {
            let c = prims[j - 1].centroid2();
            if left(c) {
                break;
            }
            cr = (cr.0.min(c), cr.1.max(c));
            j -= 1;
        }
        if i >= j {
            break;
        }
        // prims[i] goes right, prims[j - 1] left.
        prims.swap(i, j - 1);
        let (a, b) = (prims[i].centroid2(), prims[j - 1].centroid2());
        cl = (cl.0.min(a), cl.1.max(a));
        cr = (cr.0.min(b), cr.1.max(b));
        i += 1;
        j -= 1;
    }
    let aabb = |(min, max): (Vec4, Vec4)| Aabb {
        min: min.truncate(),
        max: max.truncate(),
    };
    (i, aabb(cl), aabb(cr))
}

/// A ray for the CPU twin.
#[derive(Clone, Copy, Debug)]
pub struct CpuRay {
    pub origin: Vec3,
    pub dir: Vec3,
}

/// Reciprocal direction with zero components replaced by a tiny signed
/// value, as the shader does (WGSL may not produce infinities).
pub fn safe_inverse(d: Vec3) -> Vec3 {
    let fix = |c: f32| if c.abs() < 1e-30 { 1e-30f32.copysign(c) } else { c };
    Vec3::new(1.0 / fix(d.x), 1.0 / fix(d.y), 1.0 / fix(d.z))
}

/// Slab test; `t_far` is padded by 1 + 2γ₃ (Ize, "Robust BVH Ray
/// Traversal", JCGT 2(2), 2013) so rounding never culls a box the watertight
/// triangle test would hit. Returns the entry distance or `None`.
pub fn slab(node: &Node, origin: Vec3, inv_dir: Vec3, t_max: f32) -> Option<f32> {
    let t0 = (Vec3::from(node.min) - origin) * inv_dir;
    let t1 = (Vec3::from(node.max) - origin) * inv_dir;
    let near = t0.min(t1).max_element().max(0.0);
    let far = t0.max(t1).min_element() * BOX_PAD;
    (near <= far && near < t_max).then_some(near)
}

/// 1 + 2γ₃ with γₙ = nε/(1 − nε), ε = 2⁻²⁴.
pub const BOX_PAD: f32 = 1.000_000_4;

/// The CPU twin of the shader's closest-hit traversal: near child first,
/// iterative with a fixed stack. `test(primitive, t_max)` returns a hit
/// distance below `t_max` or `None`. Returns (primitive in original order, t).
pub fn closest_hit(bvh: &Bvh, ray: &CpuRay, mut test: impl FnMut(u32, f32) -> Option<f32>) -> Option<(u32, f32)> {
    let inv = safe_inverse(ray.dir);
    let mut best: Option<(u32, f32)> = None;
    let mut t_max = f32::MAX;
    slab(&bvh.nodes[0], ray.origin, inv, t_max)?;
    let mut stack = [0u32; MAX_DEPTH];
    let mut sp = 0;
    let mut node = 0usize;
    loop {
        let n = &bvh.nodes[node];
        if n.count > 0 {
            for k in n.left_or_first..n.left_or_first + n.count {
                let prim = bvh.order[k as usize];
                if let Some(t) = test(prim, t_max) {
                    if t < t_max {
                        t_max = t;
                        best = Some((prim, t));
                    }
                }
            }
        } else {
            let (l, r) = (node + 1, n.left_or_first as usize);
            let tl = slab(&bvh.nodes[l], ray.origin, inv, t_max);
            let tr = slab(&bvh.nodes[r], ray.origin, inv, t_max);
            match (tl, tr) {
                (Some(a), Some(b)) => {
                    let (near, far) = if a <= b { (l, r) } else { (r, l) };
                    stack[sp] = far as u32;
                    sp += 1;
                    node = near;
                    continue;
                }
                (Some(_), None) => {
                    node = l;
                    continue;
                }
                (None, Some(_)) => {
                    node = r;
                    continue;
                }
                (None, None) => {}
            }
        }
        if sp == 0 {
            return best;
        }
        sp -= 1;
        node = stack[sp] as usize;
    }
}
