// A dielectric interface. Smooth: a delta lobe each way, reflect or
// refract chosen with probability equal to the Fresnel reflectance. Rough
// (alpha > 0): GGX microfacets, each reflecting or refracting by its own
// Fresnel term (Walter, Marschner, Li, Torrance, "Microfacet Models for
// Refraction through Rough Surfaces", EGSR 2007), normals drawn from the
// visible ones (Mitsuba 3's roughdielectric, sample_visible = true).
// Scene keys: `type = "glass"`, `ior` (inside, default 1.5), `exterior_ior`
// (default 1), `fresnel = "exact" | "schlick" | "none"` (smooth only),
// `alpha` (GGX roughness, default 0), `thin` (a thin sheet, smooth only;
// default false), `albedo` (tint of both lobes, default 1).

#import types
#import sampling
#import fresnel
#ifdef MICROFACET
#import microfacet
#endif
#import bsdf

// The outward or inward geometric normal, whichever `dir` points along: a
// ray leaves the surface on the side its direction goes to (a shading
// normal can send either lobe across the geometric plane), as Mitsuba 3
// spawns it.
fn geometric_side(f: BsdfFrame, dir: vec3<f32>) -> vec3<f32> {
    return select(-f.ng_out, f.ng_out, dot(dir, f.ng_out) > 0.0);
}

// One smooth interface met at cos θi where η = ηt/ηi: its reflectance by
// the material's Fresnel mode (1 past the critical angle, total internal
// reflection) and cos θt (0 there).
fn interface_reflectance(b: Bsdf, cos_i: f32, eta: f32) -> vec2<f32> {
    let sin2_t = (1.0 - cos_i * cos_i) / (eta * eta);
    if sin2_t >= 1.0 {
        return vec2<f32>(1.0, 0.0);
    }
    let cos_t = sqrt(1.0 - sin2_t);
    var reflectance = 0.0;
    if b.fresnel == FRESNEL_EXACT {
        reflectance = fresnel_exact(cos_i, cos_t, eta);
    } else if b.fresnel == FRESNEL_SCHLICK {
        reflectance = fresnel_schlick(cos_i, cos_t, eta);
    }
    return vec2<f32>(reflectance, cos_t);
}

// Smooth glass: reflect with probability F, refract otherwise, so the weight
// is the tint alone (F/F); total internal reflection when sin²θ_t >= 1.
// Radiance crossing the interface is scaled by 1/η² (solid angle compression;
// Veach's thesis §5.2), which cancels on leaving. The shading normal ns_out
// (outward) says whether the ray enters or leaves and orients the
// interface, as in Mitsuba 3 and pbrt-v4 (both work in the shading frame).
fn glass_sample(b: Bsdf, f: BsdfFrame, uv: vec2<f32>, u_lobe: f32) -> BsdfSample {
#ifdef MICROFACET
    if b.alpha > 0.0 {
        return rough_glass_sample(b, f, uv, u_lobe);
    }
#endif
#ifdef THIN_GLASS
    if (b.flags & GLASS_THIN) != 0u {
        return thin_glass_sample(b, f, uv.x);
    }
#endif
    let u = uv.x;
    let dir = -f.wo;
    let ns_out = f.ns_out;
    let entering = dot(dir, ns_out) < 0.0;
    let n = select(-ns_out, ns_out, entering);
    let eta = select(1.0 / b.ior, b.ior, entering);
    let cos_i = clamp(-dot(dir, n), 0.0, 1.0);
    let fr = interface_reflectance(b, cos_i, eta);
    let reflectance = fr.x;
    let cos_t = fr.y;
    if u < reflectance {
        let r = normalize(dir + 2.0 * cos_i * n);
        return BsdfSample(r, b.albedo, 0.0, true, geometric_side(f, r), 1.0);
    }
    let t = normalize(dir / eta + (cos_i / eta - cos_t) * n);
    return BsdfSample(t, b.albedo / (eta * eta), 0.0, true, geometric_side(f, t), eta * eta);
}

#ifdef THIN_GLASS
// A thin sheet of glass (Mitsuba's thindielectric): two parallel interfaces
// so close that the light between them is summed, not traced. One
// interface reflects R; the sheet reflects R + T²R/(1 − R²) = 2R/(1 + R)
// (T = 1 − R, the geometric series of reflections inside it), and what it
// transmits leaves parallel to where it came from (the two refractions
// undo each other, the offset between them is nil), so the ray goes on
// unbent and unscaled. Both sides alike; the albedo tints both lobes.
fn thin_glass_sample(b: Bsdf, f: BsdfFrame, u: f32) -> BsdfSample {
    let dir = -f.wo;
    let cos_i = clamp(dot(f.wo, f.ns), 0.0, 1.0);
    var r = interface_reflectance(b, cos_i, b.ior).x;
    if r < 1.0 {
        r = 2.0 * r / (1.0 + r);
    }
    if u < r {
        let refl = normalize(dir + 2.0 * cos_i * f.ns);
        return BsdfSample(refl, b.albedo, 0.0, true, geometric_side(f, refl), 1.0);
    }
    return BsdfSample(dir, b.albedo, 0.0, true, geometric_side(f, dir), 1.0);
}
#endif

