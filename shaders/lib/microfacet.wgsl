// Isotropic microfacet distributions in a local frame whose +z is the macro
// normal: GGX (Trowbridge-Reitz) and, with BECKMANN, Beckmann-Spizzichino
// (Mitsuba 3's default), each's D, Smith's masking G1 and the separable
// G = G1(wi)·G1(wo) Mitsuba uses (its MicrofacetDistribution::G). GGX
// normals are drawn from the visible normals (Heitz, "Sampling the GGX
// Distribution of Visible Normals", JCGT 7(4), 2018; Mitsuba's
// sample_visible = true), Beckmann's by D(m)·cos θ_m (Walter et al.,
// "Microfacet Models for Refraction through Rough Surfaces", EGSR 2007):
// the same BSDF, noisier at grazing angles than Mitsuba's visible Beckmann
// sampling. The mf_* functions pick by the material's MICROFACET_BECKMANN
// flag; the BSDFs built on them are bsdf_conductor, bsdf_plastic and the
// rough branch of bsdf_glass; the host twin in src/microfacet.rs tabulates
// the same functions.

#import types

// D(m) for a unit microfacet normal m in the local frame.
fn ggx_d(alpha: f32, m: vec3<f32>) -> f32 {
    if m.z <= 0.0 {
        return 0.0;
    }
    let a2 = alpha * alpha;
    let c2 = m.z * m.z;
    let t = c2 * (a2 - 1.0) + 1.0;
    return a2 / (PI * t * t);
}

// Smith's G1 for direction v seen on microfacet m: 0 where v sees the
// microfacet's back (Walter et al. 2007, eq. 34's χ⁺ term).
fn ggx_g1(alpha: f32, v: vec3<f32>, m: vec3<f32>) -> f32 {
    if dot(v, m) * v.z <= 0.0 {
        return 0.0;
    }
    let z2 = v.z * v.z;
    let tan2_alpha2 = alpha * alpha * max(0.0, 1.0 - z2) / z2;
    return 2.0 / (1.0 + sqrt(1.0 + tan2_alpha2));
}

// The density of visible normals seen from wi (wi.z > 0), per solid angle
// of m: G1(wi, m)·max(0, wi·m)·D(m)/wi.z.
fn ggx_pdf_visible(alpha: f32, wi: vec3<f32>, m: vec3<f32>) -> f32 {
    if wi.z <= 0.0 {
        return 0.0;
    }
    return ggx_g1(alpha, wi, m) * abs(dot(wi, m)) * ggx_d(alpha, m) / wi.z;
}

// A microfacet normal drawn from the visible normals seen from wi (wi.z > 0):
// stretch wi to the unit-roughness configuration, sample the projected
// hemisphere there (a disk point warped towards wi), unstretch.
fn ggx_sample_visible(alpha: f32, wi: vec3<f32>, u: vec2<f32>) -> vec3<f32> {
    let wh = normalize(vec3<f32>(alpha * wi.x, alpha * wi.y, wi.z));
    let len2 = wh.x * wh.x + wh.y * wh.y;
    var t1 = vec3<f32>(1.0, 0.0, 0.0);
    if len2 > 0.0 {
        t1 = vec3<f32>(-wh.y, wh.x, 0.0) * inverseSqrt(len2);
    }
    let t2 = cross(wh, t1);
    let r = sqrt(u.x);
    let phi = 2.0 * PI * u.y;
    let p1 = r * cos(phi);
    let s = 0.5 * (1.0 + wh.z);
    let p2 = (1.0 - s) * sqrt(max(0.0, 1.0 - p1 * p1)) + s * r * sin(phi);
    let nh = p1 * t1 + p2 * t2 + sqrt(max(0.0, 1.0 - p1 * p1 - p2 * p2)) * wh;
    return normalize(vec3<f32>(alpha * nh.x, alpha * nh.y, max(1e-6, nh.z)));
}

