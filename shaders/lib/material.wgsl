// Scattering at a surface: the next direction and the weight
// f·cos/pdf by which the path throughput is multiplied.

#import types
#import sampling

struct Scatter {
    dir: vec3<f32>,
    weight: vec3<f32>,
    // The spawned ray leaves on the side this (unit) vector points to.
    side: vec3<f32>,
    // η² of a refraction (1 otherwise); Russian roulette divides it out of
    // the throughput as Mitsuba 3 does, so radiance scaling at interfaces
    // does not decide a path's survival.
    eta2: f32,
}

#ifdef DIFFUSE
// Lambertian: cosine-weighted sampling makes the weight exactly the albedo.
fn scatter_diffuse(n: vec3<f32>, albedo: vec3<f32>, u1: f32, u2: f32) -> Scatter {
    return Scatter(sample_cosine_hemisphere(n, u1, u2), albedo, n, 1.0);
}
#endif

#ifdef MIRROR
// Perfect mirror about the normal n facing the incoming ray.
fn scatter_mirror(dir: vec3<f32>, n: vec3<f32>, m: Material) -> Scatter {
    return Scatter(reflect(dir, n), m.albedo, n, 1.0);
}
#endif

#ifdef GLASS
// Unpolarised Fresnel reflectance of a dielectric interface for incidence
// cosine cos_i >= 0 and cos_t of the refracted ray, eta = η_t/η_i.
fn fresnel_exact(cos_i: f32, cos_t: f32, eta: f32) -> f32 {
    let rs = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    let rp = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    return 0.5 * (rs * rs + rp * rp);
}

// Schlick's approximation, with the cosine taken on the side of the lower
// index so it stays valid when leaving the denser medium.
fn fresnel_schlick(cos_i: f32, cos_t: f32, eta: f32) -> f32 {
    let r0 = (eta - 1.0) / (eta + 1.0);
    let c = select(cos_t, cos_i, eta >= 1.0);
    let k = 1.0 - c;
    return r0 * r0 + (1.0 - r0 * r0) * (k * k * k * k * k);
}

// Smooth glass: reflect with probability F, refract otherwise, so the weight
// is the tint alone (F/F); total internal reflection when sin²θ_t >= 1.
// Radiance crossing the interface is scaled by 1/η² (solid angle compression;
// Veach's thesis §5.2), which cancels on leaving. The geometric normal ng_out
// (outward) says whether the ray enters or leaves; the shading normal ns_out
// (outward too) orients the interface.
fn scatter_glass(dir: vec3<f32>, ns_out: vec3<f32>, ng_out: vec3<f32>, m: Material, u: f32) -> Scatter {
    let entering = dot(dir, ng_out) < 0.0;
    let n = select(-ns_out, ns_out, entering);
    let side = select(-ng_out, ng_out, entering);
    let eta = select(1.0 / m.ior, m.ior, entering);
    let cos_i = clamp(-dot(dir, n), 0.0, 1.0);
    let sin2_t = (1.0 - cos_i * cos_i) / (eta * eta);
    var f = 1.0;
    var cos_t = 0.0;
    if sin2_t < 1.0 {
        cos_t = sqrt(1.0 - sin2_t);
        if m.fresnel == FRESNEL_EXACT {
            f = fresnel_exact(cos_i, cos_t, eta);
        } else if m.fresnel == FRESNEL_SCHLICK {
            f = fresnel_schlick(cos_i, cos_t, eta);
        } else {
            f = 0.0;
        }
    }
    if u < f {
        return Scatter(normalize(dir + 2.0 * cos_i * n), m.albedo, side, 1.0);
    }
    let t = normalize(dir / eta + (cos_i / eta - cos_t) * n);
    return Scatter(t, m.albedo / (eta * eta), -side, eta * eta);
}
#endif