#ifdef MICROFACET
// A rough interface in the frame of the outward shading normal: wi (towards
// the viewer) may be inside (wi.z < 0); the visible normals are drawn for
// wi flipped to the outside, and each one's Fresnel term picks reflection
// or refraction. The weight is mf_weight (GGX: G1(wo, m); ·1/η² across,
// radiance compression as for smooth glass); the pdf the normal's density
// times the Jacobian of the half-vector map (Walter et al. eqs. 14 and 17).
fn rough_glass_sample(b: Bsdf, f: BsdfFrame, u: vec2<f32>, u_lobe: f32) -> BsdfSample {
    let none = BsdfSample(f.n, vec3<f32>(0.0), 0.0, false, f.n, 1.0);
    let to_world = basis_tangent(f.ns_out);
    let wi = f.wo * to_world;
    if wi.z == 0.0 {
        return none;
    }
    let sgn = select(-1.0, 1.0, wi.z > 0.0);
    let wi_up = wi * sgn;
    let m = mf_sample(b.alpha, b.flags, wi_up, u);
    let cos_im = dot(wi_up, m);
    if cos_im <= 0.0 {
        return none;
    }
    // η_t/η_i for light arriving from wi's side.
    let eta = select(1.0 / b.ior, b.ior, wi.z > 0.0);
    let fr = fresnel_dielectric(cos_im, eta);
    let d_vis = mf_pdf(b.alpha, b.flags, wi_up, m);
    if u_lobe < fr {
        let wo = 2.0 * dot(wi, m) * m - wi;
        if wo.z * wi.z <= 0.0 {
            return none;
        }
        let pdf = fr * d_vis / (4.0 * abs(dot(wo, m)));
        let dir = to_world * wo;
        return BsdfSample(dir, b.albedo * mf_weight(b.alpha, b.flags, wi, wo, m), pdf, false, geometric_side(f, dir), 1.0);
    }
    let cos_t = sqrt(max(0.0, 1.0 - (1.0 - cos_im * cos_im) / (eta * eta)));
    // Refracted about m (on wi_up's side), then flipped back with wi.
    let wo_up = m * (cos_im / eta - cos_t) - wi_up / eta;
    let wo = wo_up * sgn;
    if wo.z * wi.z >= 0.0 {
        return none;
    }
    let denom = dot(wi, m) + eta * dot(wo, m);
    let pdf = (1.0 - fr) * d_vis * eta * eta * abs(dot(wo, m)) / (denom * denom);
    let weight = b.albedo * (mf_weight(b.alpha, b.flags, wi, wo, m) / (eta * eta));
    let dir = to_world * wo;
    return BsdfSample(dir, weight, pdf, false, geometric_side(f, dir), eta * eta);
}

// f·|cos| and the pdf of rough_glass_sample for a direction: the half
// vector of reflection (wi + wo) or refraction (wi + η wo), turned outward.
fn glass_eval_pdf(b: Bsdf, f: BsdfFrame, dir: vec3<f32>) -> BsdfEval {
    let zero = BsdfEval(vec3<f32>(0.0), 0.0);
    if b.alpha == 0.0 {
        return zero;
    }
    let to_world = basis_tangent(f.ns_out);
    let wi = f.wo * to_world;
    let wo = dir * to_world;
    if wi.z == 0.0 || wo.z == 0.0 {
        return zero;
    }
    // Reflection or refraction as the shading frame says, whichever
    // geometric side the light is on (its shadow ray leaves towards it), as
    // rough_glass_sample decides and Mitsuba 3 evaluates.
    let reflect = wi.z * wo.z > 0.0;
    let eta = select(1.0 / b.ior, b.ior, wi.z > 0.0);
    var m = normalize(wi + wo * select(eta, 1.0, reflect));
    m *= select(-1.0, 1.0, m.z > 0.0);
    // Microfacets seen from behind by either direction contribute nothing.
    if dot(wi, m) * wi.z <= 0.0 || dot(wo, m) * wo.z <= 0.0 {
        return zero;
    }
    let sgn = select(-1.0, 1.0, wi.z > 0.0);
    let d = mf_d(b.alpha, b.flags, m);
    let g = mf_g1(b.alpha, b.flags, wi, m) * mf_g1(b.alpha, b.flags, wo, m);
    let fr = fresnel_dielectric(abs(dot(wi, m)), eta);
    let d_vis = mf_pdf(b.alpha, b.flags, wi * sgn, m);
    if reflect {
        let fcos = b.albedo * (fr * d * g / (4.0 * abs(wi.z)));
        return BsdfEval(fcos, fr * d_vis / (4.0 * abs(dot(wo, m))));
    }
    let denom = dot(wi, m) + eta * dot(wo, m);
    // Radiance mode: Walter's η² and the 1/η² of radiance compression cancel.
    let fcos = b.albedo * abs((1.0 - fr) * d * g * dot(wi, m) * dot(wo, m) / (wi.z * denom * denom));
    let pdf = abs((1.0 - fr) * d_vis * eta * eta * dot(wo, m) / (denom * denom));
    return BsdfEval(fcos, pdf);
}
#endif
