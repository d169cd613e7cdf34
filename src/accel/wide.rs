//! 4-wide BVH: the binary SAH tree of [`super::bvh`] collapsed so that each
//! node holds up to four child boxes side by side (struct-of-arrays, one
//! `vec4` per bound) with each child's reference: another node, or a leaf's
//! primitive range stored in place. A visit loads one 128-byte node and
//! tests four boxes with vector arithmetic; a binary tree needs twice the
//! visits, each loading two 32-byte children and a node to learn its
//! children's leaf ranges. Collapsing follows the usual greedy rule (Wald,
//! Benthin & Boulos, "Getting Rid of Packets", RT 2008; Ylitie, Karras &
//! Laine 2017 collapse to 8 the same way): a node's binary descendants are
//! opened, largest surface area first, until it has four children. Also the
//! CPU twin of the shader's wide traversal, for tests.

use glam::Vec3;

use super::bvh::{safe_inverse, Aabb, Bvh, BvhNode, CpuRay, BOX_PAD};
use crate::gpu::constants::NONE;
use crate::gpu::GpuWideNode;

/// Children per node.
pub const WIDTH: usize = 4;

/// The wide nodes of `bvh`, root first, depth-first. A binary tree that is
/// one leaf becomes a root with that leaf as its only child.
pub fn collapse(bvh: &Bvh) -> Vec<GpuWideNode> {
    let mut out = Vec::with_capacity(bvh.nodes.len() / 3 + 1);
    let root = &bvh.nodes[0];
    if root.count > 0 {
        let mut node = empty_node();
        set_child(&mut node, 0, root);
        out.push(node);
    } else {
        wide_node(&bvh.nodes, 0, &mut out);
    }
    out
}

/// A node with no children: each slot's reference is NONE and its box
/// empty (never tested: the traversal skips NONE slots).
fn empty_node() -> GpuWideNode {
    GpuWideNode {
        child: [NONE; WIDTH],
        ..Default::default()
    }
}

/// Writes the box and, for a leaf, the primitive range of binary `n` into
/// slot `slot`; an interior child's reference is set by the caller.
fn set_child(node: &mut GpuWideNode, slot: usize, n: &BvhNode) {
    node.min_x[slot] = n.min[0];
    node.min_y[slot] = n.min[1];
    node.min_z[slot] = n.min[2];
    node.max_x[slot] = n.max[0];
    node.max_y[slot] = n.max[1];
    node.max_z[slot] = n.max[2];
    node.child[slot] = n.left_or_first;
    node.count[slot] = n.count;
}

fn area(n: &BvhNode) -> f32 {
    Aabb {
        min: Vec3::from(n.min),
        max: Vec3::from(n.max),
    }
    .area()
}

/// Appends the wide node standing for binary interior node `i` and,
/// depth-first, those of its interior children; returns its index.
fn wide_node(nodes: &[BvhNode], i: usize, out: &mut Vec<GpuWideNode>) -> u32 {
    let n = &nodes[i];
    let mut children = vec![i + 1, n.left_or_first as usize];
    // Open the interior child of largest surface area until four.
    while children.len() < WIDTH {
        let Some(k) = (0..children.len())
            .filter(|&k| nodes[children[k]].count == 0)
            .max_by(|&a, &b| area(&nodes[children[a]]).total_cmp(&area(&nodes[children[b]])))
        else {
            break;
        };
        let c = children.remove(k);
        children.insert(k, nodes[c].left_or_first as usize);
        children.insert(k, c + 1);
    }
    let index = out.len();
    out.push(empty_node());
    for (slot, &c) in children.iter().enumerate() {
        let mut node = out[index];
        set_child(&mut node, slot, &nodes[c]);
        out[index] = node;
        if nodes[c].count == 0 {
            let child = wide_node(nodes, c, out);
            out[index].child[slot] = child;
        }
    }
    index as u32
}

/// Entry distances of the ray into the node's four boxes (T_INFINITY where
/// it misses or the slot is empty), as the shader's `slab4` computes them.
pub fn slab4(node: &GpuWideNode, origin: Vec3, inv_dir: Vec3, t_max: f32) -> [f32; WIDTH] {
    std::array::from_fn(|c| {
        if node.child[c] == NONE {
            return f32::MAX;
        }
        let lo = Vec3::new(node.min_x[c], node.min_y[c], node.min_z[c]);
        let hi = Vec3::new(node.max_x[c], node.max_y[c], node.max_z[c]);
        let t0 = (lo - origin) * inv_dir;
        let t1 = (hi - origin) * inv_dir;
        let near = t0.min(t1).max_element().max(0.0);
        let far = t0.max(t1).min_element() * BOX_PAD;
        if near <= far && near < t_max {
            near
        } else {
            f32::MAX
        }
    })
}

/// The CPU twin of the shader's wide closest-hit traversal: leaves of a
/// node tested when it is visited, interior children visited nearest
/// first. `order` maps leaf positions to primitives; `test(primitive,
/// t_max)` returns a hit distance below `t_max`. Returns (primitive, t).
pub fn closest_hit(
    nodes: &[GpuWideNode],
    order: &[u32],
    ray: &CpuRay,
    mut test: impl FnMut(u32, f32) -> Option<f32>,
) -> Option<(u32, f32)> {
    let inv = safe_inverse(ray.dir);
    let mut best: Option<(u32, f32)> = None;
    let mut t_max = f32::MAX;
    let mut stack = Vec::new();
    let mut index = 0u32;
    loop {
        let node = &nodes[index as usize];
        let near = slab4(node, ray.origin, inv, t_max);
        for c in 0..WIDTH {
            if near[c] < t_max && node.count[c] > 0 {
                for k in node.child[c]..node.child[c] + node.count[c] {
                    let prim = order[k as usize];
                    if let Some(t) = test(prim, t_max) {
                        if t < t_max {
                            t_max = t;
                            best = Some((prim, t));
                        }
                    }
                }
            }
        }
        let mut inner: Vec<(f32, u32)> = (0..WIDTH)
            .filter(|&c| near[c] < t_max && node.count[c] == 0)
            .map(|c| (near[c], node.child[c]))
            .collect();
        inner.sort_by(|a, b| b.0.total_cmp(&a.0));
        match inner.pop() {
            Some((_, next)) => {
                stack.extend(inner.iter().map(|&(_, c)| c));
                index = next;
            }
            None => match stack.pop() {
                Some(next) => index = next,
                None => return best,
            },
        }
    }
}