#ifdef BECKMANN
// Beckmann's D(m) (Walter et al. eq. 25).
fn beckmann_d(alpha: f32, m: vec3<f32>) -> f32 {
    if m.z <= 0.0 {
        return 0.0;
    }
    let a2 = alpha * alpha;
    let c2 = m.z * m.z;
    return exp(-(1.0 - c2) / (c2 * a2)) / (PI * a2 * c2 * c2);
}

// Smith's G1 for Beckmann normals: Walter et al.'s rational fit (eq. 27),
// as Mitsuba 3 evaluates it (1 at normal incidence, 0 on the back).
fn beckmann_g1(alpha: f32, v: vec3<f32>, m: vec3<f32>) -> f32 {
    if dot(v, m) * v.z <= 0.0 {
        return 0.0;
    }
    let xy = alpha * alpha * max(0.0, 1.0 - v.z * v.z);
    if xy == 0.0 {
        return 1.0;
    }
    let a = sqrt(v.z * v.z / xy);
    if a >= 1.6 {
        return 1.0;
    }
    return (3.535 * a + 2.181 * a * a) / (1.0 + 2.276 * a + 2.577 * a * a);
}

// A Beckmann normal drawn by D(m)·cos θ_m: tan² θ = −α² ln(1 − u.x),
// φ = 2π u.y (Walter et al. eqs. 28-29).
fn beckmann_sample(alpha: f32, u: vec2<f32>) -> vec3<f32> {
    let tan2 = -alpha * alpha * log(max(1.0 - u.x, 1e-30));
    let c = inverseSqrt(1.0 + tan2);
    let s = sqrt(max(0.0, 1.0 - c * c));
    let phi = 2.0 * PI * u.y;
    return vec3<f32>(s * cos(phi), s * sin(phi), c);
}
#endif

fn mf_beckmann(flags: u32) -> bool {
#ifdef BECKMANN
    return (flags & MICROFACET_BECKMANN) != 0u;
#else
    return false;
#endif
}

fn mf_d(alpha: f32, flags: u32, m: vec3<f32>) -> f32 {
#ifdef BECKMANN
    if mf_beckmann(flags) {
        return beckmann_d(alpha, m);
    }
#endif
    return ggx_d(alpha, m);
}

fn mf_g1(alpha: f32, flags: u32, v: vec3<f32>, m: vec3<f32>) -> f32 {
#ifdef BECKMANN
    if mf_beckmann(flags) {
        return beckmann_g1(alpha, v, m);
    }
#endif
    return ggx_g1(alpha, v, m);
}

// A microfacet normal for wi (wi.z > 0); a Beckmann one may face away from
// wi (the caller then has no sample).
fn mf_sample(alpha: f32, flags: u32, wi: vec3<f32>, u: vec2<f32>) -> vec3<f32> {
#ifdef BECKMANN
    if mf_beckmann(flags) {
        return beckmann_sample(alpha, u);
    }
#endif
    return ggx_sample_visible(alpha, wi, u);
}

// The density of mf_sample's normals for wi (wi.z > 0), per solid angle.
fn mf_pdf(alpha: f32, flags: u32, wi: vec3<f32>, m: vec3<f32>) -> f32 {
#ifdef BECKMANN
    if mf_beckmann(flags) {
        return beckmann_d(alpha, m) * max(m.z, 0.0);
    }
#endif
    return ggx_pdf_visible(alpha, wi, m);
}

// D·G1(wi)·G1(wo)·|wi·m| / (|wi.z|·mf_pdf(m)): a sampled normal's weight in
// f·cos/pdf, Fresnel and radiance scaling aside (Walter et al. eq. 41); for
// GGX's visible normals it reduces to G1(wo, m).
fn mf_weight(alpha: f32, flags: u32, wi: vec3<f32>, wo: vec3<f32>, m: vec3<f32>) -> f32 {
#ifdef BECKMANN
    if mf_beckmann(flags) {
        if m.z <= 0.0 || wi.z == 0.0 {
            return 0.0;
        }
        return beckmann_g1(alpha, wi, m) * beckmann_g1(alpha, wo, m) * abs(dot(wi, m)) / (abs(wi.z) * m.z);
    }
#endif
    return ggx_g1(alpha, wo, m);
}
