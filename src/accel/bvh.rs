//! Bounding volume hierarchy: built on the host with binned SAH (Wald, "On
//! fast Construction of SAH-based Bounding Volume Hierarchies", IEEE RT 2007),
//! flattened depth-first into 32-byte nodes (a node's left child follows it;
//! its right child index is stored), and a CPU twin of the shader's traversal
//! used by tests to check the GPU against brute force.

use glam::Vec3;

use crate::gpu::GpuBvhNode;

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
}

/// Tree depth limit; the shader's traversal stack has this many slots, and a
/// depth-first traversal never holds more than one entry per level.
pub const MAX_DEPTH: usize = 64;
/// Most triangles in one leaf (SAH picks smaller leaves when cheaper).
pub const MAX_LEAF: usize = 8;
/// SAH bins per axis (Wald 2007 finds 16 within a few percent of a full sweep).
const BINS: usize = 16;
/// SAH cost of one node visit relative to one primitive test. On lavapipe a
/// visit (two child boxes, stack traffic, divergence) costs about two
/// watertight triangle tests: 2.0 renders the bunny and the 871k dragon 2%
/// faster than 1.0 with 40% fewer nodes, 0.5 is 5-8% slower (measured).
const TRAVERSAL_COST: f32 = 2.0;

/// A built hierarchy over primitives `0..n`.
#[derive(Clone, Debug, PartialEq)]
pub struct Bvh {
    /// Depth-first nodes; node 0 is the root.
    pub nodes: Vec<GpuBvhNode>,
    /// Primitive indices in leaf order: leaf `first..first + count` refers to
    /// `order[first..first + count]`. Flattening reorders primitives by it.
    pub order: Vec<u32>,
}

struct Builder<'a> {
    bounds: &'a [Aabb],
    max_leaf: usize,
    centroids: Vec<Vec3>,
    order: Vec<u32>,
    nodes: Vec<GpuBvhNode>,
}

impl Bvh {
    /// Builds a binned-SAH BVH over primitive boxes (at least one) with
    /// leaves of at most `max_leaf` primitives.
    pub fn build(bounds: &[Aabb], max_leaf: usize) -> Bvh {
        assert!(!bounds.is_empty(), "a BVH needs at least one primitive");
        let mut b = Builder {
            bounds,
            max_leaf: max_leaf.max(1),
            centroids: bounds.iter().map(|b| b.center()).collect(),
            order: (0..bounds.len() as u32).collect(),
            nodes: Vec::with_capacity(2 * bounds.len() / 2 + 1),
        };
        b.node(0, bounds.len(), 0);
        Bvh {
            nodes: b.nodes,
            order: b.order,
        }
    }

    /// A one-node "hierarchy": the root is a leaf holding everything.
    pub fn single_leaf(bounds: &[Aabb]) -> Bvh {
        assert!(!bounds.is_empty(), "a BVH needs at least one primitive");
        let b = bounds.iter().fold(Aabb::EMPTY, |acc, &b| acc.union(b));
        Bvh {
            nodes: vec![GpuBvhNode {
                min: b.min.to_array(),
                left_or_first: 0,
                max: b.max.to_array(),
                count: bounds.len() as u32,
            }],
            order: (0..bounds.len() as u32).collect(),
        }
    }

