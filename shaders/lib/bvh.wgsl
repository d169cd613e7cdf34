// Traversal of the 4-wide BVH (src/accel/wide.rs; its CPU twin is
// closest_hit there): iterative with a fixed private stack, the four child
// boxes of a node tested at once, leaves tested when their parent is
// visited, interior children visited nearest first, and an any-hit early
// exit for shadow rays. One routine serves both BVHs; `kind` says which
// primitive array the leaves index.

#import types
#import scene
#import triangle
#ifdef SPHERES
#import sphere
#endif
#ifdef INDEX_MATCHED
#import matched
#endif

#ifdef BVH
// The binary build caps depth at 64, and collapsing never deepens a path,
// so a wide tree is at most 64 deep; a depth-first walk defers at most three
// children per level.
const BVH_STACK: u32 = 192u;
// t_far padding 1 + 2γ₃ (Ize, "Robust BVH Ray Traversal", JCGT 2(2), 2013):
// rounding in the slab test never culls a box the triangle test would hit.
const BOX_PAD: f32 = 1.0000004;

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

// Entry distances of the ray into the node's four child boxes within
// [0, t_max), T_INFINITY where it misses one or the slot is empty.
fn slab4(node: WideNode, origin: vec3<f32>, inv_dir: vec3<f32>, t_max: f32) -> vec4<f32> {
    let x0 = (node.min_x - origin.x) * inv_dir.x;
    let x1 = (node.max_x - origin.x) * inv_dir.x;
    let y0 = (node.min_y - origin.y) * inv_dir.y;
    let y1 = (node.max_y - origin.y) * inv_dir.y;
    let z0 = (node.min_z - origin.z) * inv_dir.z;
    let z1 = (node.max_z - origin.z) * inv_dir.z;
    let near = max(max(min(x0, x1), min(y0, y1)), max(min(z0, z1), vec4<f32>(0.0)));
    let far = min(min(max(x0, x1), max(y0, y1)), max(z0, z1)) * BOX_PAD;
    let hit = (near <= far) & (near < vec4<f32>(t_max)) & (node.child != vec4<u32>(NONE));
    return select(vec4<f32>(T_INFINITY), near, hit);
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
        if kind == PRIM_SPHERE {
            // Leaving a sphere outward: it cannot be met again; entering it:
            // only its far side. Branch-free: a branch around the test costs
            // more than the test on SIMD hardware (measured on lavapipe).
            let is_self = i == self_index;
            let r = intersect_sphere(ray, spheres[i], (*hit).t, is_self);
            t = select(r, T_INFINITY, is_self && (ray.source & 2u) == 0u);
        }
#endif
#ifdef TRIANGLES
        if kind == PRIM_TRIANGLE {
            // A ray leaving a triangle's plane never meets it again.
            let r = intersect_triangle(frame, triangles[i], (*hit).t);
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
                let m = materials[prim_material(kind, i)];
                if index_matched(m) {
                    shadow_tint *= m.albedo;
#ifdef SPHERES
                    // A sphere is crossed twice when its far root, another
                    // than the one found, is in range too.
                    if kind == PRIM_SPHERE {
                        let far = intersect_sphere(ray, spheres[i], (*hit).t, true);
                        if far < (*hit).t && far != t {
                            shadow_tint *= m.albedo;
                        }
                    }
#endif
                    continue;
                }
            }
#endif
            *hit = Hit(t, i, kind, bary);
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
    let inv_dir = safe_inverse(ray.dir);
    var sp = 0u;
    var index = root;
    var found = false;
    loop {
        let node = nodes[index];
        let near = slab4(node, ray.origin, inv_dir, (*hit).t);
        // Leaf children first: a hit in them shrinks hit.t before the
        // interior children are ordered and culled. Written out per slot:
        // a loop over four would spend the device's loop budget.
        if near.x != T_INFINITY && node.count.x > 0u {
            if test_leaf(ray, frame, node.child.x, node.count.x, kind, hit, any_hit) {
                found = true;
                if any_hit {
                    return true;
                }
            }
        }
        if near.y != T_INFINITY && node.count.y > 0u {
            if test_leaf(ray, frame, node.child.y, node.count.y, kind, hit, any_hit) {
                found = true;
                if any_hit {
                    return true;
                }
            }
        }
        if near.z != T_INFINITY && node.count.z > 0u {
            if test_leaf(ray, frame, node.child.z, node.count.z, kind, hit, any_hit) {
                found = true;
                if any_hit {
                    return true;
                }
            }
        }
        if near.w != T_INFINITY && node.count.w > 0u {
            if test_leaf(ray, frame, node.child.w, node.count.w, kind, hit, any_hit) {
                found = true;
                if any_hit {
                    return true;
                }
            }
        }
        // Interior children still ahead of the nearest hit, sorted by entry
        // distance with a five-exchange network (Knuth's optimal sort of
        // four); missed ones keep T_INFINITY and sort last.
        let inner = (node.count == vec4<u32>(0u)) & (near < vec4<f32>((*hit).t));
        var t = select(vec4<f32>(T_INFINITY), near, inner);
        var c = node.child;
        sort_pair(&t, &c, 0u, 1u);
        sort_pair(&t, &c, 2u, 3u);
        sort_pair(&t, &c, 0u, 2u);
        sort_pair(&t, &c, 1u, 3u);
        sort_pair(&t, &c, 1u, 2u);
        // Defer all but the nearest, farthest first, so the stack pops them
        // nearest first. Each store lands where sp points, and sp moves
        // only past real children (no branch per child).
        bvh_stack[sp] = c.w;
        sp = min(sp + select(0u, 1u, t.w != T_INFINITY), BVH_STACK - 1u);
        bvh_stack[sp] = c.z;
        sp = min(sp + select(0u, 1u, t.z != T_INFINITY), BVH_STACK - 1u);
        bvh_stack[sp] = c.y;
        sp = min(sp + select(0u, 1u, t.y != T_INFINITY), BVH_STACK - 1u);
        if t.x != T_INFINITY {
            index = c.x;
            continue;
        }
        if sp == 0u {
            break;
        }
        sp -= 1u;
        index = bvh_stack[sp];
    }
    return found;
}

// Orders components i < j of (t, c) by t.
fn sort_pair(t: ptr<function, vec4<f32>>, c: ptr<function, vec4<u32>>, i: u32, j: u32) {
    let ti = (*t)[i];
    let tj = (*t)[j];
    let ci = (*c)[i];
    let cj = (*c)[j];
    let swap = tj < ti;
    (*t)[i] = select(ti, tj, swap);
    (*t)[j] = select(tj, ti, swap);
    (*c)[i] = select(ci, cj, swap);
    (*c)[j] = select(cj, ci, swap);
}
#endif
