// A smooth dielectric interface (a delta lobe each way): reflect or
// refract, chosen with probability equal to the Fresnel reflectance.
// Scene keys: `type = "glass"`, `ior` (inside, default 1.5),
// `exterior_ior` (default 1), `fresnel = "exact" | "schlick" | "none"`,
// `albedo` (tint of both lobes, default 1).

#import types
#import bsdf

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
fn glass_sample(b: Bsdf, f: BsdfFrame, u: f32) -> BsdfSample {
    let dir = -f.wo;
    let ns_out = f.ns_out;
    let ng_out = f.ng_out;
    let entering = dot(dir, ng_out) < 0.0;
    let n = select(-ns_out, ns_out, entering);
    let side = select(-ng_out, ng_out, entering);
    let eta = select(1.0 / b.ior, b.ior, entering);
    let cos_i = clamp(-dot(dir, n), 0.0, 1.0);
    let sin2_t = (1.0 - cos_i * cos_i) / (eta * eta);
    var reflectance = 1.0;
    var cos_t = 0.0;
    if sin2_t < 1.0 {
        cos_t = sqrt(1.0 - sin2_t);
        if b.fresnel == FRESNEL_EXACT {
            reflectance = fresnel_exact(cos_i, cos_t, eta);
        } else if b.fresnel == FRESNEL_SCHLICK {
            reflectance = fresnel_schlick(cos_i, cos_t, eta);
        } else {
            reflectance = 0.0;
        }
    }
    if u < reflectance {
        return BsdfSample(normalize(dir + 2.0 * cos_i * n), b.albedo, 0.0, true, side, 1.0);
    }
    let t = normalize(dir / eta + (cos_i / eta - cos_t) * n);
    return BsdfSample(t, b.albedo / (eta * eta), 0.0, true, -side, eta * eta);
}
