// Plastic: a diffuse base under a dielectric coat, Mitsuba 3's `plastic`
// (smooth coat: a delta reflection) and `roughplastic` (GGX coat) with
// nonlinear = false. Light reaches the base through the coat (1 − F, or
// the rough coat's tabulated transmittance), and the base's albedo is
// divided by 1 − the coat's internal diffuse reflectance (the closed sum of
// the inter-reflections under it), times 1/η² (radiance compression).
// Sampling picks the coat or the base with Mitsuba's probabilities.
// Scene keys: `type = "plastic"`, `albedo` (diffuse_reflectance, default
// 0.5), `ior` (default 1.49), `exterior_ior` (default 1), `alpha` (GGX
// roughness of the coat, default 0).

#import types
#import scene
#import sampling
#import fresnel
#ifdef MICROFACET
#import microfacet
#endif
#import bsdf

// The coat's transmittance towards cos θ: 1 − F smooth, else the table
// (Mitsuba's lerp_gather over PLASTIC_TABLE_SIZE evenly spaced cosines).
fn plastic_transmittance(b: Bsdf, cos_t: f32) -> f32 {
#ifdef MICROFACET
    if b.alpha > 0.0 {
        let x = clamp(cos_t, 0.0, 1.0) * f32(PLASTIC_TABLE_SIZE - 1u);
        let i = min(u32(x), PLASTIC_TABLE_SIZE - 2u);
        let a = x - f32(i);
        return mix(table_at(b.table + i), table_at(b.table + i + 1u), a);
    }
#endif
    return 1.0 - fresnel_dielectric(cos_t, b.ior);
}

// The probability of sampling the coat, from how much of wi it reflects.
fn plastic_coat_probability(b: Bsdf, t_i: f32) -> f32 {
    let ps = (1.0 - t_i) * b.specular_weight;
    let pd = t_i * (1.0 - b.specular_weight);
    return ps / (ps + pd);
}

fn plastic_sample(b: Bsdf, f: BsdfFrame, u: vec2<f32>, u_lobe: f32) -> BsdfSample {
    let none = BsdfSample(f.n, vec3<f32>(0.0), 0.0, false, f.n, 1.0);
    let to_world = basis_tangent(f.ns);
    let wi = f.wo * to_world;
    if wi.z <= 0.0 {
        return none;
    }
    let t_i = plastic_transmittance(b, wi.z);
    let p_coat = plastic_coat_probability(b, t_i);
    if b.alpha == 0.0 && u_lobe < p_coat {
        // The smooth coat's mirror reflection, weight F/p.
        return BsdfSample(reflect(-f.wo, f.ns), vec3<f32>((1.0 - t_i) / p_coat), 0.0, true, f.n, 1.0);
    }
    var wo: vec3<f32>;
#ifdef MICROFACET
    if b.alpha > 0.0 && u_lobe < p_coat {
        let m = mf_sample(b.alpha, b.flags, wi, u);
        // A normal facing away from wi (Beckmann's) gives no sample.
        wo = select(-wi, 2.0 * dot(wi, m) * m - wi, dot(wi, m) > 0.0);
    } else {
        wo = sample_cosine_hemisphere(vec3<f32>(0.0, 0.0, 1.0), u.x, u.y);
    }
#else
    wo = sample_cosine_hemisphere(vec3<f32>(0.0, 0.0, 1.0), u.x, u.y);
#endif
    if wo.z <= 0.0 {
        return none;
    }
    let dir = to_world * wo;
    let e = plastic_eval_local(b, wi, wo, t_i, p_coat);
    if e.pdf <= 0.0 {
        return none;
    }
    return BsdfSample(dir, e.fcos / e.pdf, e.pdf, false, f.n, 1.0);
}

// f·cos and pdf in the local frame, both lobes (the smooth coat's delta
// lobe has neither).
fn plastic_eval_local(b: Bsdf, wi: vec3<f32>, wo: vec3<f32>, t_i: f32, p_coat: f32) -> BsdfEval {
    let t_o = plastic_transmittance(b, wo.z);
    let base = b.albedo * (b.diffuse_scale * t_i * t_o / (b.ior * b.ior) * wo.z * INV_PI);
    var fcos = base;
    var pdf = (1.0 - p_coat) * wo.z * INV_PI;
    if b.alpha == 0.0 {
        return BsdfEval(fcos, pdf);
    }
#ifdef MICROFACET
    let m = normalize(wi + wo);
    let d = mf_d(b.alpha, b.flags, m);
    let g = mf_g1(b.alpha, b.flags, wi, m) * mf_g1(b.alpha, b.flags, wo, m);
    let fr = fresnel_dielectric(dot(wi, m), b.ior);
    fcos += vec3<f32>(fr * d * g / (4.0 * wi.z));
    pdf += p_coat * mf_pdf(b.alpha, b.flags, wi, m) / (4.0 * dot(wo, m));
#endif
    return BsdfEval(fcos, pdf);
}

fn plastic_eval_pdf(b: Bsdf, f: BsdfFrame, dir: vec3<f32>) -> BsdfEval {
    let to_world = basis_tangent(f.ns);
    let wi = f.wo * to_world;
    let wo = dir * to_world;
    if wi.z <= 0.0 || wo.z <= 0.0 || dot(dir, f.n) <= 0.0 {
        return BsdfEval(vec3<f32>(0.0), 0.0);
    }
    let t_i = plastic_transmittance(b, wi.z);
    return plastic_eval_local(b, wi, wo, t_i, plastic_coat_probability(b, t_i));
}