    /// Deepest leaf (the root is depth 0).
    pub fn depth(&self) -> usize {
        fn go(nodes: &[GpuBvhNode], i: usize) -> usize {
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

impl Builder<'_> {
    /// Appends the subtree over `order[start..end]`; returns its node index.
    fn node(&mut self, start: usize, end: usize, depth: usize) -> usize {
        let index = self.nodes.len();
        let items = &self.order[start..end];
        let bounds = items.iter().fold(Aabb::EMPTY, |b, &i| b.union(self.bounds[i as usize]));
        self.nodes.push(GpuBvhNode {
            min: bounds.min.to_array(),
            left_or_first: start as u32,
            max: bounds.max.to_array(),
            count: (end - start) as u32,
        });
        let n = end - start;
        if n == 1 || depth + 1 >= MAX_DEPTH {
            return index;
        }
        let Some(mid) = self.split(start, end, bounds) else {
            return index;
        };
        // Interior: left child is next, right child's index is stored.
        self.node(start, mid, depth + 1);
        let right = self.node(mid, end, depth + 1);
        self.nodes[index].left_or_first = right as u32;
        self.nodes[index].count = 0;
        index
    }

    /// Partitions `order[start..end]` at the cheapest binned-SAH plane and
    /// returns the split point, or `None` when a leaf is cheaper (and small
    /// enough). Coincident centroids fall back to a median split.
    fn split(&mut self, start: usize, end: usize, bounds: Aabb) -> Option<usize> {
        let n = end - start;
        let cb = self.order[start..end]
            .iter()
            .fold(Aabb::EMPTY, |b, &i| b.grow(self.centroids[i as usize]));
        let extent = cb.max - cb.min;
        let mut best: Option<(f32, usize, f32)> = None; // (cost, axis, plane)
        for axis in 0..3 {
            if extent[axis] <= 0.0 {
                continue;
            }
            let mut counts = [0usize; BINS];
            let mut boxes = [Aabb::EMPTY; BINS];
            let scale = BINS as f32 / extent[axis];
            let bin_of = |c: Vec3| (((c[axis] - cb.min[axis]) * scale) as usize).min(BINS - 1);
            for &i in &self.order[start..end] {
                let k = bin_of(self.centroids[i as usize]);
                counts[k] += 1;
                boxes[k] = boxes[k].union(self.bounds[i as usize]);
            }
            // Sweep: area·count to the left of each plane, then to the right.
            let mut left = [0.0f32; BINS];
            let (mut acc_box, mut acc_n) = (Aabb::EMPTY, 0);
            for k in 0..BINS - 1 {
                acc_box = acc_box.union(boxes[k]);
                acc_n += counts[k];
                left[k] = acc_box.area() * acc_n as f32;
            }
            let (mut acc_box, mut acc_n) = (Aabb::EMPTY, 0);
            for k in (1..BINS).rev() {
                acc_box = acc_box.union(boxes[k]);
                acc_n += counts[k];
                let left_n = n - acc_n;
                if left_n == 0 || acc_n == 0 {
                    continue;
                }
                let cost = left[k - 1] + acc_box.area() * acc_n as f32;
                if best.is_none_or(|(c, _, _)| cost < c) {
                    best = Some((cost, axis, cb.min[axis] + k as f32 / scale));
                }
            }
        }
        let area = bounds.area().max(f32::MIN_POSITIVE);
        match best {
            Some((cost, axis, plane)) => {
                let split_cost = TRAVERSAL_COST + cost / area;
                if split_cost >= n as f32 && n <= self.max_leaf {
                    return None;
                }
                let centroids = &self.centroids;
                let mid = start + partition(&mut self.order[start..end], |&i| centroids[i as usize][axis] < plane);
                // Floating-point binning can put every centroid on one side.
                if mid == start || mid == end {
                    return Some(start + n / 2);
                }
                Some(mid)
            }
            // All centroids coincide: no plane separates them.
            None if n <= self.max_leaf => None,
            None => Some(start + n / 2),
        }
    }
}

/// In-place partition; returns how many satisfy `pred` (moved to the front).
fn partition<T>(items: &mut [T], pred: impl Fn(&T) -> bool) -> usize {
    let mut k = 0;
    for i in 0..items.len() {
        if pred(&items[i]) {
            items.swap(i, k);
            k += 1;
        }
    }
    k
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
pub fn slab(node: &GpuBvhNode, origin: Vec3, inv_dir: Vec3, t_max: f32) -> Option<f32> {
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
