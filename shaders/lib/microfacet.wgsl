// The GGX (Trowbridge-Reitz) microfacet distribution, isotropic, in a local
// frame whose +z is the macro normal: the distribution D, Smith's masking
// G1 and the separable G = G1(wi)·G1(wo) Mitsuba 3 uses (its
// MicrofacetDistribution::G), and sampling of the visible normals (Heitz,
// "Sampling the GGX Distribution of Visible Normals", JCGT 7(4), 2018;
// Mitsuba's sample_visible = true). The BSDFs built on it are
// bsdf_conductor, bsdf_plastic and the rough branch of bsdf_glass; the host
// twin in src/microfacet.rs tabulates the same functions.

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
