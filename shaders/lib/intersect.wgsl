// Ray/scene queries: closest hit for path segments, any hit for shadow rays,
// and the surface at a hit. Each primitive kind sits behind its feature flag,
// so a scene without spheres carries neither the sphere code nor its buffer.

#ifdef SPHERES
// Distance to the nearest intersection of `ray` with sphere `s` in
// (0, t_max), or T_INFINITY. The precision-improved quadratic of Haines et
// al., "Precision Improvements for Ray/Sphere Intersection", Ray Tracing
// Gems ch. 7, 2019: the discriminant is r² − |l|², l the closest-approach
// vector (no cancellation of b² against c), the constant term is factored
// as (|f| − r)(|f| + r) for huge radii, and the near root comes from c/q
// (no cancellation of b against the root). Misses cost no square root and
// a near hit skips the far root (early exits measured 15% faster on
// lavapipe than selecting among both roots). With `far_only` (a ray spawned
// into this sphere from its surface) the near root, the spawn point itself
// up to rounding, is skipped.
fn intersect_sphere(ray: Ray, s: Sphere, t_max: f32, far_only: bool) -> f32 {
    let f = ray.origin - s.center;
    let b = -dot(f, ray.dir);
    let l = f + b * ray.dir;
    let disc = s.radius * s.radius - dot(l, l);
    if disc < 0.0 {
        return T_INFINITY;
    }
    // c = ‖o − centre‖² − r², accurate where it cancels (an origin near a
    // huge sphere's surface). The largest component m of |f| is taken out as
    // (m − r)(m + r), exact in m − r when m is near r (smallpt's walls), where
    // Haines' (‖f‖ − r)(‖f‖ + r) loses the rounding of ‖f‖; and f itself is
    // corrected to first order by the rounding error e of o − centre,
    // recovered exactly by Knuth's TwoSum: c += 2 f·e.
    let v = f - ray.origin;
    let e = (ray.origin - (f - v)) + (-s.center - v);
    let af = abs(f);
    let sq = f * f;
    let m = max(af.x, max(af.y, af.z));
    let rest = select(select(sq.x + sq.y, sq.x + sq.z, af.y == m), sq.y + sq.z, af.x == m);
    let d2 = (m - s.radius) * (m + s.radius);
    let correction = 2.0 * dot(f, e);
    let c = d2 + rest + correction;
    // Origin outside (c > 0) and the sphere behind it (b < 0): no hit ahead.
    if c > 0.0 && b < 0.0 {
        return T_INFINITY;
    }
    let q = b + select(-1.0, 1.0, b >= 0.0) * sqrt(disc);
    if q == 0.0 {
        return T_INFINITY;
    }
    let r0 = c / q;
    let t0 = min(r0, q);
    let t1 = max(r0, q);
    // Conservative roots: a root below the error of c/q, t_min = (the
    // rounding of the terms c sums, γ₅(|d2| + rest + |correction|), plus
    // what the origin's own error δ moves c by, 2‖f‖δ ≤ 2√3·m·δ)/|q|, may
    // lie behind the origin; such a root is a coincident sphere's surface
    // through the spawn point. Tested as t·|q| > ... (no division). Camera
    // rays have exact origins, so a camera 0.05 above a sphere of radius 1e5
    // sees it (bounding by γ₅(‖f‖ + r)², as if c were no better than ‖f‖,
    // hid hits closer than 0.06).
    let bound = GAMMA5 * (abs(d2) + rest + abs(correction)) + 3.4641016 * m * ray.origin_error;
    let aq = abs(q);
    if t0 * aq > bound && t0 < t_max && !far_only {
        return t0;
    }
    // Entering from the surface, the far root is the exit however short the
    // chord (a grazing one is shorter than t_min; skipping it would count
    // one crossing of two).
    if t1 * aq > select(bound, 0.0, far_only) && t1 < t_max {
        return t1;
    }
    return T_INFINITY;
}
#endif

#ifdef SPHERES
// Spheres: a sphere BVH that is one leaf is just the list, so it is walked
// without reading nodes or a box test (SPHERE_LEAF_COUNT > 0).
fn sphere_hits(ray: Ray, hit: ptr<function, Hit>, any_hit: bool) -> bool {
    if SPHERE_LEAF_COUNT > 0u {
        return test_leaf(ray, RayFrame(), 0u, SPHERE_LEAF_COUNT, PRIM_SPHERE, hit, any_hit);
    }
    return traverse(ray, SPHERE_ROOT, PRIM_SPHERE, hit, any_hit);
}
#endif

#ifdef INDEX_MATCHED
// The material index of primitive `prim` of `kind`.
fn prim_material(kind: u32, prim: u32) -> u32 {
    var m = 0u;
#ifdef SPHERES
    if kind == PRIM_SPHERE {
        m = spheres[prim].material;
    }
#endif
#ifdef TRIANGLES
    if kind == PRIM_TRIANGLE {
        m = triangles[prim].material;
    }
#endif
    return m;
}

