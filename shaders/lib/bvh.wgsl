// BVH traversal (the CPU twin is closest_hit in src/accel/bvh.rs):
// iterative with a fixed private stack, near child first, and an any-hit
// early exit for shadow rays. One routine serves both BVHs; `kind` says
// which primitive array the leaves index. With instancing, a top-level BVH
// over placements leads to each placement's bottom-level one
// (traverse_instances).

#import types
#import scene
#import triangle
#ifdef SPHERES
#import sphere
#endif
#ifdef INDEX_MATCHED
#import matched
#import material
#endif

#ifdef BVH
// The build caps depth at 64 and a depth-first walk holds at most one
// deferred node per level.
const BVH_STACK: u32 = 64u;
// t_far padding 1 + 2γ₃ (Ize, "Robust BVH Ray Traversal", JCGT 2(2), 2013):
// rounding in the slab test never culls a box the triangle test would hit.
const BOX_PAD: f32 = 1.0000004;
// The same for a quantised box, whose distances a + u·step take up to
// seven roundings (two in a, three in step, the product and the sum; the
// integer u converts exactly): 1 + 2γ₇.
const QBOX_PAD: f32 = 1.000001;

// The traversal stack, per invocation. A private-space variable is
// zero-filled once per invocation; a function-local array would be
// zero-filled (as WGSL requires) on every ray, which costs more than the
// traversal of a small tree.
var<private> bvh_stack: array<u32, BVH_STACK>;

// 1/d with zero components replaced by a tiny signed value: WGSL need not
// produce infinities, so 1/0 is avoided.
fn safe_inverse(d: vec3<f32>) -> vec3<f32> {
    let tiny = select(vec3<f32>(1e-30), vec3<f32>(-1e-30), d < vec3<f32>(0.0));
    return 1.0 / select(d, tiny, abs(d) < vec3<f32>(1e-30));
}

// Entry distance of the ray into the box [lo, hi] within [0, t_max), or
// T_INFINITY when it misses.
fn slab(lo: vec3<f32>, hi: vec3<f32>, origin: vec3<f32>, inv_dir: vec3<f32>, t_max: f32) -> f32 {
    return slab_entry((lo - origin) * inv_dir, (hi - origin) * inv_dir, BOX_PAD, t_max);
}

// The slab test's end: a box's per-axis distances t0, t1 to its two planes
// give the entry distance within [0, t_max), or T_INFINITY; `pad` widens
// the far end for the rounding that made them.
fn slab_entry(t0: vec3<f32>, t1: vec3<f32>, pad: f32, t_max: f32) -> f32 {
    let lo = min(t0, t1);
    let hi = max(t0, t1);
    let near = max(max(lo.x, max(lo.y, lo.z)), 0.0);
    let far = min(hi.x, min(hi.y, hi.z)) * pad;
    return select(T_INFINITY, near, near <= far && near < t_max);
}

// Entry distance into a node's quantised box (append_quantised in
// src/flatten.rs: 16-bit fractions u/65535 of the root's box, packed in its
// `min` fields) within [0, t_max), or T_INFINITY. `a` is the root box's
// corner in ray distances, (min − o)/d, and `step` one 65535th of its
// extent, (max − min)/d/65535, so a coordinate u of the box is at
// t = a + u·step: three words and six multiply-adds instead of six words
// and six multiplies (the words cost on lavapipe: BENCHMARKS.md, issue 9),
// the integers converted exactly, the 1/65535 scale paid once per ray.
fn qslab(packed: vec3<f32>, a: vec3<f32>, step: vec3<f32>, t_max: f32) -> f32 {
    let w = bitcast<vec3<u32>>(packed);
    // Words (x_lo | y_lo << 16), (z_lo | x_hi << 16), (y_hi | z_hi << 16).
    let low = vec3<f32>(w & vec3<u32>(0xffffu));
    let high = vec3<f32>(w >> vec3<u32>(16u));
    let lo = vec3<f32>(low.x, high.x, low.y);
    let hi = vec3<f32>(high.y, low.z, high.z);
    return slab_entry(a + lo * step, a + hi * step, QBOX_PAD, t_max);
}

