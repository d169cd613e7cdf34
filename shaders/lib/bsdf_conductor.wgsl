// A conductor (metal): Fresnel reflectance of a complex index eta + i·k,
// smooth (a delta lobe) or rough (GGX microfacets, Walter et al., "Microfacet
// Models for Refraction through Rough Surfaces", EGSR 2007, with visible-
// normal sampling). Mitsuba 3's `conductor` / `roughconductor` with
// sample_visible = true. Scene keys: `type = "conductor"`, `eta`, `k` (per
// channel; both absent: F = 1, a perfect mirror), `albedo` (tint, Mitsuba's
// specular_reflectance), `alpha` (GGX roughness; 0: smooth).

#import types
#import sampling
#import fresnel
#import microfacet
#import bsdf

fn conductor_f(b: Bsdf, cos_i: f32) -> vec3<f32> {
    if (b.flags & CONDUCTOR_PERFECT) != 0u {
        return b.albedo;
    }
    return b.albedo * fresnel_conductor(clamp(cos_i, 0.0, 1.0), b.eta, b.k);
}

fn conductor_sample(b: Bsdf, f: BsdfFrame, u: vec2<f32>) -> BsdfSample {
    let none = BsdfSample(f.n, vec3<f32>(0.0), 0.0, false, f.n, 1.0);
    let to_world = basis_tangent(f.ns);
    let wi = f.wo * to_world;
    if wi.z <= 0.0 {
        return none;
    }
    if b.alpha == 0.0 {
        return BsdfSample(reflect(-f.wo, f.ns), conductor_f(b, wi.z), 0.0, true, f.n, 1.0);
    }
    let m = ggx_sample_visible(b.alpha, wi, u);
    let wo = 2.0 * dot(wi, m) * m - wi;
    if wo.z <= 0.0 {
        return none;
    }
    // f·cos/pdf with pdf = D_wi(m)/(4 wo·m): F·G1(wo, m) (the visible-normal
    // density cancels all but the outgoing masking).
    let weight = conductor_f(b, dot(wi, m)) * ggx_g1(b.alpha, wo, m);
    let pdf = ggx_pdf_visible(b.alpha, wi, m) / (4.0 * dot(wo, m));
    return BsdfSample(to_world * wo, weight, pdf, false, f.n, 1.0);
}

fn conductor_eval_pdf(b: Bsdf, f: BsdfFrame, dir: vec3<f32>) -> BsdfEval {
    let to_world = basis_tangent(f.ns);
    let wi = f.wo * to_world;
    let wo = dir * to_world;
    // Light from below the geometric surface does not reach its front.
    if b.alpha == 0.0 || wi.z <= 0.0 || wo.z <= 0.0 || dot(dir, f.n) <= 0.0 {
        return BsdfEval(vec3<f32>(0.0), 0.0);
    }
    let m = normalize(wi + wo);
    let d = ggx_d(b.alpha, m);
    let g = ggx_g1(b.alpha, wi, m) * ggx_g1(b.alpha, wo, m);
    let fcos = conductor_f(b, dot(wi, m)) * (d * g / (4.0 * wi.z));
    let pdf = ggx_pdf_visible(b.alpha, wi, m) / (4.0 * dot(wo, m));
    return BsdfEval(fcos, pdf);
}
