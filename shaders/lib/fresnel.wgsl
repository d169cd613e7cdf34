// Fresnel reflectance: dielectric interfaces (exact and Schlick's) and
// conductors with a complex index of refraction.

#import types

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

// The exact dielectric reflectance for incidence cosine cos_i >= 0 and
// eta = η_t/η_i (1 under total internal reflection).
fn fresnel_dielectric(cos_i: f32, eta: f32) -> f32 {
    let sin2_t = (1.0 - cos_i * cos_i) / (eta * eta);
    if sin2_t >= 1.0 {
        return 1.0;
    }
    return fresnel_exact(cos_i, sqrt(1.0 - sin2_t), eta);
}

// Unpolarised reflectance of a conductor of complex index eta + i·k
// (relative to the outside) for incidence cosine cos_i in [0, 1]; the
// closed form Mitsuba 3 uses (after K. D. Möller, "Optics", 1988).
fn fresnel_conductor(cos_i: f32, eta: vec3<f32>, k: vec3<f32>) -> vec3<f32> {
    let c2 = cos_i * cos_i;
    let s2 = 1.0 - c2;
    let s4 = s2 * s2;
    let t1 = eta * eta - k * k - vec3<f32>(s2);
    let a2b2 = sqrt(max(vec3<f32>(0.0), t1 * t1 + 4.0 * k * k * eta * eta));
    let a = sqrt(max(vec3<f32>(0.0), 0.5 * (a2b2 + t1)));
    let t2 = a2b2 + vec3<f32>(c2);
    let t3 = 2.0 * cos_i * a;
    let rs = (t2 - t3) / (t2 + t3);
    let t4 = a2b2 * c2 + vec3<f32>(s4);
    let t5 = t3 * s2;
    let rp = rs * (t4 - t5) / (t4 + t5);
    return 0.5 * (rs + rp);
}