// Tests primitives first .. first + count of `kind` against the ray,
// shrinking hit.t; with `any_hit`, returns true at the first hit.
fn test_leaf(ray: Ray, frame: RayFrame, first: u32, count: u32, kind: u32, hit: ptr<function, Hit>, any_hit: bool) -> bool {
    var found = false;
    // Self-exclusion: the primitive the ray was spawned from (Ray.source).
    let source_kind = select(PRIM_SPHERE, PRIM_TRIANGLE, (ray.source & 1u) != 0u);
    let self_index = select(NONE, ray.source >> 2u, ray.source != NONE && source_kind == kind);
    for (var i = first; i < first + count; i++) {
        var t = T_INFINITY;
        var bary = vec2<f32>(0.0);
#ifdef SPHERES
#ifndef INLINE_SPHERES
        if kind == PRIM_SPHERE {
            // Leaving a sphere outward: it cannot be met again; entering it:
            // only its far side. Branch-free: a branch around the test costs
            // more than the test on SIMD hardware (measured on lavapipe).
            let is_self = i == self_index;
            let s = sphere_at(i);
            let r = intersect_sphere(ray, s.center, s.radius, (*hit).t, is_self, true);
            t = select(r, T_INFINITY, is_self && (ray.source & 2u) == 0u);
        }
#endif
#endif
#ifdef TRIANGLES
        if kind == PRIM_TRIANGLE {
            // A ray leaving a triangle's plane never meets it again.
            let tri = triangle_at(i);
            let r = intersect_triangle(frame, tri.v0, tri.v1, tri.v2, (*hit).t);
            t = select(r.x, T_INFINITY, i == self_index);
            bary = r.yz;
        }
#endif
        if t < (*hit).t {
#ifdef INDEX_MATCHED
            // Shadow rays pass index-matched glass, taking on its tint
            // (each primitive is tested at most once per query, so the
            // product counts every crossing once).
            if any_hit {
#ifdef INSTANCES
                let m = material_at(prim_material(kind, i, traversed_instance));
#else
                let m = material_at(prim_material(kind, i, NONE));
#endif
                if index_matched(m) {
                    shadow_tint *= m.albedo;
#ifdef SPHERES
                    // A sphere is crossed twice when its far root, another
                    // than the one found, is in range too.
                    if kind == PRIM_SPHERE {
                        let s = sphere_at(i);
                        let far = intersect_sphere(ray, s.center, s.radius, (*hit).t, true, true);
                        if far < (*hit).t && far != t {
                            shadow_tint *= m.albedo;
                        }
                    }
#endif
                    continue;
                }
            }
#endif
            *hit = Hit(t, i, kind, bary, NONE);
            found = true;
            if any_hit {
                return true;
            }
        }
    }
    return found;
}

// Tests the primitives of the BVH rooted at `root` (leaves index spheres or
// triangles by `kind`), shrinking hit.t. With `any_hit`, returns true at the
// first hit below hit.t; otherwise returns whether anything was hit.
fn traverse(ray: Ray, root: u32, kind: u32, hit: ptr<function, Hit>, any_hit: bool) -> bool {
#ifdef TRIANGLES
    let frame = ray_frame(ray);
#else
    let frame = RayFrame();
#endif
    // The root's two slots: its exact corners (and its link).
    let root_node = node_at(root);
    let root_max = node_at(root + 1u).min;
    let root_link = root_node.left_or_first;
    // A root leaf (a handful of spheres): test them, no box, no stack.
    if (root_link & LINK_COUNT_MASK) != 0u {
        return test_leaf(ray, frame, root_link >> LINK_SHIFT, root_link & LINK_COUNT_MASK, kind, hit, any_hit);
    }
    let inv_dir = safe_inverse(ray.dir);
    if slab(root_node.min, root_max, ray.origin, inv_dir, (*hit).t) == T_INFINITY {
        return false;
    }
    // The other nodes' boxes are 16-bit fractions of the root's: in ray
    // distances, t = a + u·b per axis for a 16-bit coordinate u.
    let a = (root_node.min - ray.origin) * inv_dir;
    let b = (root_max - root_node.min) * inv_dir / 65535.0;
    return traverse_tree(ray, a, b, frame, root, kind, hit, any_hit);
}

