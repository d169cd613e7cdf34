// Ray/scene queries: closest hit for path segments, any hit for shadow rays.
// Each geometry type adds its loop behind its feature flag, so a scene
// without spheres carries neither the sphere code nor the sphere buffer.

#ifdef SPHERES
// Distance to the nearest intersection of `ray` with sphere `s` in (0, t_max),
// or T_INFINITY. The precision-improved quadratic of Haines et al.,
// "Precision Improvements for Ray/Sphere Intersection", Ray Tracing Gems
// ch. 7, 2019: the discriminant is r² − |l|², l the closest-approach vector
// (no cancellation of b² against c), the constant term is factored as
// (|f| − r)(|f| + r) for huge radii, and the near root comes from c/q (no
// cancellation of b against the root). Misses cost no square root.
fn intersect_sphere(ray: Ray, s: Sphere, t_max: f32) -> f32 {
    let f = ray.origin - s.center;
    let b = -dot(f, ray.dir);
    let l = f + b * ray.dir;
    let disc = s.radius * s.radius - dot(l, l);
    if disc < 0.0 {
        return T_INFINITY;
    }
    let len_f = length(f);
    let c = (len_f - s.radius) * (len_f + s.radius);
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
    if t0 > 0.0 && t0 < t_max {
        return t0;
    }
    if t1 > 0.0 && t1 < t_max {
        return t1;
    }
    return T_INFINITY;
}

fn closest_sphere(ray: Ray, hit: ptr<function, Hit>) {
    let n = arrayLength(&spheres);
    var best = n;
    for (var i = 0u; i < n; i++) {
        let t = intersect_sphere(ray, spheres[i], (*hit).t);
        if t < (*hit).t {
            (*hit).t = t;
            best = i;
        }
    }
    if best < n {
        let s = spheres[best];
        let p = ray.origin + (*hit).t * ray.dir;
        (*hit).normal = normalize(p - s.center);
        (*hit).material = s.material;
    }
}

fn occluded_sphere(ray: Ray, t_max: f32) -> bool {
    for (var i = 0u; i < arrayLength(&spheres); i++) {
        if intersect_sphere(ray, spheres[i], t_max) < t_max {
            return true;
        }
    }
    return false;
}
#endif

fn closest_hit(ray: Ray) -> Hit {
    var hit = Hit(T_INFINITY, vec3<f32>(0.0, 0.0, 1.0), 0u);
#ifdef SPHERES
    closest_sphere(ray, &hit);
#endif
    return hit;
}

// True when anything lies on the ray strictly before t_max.
fn occluded(ray: Ray, t_max: f32) -> bool {
#ifdef SPHERES
    if occluded_sphere(ray, t_max) {
        return true;
    }
#endif
    return false;
}
