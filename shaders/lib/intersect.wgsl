// Ray/scene queries: closest hit for path segments and any hit for shadow
// rays (the surface at a hit is in surface.wgsl). Each primitive kind sits
// behind its feature flag, so a scene without spheres carries neither the
// sphere code nor its buffer.

#import types
#import scene
#import bvh
#ifdef INDEX_MATCHED
#import matched
#endif

#ifdef SPHERES
// Spheres: a sphere BVH that is one leaf is just the list, so it is walked
// without reading nodes or a box test (SPHERE_LEAF_COUNT > 0).
fn sphere_hits(ray: Ray, hit: ptr<function, Hit>, any_hit: bool) -> bool {
#ifdef INLINE_SPHERES
    // A handful of spheres compiled into the shader (scene_code).
    return inline_spheres(ray, hit);
#else
    if SPHERE_LEAF_COUNT > 0u {
        return test_leaf(ray, RayFrame(), 0u, SPHERE_LEAF_COUNT, PRIM_SPHERE, hit, any_hit);
    }
    return traverse(ray, SPHERE_ROOT, PRIM_SPHERE, hit, any_hit);
#endif
}
#endif

#ifdef TRIANGLES
// The triangles' part of a query: shrinks hit.t; with `any_hit`, true at
// the first hit. `toward_light` as in occluded.
fn triangle_hits(ray: Ray, hit: ptr<function, Hit>, any_hit: bool, toward_light: bool) -> bool {
#ifdef INSTANCES
    return traverse_instances(ray, hit, any_hit);
#else
#ifdef INLINE_TRIANGLES
    // A few triangles compiled into the shader (scene_code).
    if any_hit && toward_light {
        return inline_light_occluders(ray, hit);
    }
    return inline_triangles(ray, hit);
#else
    return traverse(ray, 0u, PRIM_TRIANGLE, hit, any_hit);
#endif
#endif
}
#endif

// The nearest hit along the ray, over every primitive kind the scene has.
fn closest_hit(ray: Ray) -> Hit {
    var hit = no_hit(T_INFINITY);
#ifdef TRIANGLES
    triangle_hits(ray, &hit, false, false);
#endif
#ifdef SPHERES
    sphere_hits(ray, &hit, false);
#endif
    return hit;
}

// True when anything (but index-matched glass) lies on the ray strictly
// before t_max. `toward_light`: the ray runs from a surface to a point or
// area light, so compiled-in triangles that cannot lie between the two
// (scene_code.rs, light_occluders: a room's walls) are left out.
fn occluded(ray: Ray, t_max: f32, toward_light: bool) -> bool {
    var hit = no_hit(t_max);
#ifdef TRIANGLES
    if triangle_hits(ray, &hit, true, toward_light) {
        return true;
    }
#endif
#ifdef SPHERES
    if sphere_hits(ray, &hit, true) {
        return true;
    }
#endif
    return false;
}

#ifdef PAIRED_WALK
// occluded() but for the world's triangle BVH, which the paired walk
// (traverse_pair) takes: the spheres' part.
fn occluded_outside_pair(ray: Ray, t_max: f32) -> bool {
    var hit = no_hit(t_max);
    var blocked = false;
#ifdef SPHERES
    blocked = sphere_hits(ray, &hit, true);
#endif
    return blocked;
}

// Two queries answered with one walk of the world's triangle BVH: `ray`'s
// closest hit into *hit (when `walk_ray`), and whether a triangle lies on
// `shadow` before t_max (when `walk_shadow`; the spheres are
// occluded_outside_pair's).
fn closest_hit_paired(ray: Ray, walk_ray: bool, shadow: Ray, t_max: f32, walk_shadow: bool, hit: ptr<function, Hit>) -> bool {
#ifdef SPHERES
    if walk_ray {
        sphere_hits(ray, hit, false);
    }
#endif
    return traverse_pair(shadow, t_max, walk_shadow, ray, walk_ray, hit);
}
#endif

#ifdef DEFERRED_SHADOWS
// A shadow ray deferred to the path's next step, whose closest-hit query
// walks the world's triangle BVH in the same loop (traverse_pair; path_step in
// path.wgsl). Compiled in only where a step has one shadow ray
// (Features::defer_shadow_ray), so one slot holds it.
struct DeferredShadow {
    ray: Ray,
    t_max: f32,
    // What arrives if nothing blocks the ray: the light's contribution
    // (deferred_claim), times the path's throughput (path_shade); after
    // the walk, what did arrive (0 when blocked), for path_step to add.
    radiance: vec3<f32>,
    // A ray is waiting.
    waiting: bool,
    // transmittance() has just deferred it: the next deferred_claim takes
    // the light's contribution.
    fresh: bool,
    // The path ended at the step that deferred it: the next step walks
    // only this ray.
    last: bool,
}
var<private> deferred: DeferredShadow;

// The closest hit of `ray` (when `walk_ray`), walked beside the waiting
// shadow ray, which it answers: deferred.radiance is left as what arrived.
fn closest_hit_with_deferred(ray: Ray, walk_ray: bool) -> Hit {
    var hit = no_hit(T_INFINITY);
#ifdef INDEX_MATCHED
    shadow_tint = vec3<f32>(1.0);
#endif
    let blocked = closest_hit_paired(ray, walk_ray, deferred.ray, deferred.t_max, deferred.waiting, &hit);
    if !deferred.waiting || blocked {
        deferred.radiance = vec3<f32>(0.0);
    }
#ifdef INDEX_MATCHED
    deferred.radiance *= shadow_tint;
#endif
    deferred.waiting = false;
    return hit;
}
#endif

// A light's contribution `c`, found with transmittance(): `c`, or 0 when
// that shadow ray was deferred (`c` then waits with it, and arrives at the
// next step if nothing blocks it). Every light that calls transmittance()
// passes its contribution through here once.
fn deferred_claim(c: vec3<f32>) -> vec3<f32> {
#ifdef DEFERRED_SHADOWS
    if deferred.fresh {
        deferred.fresh = false;
        deferred.radiance = c;
        return vec3<f32>(0.0);
    }
#endif
    return c;
}

// The fraction of light that arrives along the ray from t_max: 0 when an
// opaque or refracting surface lies before it, else the tint of the
// index-matched glass crossed (1 when none). `toward_light` as in occluded.
// With DEFERRED_SHADOWS the triangles are left to the next path step:
// the fraction is then what the rest lets through.
fn transmittance(ray: Ray, t_max: f32, toward_light: bool) -> vec3<f32> {
#ifdef INDEX_MATCHED
    shadow_tint = vec3<f32>(1.0);
#endif
#ifdef DEFERRED_SHADOWS
    // The triangles are left to the next path step (the step's only
    // shadow ray: Features::defer_shadow_ray); the spheres are tested now.
    if occluded_outside_pair(ray, t_max) {
        return vec3<f32>(0.0);
    }
    deferred.waiting = true;
    deferred.fresh = true;
    deferred.ray = ray;
    deferred.t_max = t_max;
#else
    if occluded(ray, t_max, toward_light) {
        return vec3<f32>(0.0);
    }
#endif
#ifdef INDEX_MATCHED
    return shadow_tint;
#else
    return vec3<f32>(1.0);
#endif
}