// The inner loop of while-while traversal (Aila & Laine, "Understanding
// the Efficiency of Ray Traversal on GPUs", HPG 2009): steps from `link`
// through interior nodes, nearer child first, the other deferred on the
// stack, until `link` is a leaf (true) or nothing is left to visit (false).
// On SIMD hardware, where a branch some lanes take costs every lane, lanes
// traverse together and test leaves together, instead of every step paying
// for both the box tests and the triangle tests. `a` and `b` are the
// ray's quantised-box terms (traverse), `t` its current end.
fn descend(link: ptr<function, u32>, sp: ptr<function, u32>, a: vec3<f32>, b: vec3<f32>, t: f32) -> bool {
    loop {
        if (*link & LINK_COUNT_MASK) != 0u {
            return true;
        }
        // The children side by side (32 bytes, flatten's append_nodes); a
        // child's box and its own link share its texel. The stack holds
        // the deferred nodes' links (from the texels their boxes came in),
        // not their indices: a pop needs no fetch.
        let left = *link >> LINK_SHIFT;
        let l = node_at(left);
        let r = node_at(left + 1u);
        let t_left = qslab(l.min, a, b, t);
        let t_right = qslab(r.min, a, b, t);
        if t_left != T_INFINITY && t_right != T_INFINITY {
            // Both: visit the nearer first, defer the other.
            let near_left = t_left <= t_right;
            *link = select(r.left_or_first, l.left_or_first, near_left);
            bvh_stack[*sp] = select(l.left_or_first, r.left_or_first, near_left);
            *sp = min(*sp + 1u, BVH_STACK - 1u);
        } else if t_left != T_INFINITY {
            *link = l.left_or_first;
        } else if t_right != T_INFINITY {
            *link = r.left_or_first;
        } else {
            if *sp == 0u {
                return false;
            }
            *sp -= 1u;
            *link = bvh_stack[*sp];
        }
    }
    return false;
}

// While-while traversal (descend, then the leaf found) of the tree below
// `root`, whose box the ray enters.
fn traverse_tree(
    ray: Ray,
    a: vec3<f32>,
    b: vec3<f32>,
    frame: RayFrame,
    root: u32,
    kind: u32,
    hit: ptr<function, Hit>,
    any_hit: bool,
) -> bool {
    var sp = 0u;
    var link = node_at(root).left_or_first;
    var found = false;
    loop {
        if !descend(&link, &sp, a, b, (*hit).t) {
            break;
        }
        if test_leaf(ray, frame, link >> LINK_SHIFT, link & LINK_COUNT_MASK, kind, hit, any_hit) {
            found = true;
            if any_hit {
                return true;
            }
        }
        if sp == 0u {
            break;
        }
        sp -= 1u;
        link = bvh_stack[sp];
    }
    return found;
}

#ifdef PAIRED_WALK
// Two queries of the triangle BVH in one walk: whether anything (but
// index-matched glass) lies on `shadow` before `t_max` (when `walk_shadow`),
// then `ray`'s closest hit below hit.t (when `walk_ray`); returns the first
// answer and shrinks *hit for the second. The path integrator defers each
// step's shadow ray to the next step to walk it so (path_step), and the
// kernel has one walk of the tree where it had two: a SIMD group walks for
// as long as its slowest lane, so one loop pays for the longest sum of a
// lane's two walks instead of the longest of each, and lavapipe compiles
// one loop nest instead of two (fig10 +13-22%, the dragon about +7%;
// BENCHMARKS.md, issue 9). Both rays' terms are set up before the loop:
// code run at the switch would run, under a mask, at every leaf.
fn traverse_pair(shadow: Ray, t_max: f32, walk_shadow: bool, ray: Ray, walk_ray: bool, hit: ptr<function, Hit>) -> bool {
    // The root's two slots: its exact corners (and its link).
    let root_node = node_at(0u);
    let root_max = node_at(1u).min;
    let ray_tri_frame = ray_frame(ray);
    let ray_inv = safe_inverse(ray.dir);
    let ray_on = walk_ray && slab(root_node.min, root_max, ray.origin, ray_inv, (*hit).t) != T_INFINITY;
    let shadow_inv = safe_inverse(shadow.dir);
    let shadow_on = walk_shadow && slab(root_node.min, root_max, shadow.origin, shadow_inv, t_max) != T_INFINITY;
    // The query being walked: the shadow ray's first, if it enters the box.
    var any_hit = shadow_on;
    var cur_ray = ray;
    var frame = ray_tri_frame;
    var cur = *hit;
    if shadow_on {
        cur_ray = shadow;
        frame = ray_frame(shadow);
        cur = no_hit(t_max);
    }
    let inv = select(ray_inv, shadow_inv, shadow_on);
    var a = (root_node.min - cur_ray.origin) * inv;
    var b = (root_max - root_node.min) * inv / 65535.0;
    let ray_a = (root_node.min - ray.origin) * ray_inv;
    let ray_b = (root_max - root_node.min) * ray_inv / 65535.0;
    var blocked = false;
    var sp = 0u;
    var link = select(NONE, root_node.left_or_first, shadow_on || ray_on);
    loop {
        var done = link == NONE;
        if !done {
            done = !descend(&link, &sp, a, b, cur.t);
        }
        var next_query = true;
        if !done {
            if test_leaf(cur_ray, frame, link >> LINK_SHIFT, link & LINK_COUNT_MASK, PRIM_TRIANGLE, &cur, any_hit) && any_hit {
                blocked = true;
            } else if sp != 0u {
                sp -= 1u;
                link = bvh_stack[sp];
                next_query = false;
            }
        }
        if next_query {
            if !any_hit || !ray_on {
                break;
            }
            // The shadow query is answered: on to the other ray's.
            any_hit = false;
            cur_ray = ray;
            frame = ray_tri_frame;
            a = ray_a;
            b = ray_b;
            cur = *hit;
            sp = 0u;
            link = root_node.left_or_first;
        }
    }
    if ray_on {
        *hit = cur;
    }
    return blocked;
}
#endif