// Glass with equal indices on both sides (relative ior exactly 1): Fresnel
// reflectance is 0 and refraction does not bend, so the interface only tints
// what crosses it. Paths cross it without a bounce and shadow rays pass it,
// so clear index-matched glass is invisible, as it physically is.
fn index_matched(m: Material) -> bool {
    return m.kind == MATERIAL_GLASS && m.ior == 1.0;
}

// Product of the tints of the index-matched surfaces a shadow ray passed.
var<private> shadow_tint: vec3<f32>;
#endif

// The nearest hit along the ray, over every primitive kind the scene has.
fn closest_hit(ray: Ray) -> Hit {
    var hit = Hit(T_INFINITY, 0u, PRIM_NONE, vec2<f32>(0.0));
#ifdef TRIANGLES
    traverse(ray, 0u, PRIM_TRIANGLE, &hit, false);
#endif
#ifdef SPHERES
    sphere_hits(ray, &hit, false);
#endif
    return hit;
}

// True when anything (but index-matched glass) lies on the ray strictly
// before t_max.
fn occluded(ray: Ray, t_max: f32) -> bool {
    var hit = Hit(t_max, 0u, PRIM_NONE, vec2<f32>(0.0));
#ifdef TRIANGLES
    if traverse(ray, 0u, PRIM_TRIANGLE, &hit, true) {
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

// The fraction of light that arrives along the ray from t_max: 0 when an
// opaque or refracting surface lies before it, else the tint of the
// index-matched glass crossed (1 when none).
fn transmittance(ray: Ray, t_max: f32) -> vec3<f32> {
#ifdef INDEX_MATCHED
    shadow_tint = vec3<f32>(1.0);
#endif
    if occluded(ray, t_max) {
        return vec3<f32>(0.0);
    }
#ifdef INDEX_MATCHED
    return shadow_tint;
#else
    return vec3<f32>(1.0);
#endif
}

// The surface at a hit. Triangle points are rebuilt from barycentrics (exact
// to the triangle's own rounding, not the ray's), as Wächter & Binder's
// offset assumes.
fn surface(ray: Ray, hit: Hit) -> Surface {
    var s = Surface(ray.origin + hit.t * ray.dir, vec3<f32>(0.0, 0.0, 1.0), vec3<f32>(0.0, 0.0, 1.0), vec2<f32>(0.0), 0u, 0.0, 0.0);
#ifdef SPHERES
    if hit.kind == PRIM_SPHERE {
        let sphere = spheres[hit.prim];
        s.ng = normalize(s.p - sphere.center);
        // Back onto the sphere where that is the more accurate point: its
        // error is ~ε(|c| + r) against ~ε(|o| + t) for o + t·d (t itself is
        // good to a few ulps, see intersect_sphere). For a huge sphere next
        // to the camera the ray's point wins (walls of radius 1e5: 3e-5
        // against 5e-4 relative error in their lighting, tests/stability.rs).
        let a = abs(ray.origin);
        let cc = abs(sphere.center);
        let projected = max(cc.x, max(cc.y, cc.z)) + sphere.radius;
        let along = max(a.x, max(a.y, a.z)) + hit.t;
        if projected < along {
            s.p = sphere.center + sphere.radius * s.ng;
        }
        s.error = GAMMA5 * min(projected, along) + ray.origin_error;
        s.ns = s.ng;
        s.material = sphere.material;
    }
#endif
#ifdef TRIANGLES
    if hit.kind == PRIM_TRIANGLE {
        let tri = triangles[hit.prim];
        let b = vec3<f32>(1.0 - hit.bary.x - hit.bary.y, hit.bary.x, hit.bary.y);
        s.p = b.x * tri.v0 + b.y * tri.v1 + b.z * tri.v2;
        s.ng = normalize(cross(tri.v1 - tri.v0, tri.v2 - tri.v0));
        s.ns = s.ng;
        s.material = tri.material;
        let m = max(abs(tri.v0), max(abs(tri.v1), abs(tri.v2)));
        s.offset_scale = max(m.x, max(m.y, m.z));
        // Barycentric interpolation of the corners: pbrt's γ₇ bound, taken
        // as 2γ₅ ≥ γ₇.
        s.error = 2.0 * GAMMA5 * s.offset_scale;
#ifdef SHADING
        if tri.shading != NONE {
            let sh = shading[tri.shading];
            if (sh.flags & SHADING_SMOOTH) != 0u {
                let n = b.x * sh.n0 + b.y * sh.n1 + b.z * sh.n2;
                // Files with mixed winding: keep ns on ng's side.
                if dot(n, n) > 0.0 {
                    let ns = normalize(n);
                    s.ns = select(-ns, ns, dot(ns, s.ng) >= 0.0);
                }
            }
            if (sh.flags & SHADING_UV) != 0u {
                s.uv = b.x * sh.uv0 + b.y * sh.uv1 + b.z * sh.uv2;
            }
        }
#endif
    }
#endif
    return s;
}
