// A conductor (metal): Fresnel reflectance of a complex index eta + i·k,
// smooth (a delta lobe) or rough (GGX microfacets, Walter et al., "Microfacet
// Models for Refraction through Rough Surfaces", EGSR 2007, with visible-
// normal sampling). Mitsuba 3's `conductor` / `roughconductor` with
// sample_visible = true. Scene keys: `type = "conductor"`, `eta`, `k` (per
// channel; both absent: F = 1, a perfect mirror), `albedo` (tint, Mitsuba's
// specular_reflectance), `alpha` (GGX roughness; 0: smooth),
// `energy_compensation` (off by default; Mitsuba has none): the energy
// single scattering loses is added back as Kulla & Conty's multiple-
// scattering lobe ("Revisiting Physically Based Shading at Imageworks",
// SIGGRAPH 2017 course): f_ms = F_ms (1 − E(μi))(1 − E(μo)) / (π (1 − E_avg)),
// E the F = 1 single-scattering albedo tabulated per material in `tables`
// (CONDUCTOR_TABLE_SIZE cosines, then E_avg, then F_ms per channel), F_ms
// = F_avg² E_avg / (1 − F_avg (1 − E_avg)) tinting it by the conductor's
// average Fresnel; sampled cosine-weighted with probability 1 − E(μi).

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

#ifdef MICROFACET
// E(μ) of a compensated conductor's table (linear between its entries).
fn conductor_albedo(b: Bsdf, mu: f32) -> f32 {
    let x = clamp(mu, 0.0, 1.0) * f32(CONDUCTOR_TABLE_SIZE - 1u);
    let i = min(u32(x), CONDUCTOR_TABLE_SIZE - 2u);
    return mix(table_at(b.table + i), table_at(b.table + i + 1u), x - f32(i));
}

// The multiple-scattering lobe's f·cos for cosines mu_i, mu_o.
fn conductor_ms(b: Bsdf, mu_i: f32, mu_o: f32) -> vec3<f32> {
    let e_avg = table_at(b.table + CONDUCTOR_TABLE_SIZE);
    let f_ms = vec3<f32>(
        table_at(b.table + CONDUCTOR_TABLE_SIZE + 1u),
        table_at(b.table + CONDUCTOR_TABLE_SIZE + 2u),
        table_at(b.table + CONDUCTOR_TABLE_SIZE + 3u),
    );
    let lobe = (1.0 - conductor_albedo(b, mu_i)) * (1.0 - conductor_albedo(b, mu_o)) / (PI * (1.0 - e_avg));
    return b.albedo * f_ms * (lobe * mu_o);
}

fn conductor_compensated(b: Bsdf) -> bool {
    return (b.flags & CONDUCTOR_COMPENSATED) != 0u;
}
#endif

fn conductor_sample(b: Bsdf, f: BsdfFrame, u: vec2<f32>, u_lobe: f32) -> BsdfSample {
    let none = BsdfSample(f.n, vec3<f32>(0.0), 0.0, false, f.n, 1.0);
    let to_world = basis_tangent(f.ns);
    let wi = f.wo * to_world;
    if wi.z <= 0.0 {
        return none;
    }
    if b.alpha == 0.0 {
        return BsdfSample(reflect(-f.wo, f.ns), conductor_f(b, wi.z), 0.0, true, f.n, 1.0);
    }
#ifdef MICROFACET
    if conductor_compensated(b) {
        // Either lobe, then the weight of the mixture.
        var wo: vec3<f32>;
        if u_lobe < 1.0 - conductor_albedo(b, wi.z) {
            wo = sample_cosine_hemisphere(vec3<f32>(0.0, 0.0, 1.0), u.x, u.y);
        } else {
            let m = mf_sample(b.alpha, b.flags, wi, u);
            wo = select(-wi, 2.0 * dot(wi, m) * m - wi, dot(wi, m) > 0.0);
        }
        let dir = to_world * wo;
        let e = conductor_eval_pdf(b, f, dir);
        if wo.z <= 0.0 || e.pdf <= 0.0 {
            return none;
        }
        return BsdfSample(dir, e.fcos / e.pdf, e.pdf, false, f.n, 1.0);
    }
#endif
    let m = mf_sample(b.alpha, b.flags, wi, u);
    let wo = 2.0 * dot(wi, m) * m - wi;
    if wo.z <= 0.0 || dot(wi, m) <= 0.0 {
        return none;
    }
    // f·cos/pdf with pdf = pdf_m(m)/(4 wo·m): F·mf_weight (for GGX's
    // visible normals the density cancels all but the outgoing masking).
    let weight = conductor_f(b, dot(wi, m)) * mf_weight(b.alpha, b.flags, wi, wo, m);
    let pdf = mf_pdf(b.alpha, b.flags, wi, m) / (4.0 * dot(wo, m));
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
    let d = mf_d(b.alpha, b.flags, m);
    let g = mf_g1(b.alpha, b.flags, wi, m) * mf_g1(b.alpha, b.flags, wo, m);
    var fcos = conductor_f(b, dot(wi, m)) * (d * g / (4.0 * wi.z));
    var pdf = mf_pdf(b.alpha, b.flags, wi, m) / (4.0 * dot(wo, m));
#ifdef MICROFACET
    if conductor_compensated(b) {
        let p_ms = 1.0 - conductor_albedo(b, wi.z);
        fcos += conductor_ms(b, wi.z, wo.z);
        pdf = (1.0 - p_ms) * pdf + p_ms * wo.z * INV_PI;
    }
#endif
    return BsdfEval(fcos, pdf);
}
