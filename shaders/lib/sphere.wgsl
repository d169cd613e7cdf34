// Ray/sphere intersection.

#import types

#ifdef SPHERES
// Distance to the nearest intersection of `ray` with the sphere of `center`
// and `radius` in (0, t_max), or T_INFINITY (a centre and radius, not a
// record: the traversal passes loaded ones, scene code literal ones). The
// precision-improved quadratic of Haines et al., "Precision Improvements for
// Ray/Sphere Intersection", Ray Tracing Gems ch. 7, 2019: the discriminant
// is r² − |l|², l the closest-approach vector (no cancellation of b² against
// c), the constant term is factored as (|f| − r)(|f| + r) for huge radii,
// and the near root comes from c/q (no cancellation of b against the root).
// Misses cost no square root and a near hit skips the far root (early exits
// measured 15% faster on lavapipe than selecting among both roots, in the
// traversal's loop; scene code's straight-line tests pass `early_exits`
// false: every step computed, the answer selected at the end, the same
// arithmetic). With `far_only` (a ray spawned into this sphere from its
// surface) the near root, the spawn point itself up to rounding, is skipped.
fn intersect_sphere(ray: Ray, center: vec3<f32>, radius: f32, t_max: f32, far_only: bool, early_exits: bool) -> f32 {
    let f = ray.origin - center;
    // The rounding error e of o − centre; c is corrected by 2 f·e below.
    let e = vec3<f32>(
        two_sum_error(ray.origin.x, -center.x, f.x),
        two_sum_error(ray.origin.y, -center.y, f.y),
        two_sum_error(ray.origin.z, -center.z, f.z),
    );
    return sphere_hit(ray, f, 2.0 * dot(f, e), radius, t_max, far_only, early_exits);
}

// The rounding error of s = a + b (Knuth's TwoSum): exact, so that
// a + b = s + error.
fn two_sum_error(a: f32, b: f32, s: f32) -> f32 {
    let v = s - a;
    return (a - (s - v)) + (b - v);
}

// The test on f = o − centre as rounded and on `correction` = 2 f·e, e the
// rounding error of f (both from intersect_sphere; scene code writes them
// per compiled-in sphere, where a centre coordinate of 0 makes that
// component of f exact and of e zero, so its terms are left out).
fn sphere_hit(ray: Ray, f: vec3<f32>, correction: f32, radius: f32, t_max: f32, far_only: bool, early_exits: bool) -> f32 {
    let b = -dot(f, ray.dir);
    let l = f + b * ray.dir;
    let disc = radius * radius - dot(l, l);
    if early_exits && disc < 0.0 {
        return T_INFINITY;
    }
    // c = ‖o − centre‖² − r², accurate where it cancels (an origin near a
    // huge sphere's surface). The largest component m of |f| is taken out as
    // (m − r)(m + r), exact in m − r when m is near r (smallpt's walls), where
    // Haines' (‖f‖ − r)(‖f‖ + r) loses the rounding of ‖f‖; and f itself is
    // corrected to first order by the rounding error e of o − centre:
    // c += 2 f·e.
    let af = abs(f);
    let sq = f * f;
    let m = max(af.x, max(af.y, af.z));
    let rest = select(select(sq.x + sq.y, sq.x + sq.z, af.y == m), sq.y + sq.z, af.x == m);
    let d2 = (m - radius) * (m + radius);
    let c = d2 + rest + correction;
    // Origin outside (c > 0) and the sphere behind it (b < 0): no hit ahead.
    let behind = c > 0.0 && b < 0.0;
    if early_exits && behind {
        return T_INFINITY;
    }
    let q = b + select(-1.0, 1.0, b >= 0.0) * sqrt(max(disc, 0.0));
    if early_exits && q == 0.0 {
        return T_INFINITY;
    }
    let r0 = c / select(q, 1.0, q == 0.0);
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
    let near = t0 * aq > bound && t0 < t_max && !far_only;
    // Entering from the surface, the far root is the exit however short the
    // chord (a grazing one is shorter than t_min; skipping it would count
    // one crossing of two).
    let far = t1 * aq > select(bound, 0.0, far_only) && t1 < t_max;
    let missed = disc < 0.0 || behind || q == 0.0;
    return select(select(select(T_INFINITY, t1, far), t0, near), T_INFINITY, missed);
}
#endif