#ifdef INSTANCES
// The top-level traversal's own stack: a bottom-level traversal runs
// between its steps and uses bvh_stack.
var<private> instance_stack: array<u32, BVH_STACK>;
// The instance whose bottom-level BVH is being traversed (for its material
// in index-matched shadow tests).
var<private> traversed_instance: u32;

// Tests instances first .. first + count: each one's bottom-level BVH with
// the ray taken into its object space. The object-space direction is not
// renormalised, so distances along it are world distances and hit.t
// carries over unchanged.
fn test_instances(ray: Ray, first: u32, count: u32, hit: ptr<function, Hit>, any_hit: bool) -> bool {
    var found = false;
    for (var k = first; k < first + count; k++) {
        let inst = instance_at(k);
        // Self-exclusion only in the placement the ray leaves.
        let source = select(NONE, ray.source, ray.source_instance == k);
        let local = Ray(
            affine_point(inst.to_object_x, inst.to_object_y, inst.to_object_z, ray.origin),
            linear_vector(inst.to_object_x, inst.to_object_y, inst.to_object_z, ray.dir),
            source,
            ray.origin_error,
            NONE,
        );
        traversed_instance = k;
        if traverse(local, inst.root, PRIM_TRIANGLE, hit, any_hit) {
            (*hit).instance = k;
            found = true;
            if any_hit {
                return true;
            }
        }
    }
    return found;
}

// The triangles of every placement: the top-level BVH walked near child
// first, each leaf's instances tested as above.
fn traverse_instances(ray: Ray, hit: ptr<function, Hit>, any_hit: bool) -> bool {
    // The root's two slots: its exact corners (and its link).
    let root_node = node_at(INSTANCE_ROOT);
    let root_max = node_at(INSTANCE_ROOT + 1u).min;
    let root_link = root_node.left_or_first;
    if (root_link & LINK_COUNT_MASK) != 0u {
        return test_instances(ray, root_link >> LINK_SHIFT, root_link & LINK_COUNT_MASK, hit, any_hit);
    }
    let inv_dir = safe_inverse(ray.dir);
    if slab(root_node.min, root_max, ray.origin, inv_dir, (*hit).t) == T_INFINITY {
        return false;
    }
    // Quantised boxes below the root, as in traverse.
    let a = (root_node.min - ray.origin) * inv_dir;
    let b = (root_max - root_node.min) * inv_dir / 65535.0;
    var sp = 0u;
    // Deferred nodes' links on the stack, as in traverse_tree.
    var link = root_link;
    var found = false;
    loop {
        if (link & LINK_COUNT_MASK) != 0u {
            if test_instances(ray, link >> LINK_SHIFT, link & LINK_COUNT_MASK, hit, any_hit) {
                found = true;
                if any_hit {
                    return true;
                }
            }
        } else {
            let left = link >> LINK_SHIFT;
            let l = node_at(left);
            let r = node_at(left + 1u);
            let t_left = qslab(l.min, a, b, (*hit).t);
            let t_right = qslab(r.min, a, b, (*hit).t);
            if t_left != T_INFINITY && t_right != T_INFINITY {
                let near_left = t_left <= t_right;
                link = select(r.left_or_first, l.left_or_first, near_left);
                instance_stack[sp] = select(l.left_or_first, r.left_or_first, near_left);
                sp = min(sp + 1u, BVH_STACK - 1u);
                continue;
            } else if t_left != T_INFINITY {
                link = l.left_or_first;
                continue;
            } else if t_right != T_INFINITY {
                link = r.left_or_first;
                continue;
            }
        }
        if sp == 0u {
            break;
        }
        sp -= 1u;
        link = instance_stack[sp];
    }
    return found;
}
#endif
#endif
