// The BSDF seam: what the integrator (path.wgsl) asks of a surface, and
// nothing about which material it is. Each BSDF lives in a module of its
// own (bsdf_<kind>.wgsl, its scene keys in its header) behind its feature
// flag; this module only dispatches on the kind. Adding a BSDF is a module,
// a tag (src/gpu/constants.rs) and a line in each function below.
//
//   bsdf_sample(b, f, u, u_lobe)  a direction with weight f·|cos|/pdf, its
//                          pdf, and whether it came from a delta lobe
//                          (u_lobe picks the lobe of a layered BSDF)
//   bsdf_eval_pdf(b, f, wi)  f·|cos θi| for a direction and the solid-angle
//                          pdf bsdf_sample has for it (both 0 for delta
//                          lobes); bsdf_eval and bsdf_pdf are its halves
//
// Directions point away from the surface; `f.wo` towards where the path
// came from.

#import types
#import scene
#import sampling
#ifdef TEXTURES
#import texture
#endif
#ifdef DIFFUSE
#import bsdf_diffuse
#endif
#ifdef MIRROR
#import bsdf_mirror
#endif
#ifdef GLASS
#import bsdf_glass
#endif
#ifdef CONDUCTOR
#import bsdf_conductor
#endif
#ifdef PLASTIC
#import bsdf_plastic
#endif

// A material evaluated at a hit (its texture looked up).
struct Bsdf {
    albedo: vec3<f32>,
    kind: u32,
    // Glass and plastic: relative index inside / outside; glass' Fresnel
    // mode.
    ior: f32,
    fresnel: u32,
    // GGX roughness (0: smooth).
    alpha: f32,
    flags: u32,
    // Conductor: the complex index.
    eta: vec3<f32>,
    k: vec3<f32>,
    // Plastic: its transmittance table, the specular lobe's sampling
    // weight and its base's scale (see Material).
    table: u32,
    specular_weight: f32,
    diffuse_scale: f32,
}

// The local frame at a hit.
struct BsdfFrame {
    // Towards where the path came from (unit).
    wo: vec3<f32>,
    // The geometric normal, and the shading normal, on wo's side.
    n: vec3<f32>,
    ns: vec3<f32>,
    // The outward geometric normal and the shading normal on its side
    // (glass tells inside from outside by them).
    ng_out: vec3<f32>,
    ns_out: vec3<f32>,
}

struct BsdfSample {
    dir: vec3<f32>,
    // f·|cos θ|/pdf: what the path throughput is multiplied by.
    weight: vec3<f32>,
    // Solid-angle pdf of `dir` (0 for a delta lobe).
    pdf: f32,
    delta: bool,
    // The spawned ray leaves on the side this (unit) vector points to.
    side: vec3<f32>,
    // η² of a refraction (1 otherwise); Russian roulette divides it out of
    // the throughput as Mitsuba 3 does, so radiance scaling at interfaces
    // does not decide a path's survival.
    eta2: f32,
}

// f·|cos θ| towards a direction, and the pdf of sampling it.
struct BsdfEval {
    fcos: vec3<f32>,
    pdf: f32,
}

fn bsdf_at(m: Material, uv: vec2<f32>) -> Bsdf {
    var albedo = m.albedo;
#ifdef TEXTURES
    if m.texture != NONE {
        albedo *= texture_sample(m.texture, uv);
    }
#endif
    return Bsdf(albedo, m.kind, m.ior, m.fresnel, m.alpha, m.flags, m.eta, m.k, m.table, m.specular_weight, m.diffuse_scale);
}

// Whether every lobe is a delta (no light sampling can reach it).
fn bsdf_is_delta(b: Bsdf) -> bool {
    return (b.kind == MATERIAL_MIRROR) || ((b.kind == MATERIAL_GLASS || b.kind == MATERIAL_CONDUCTOR) && b.alpha == 0.0);
}

fn bsdf_sample(b: Bsdf, f: BsdfFrame, u: vec2<f32>, u_lobe: f32) -> BsdfSample {
    var s = BsdfSample(f.n, vec3<f32>(0.0), 0.0, true, f.n, 1.0);
#ifdef DIFFUSE
    if b.kind == MATERIAL_DIFFUSE {
        s = diffuse_sample(b, f, u);
    }
#endif
#ifdef MIRROR
    if b.kind == MATERIAL_MIRROR {
        s = mirror_sample(b, f);
    }
#endif
#ifdef GLASS
    if b.kind == MATERIAL_GLASS {
        s = glass_sample(b, f, u, u_lobe);
    }
#endif
#ifdef CONDUCTOR
    if b.kind == MATERIAL_CONDUCTOR {
        s = conductor_sample(b, f, u, u_lobe);
    }
#endif
#ifdef PLASTIC
    if b.kind == MATERIAL_PLASTIC {
        s = plastic_sample(b, f, u, u_lobe);
    }
#endif
    return s;
}

fn bsdf_eval_pdf(b: Bsdf, f: BsdfFrame, wi: vec3<f32>) -> BsdfEval {
    var e = BsdfEval(vec3<f32>(0.0), 0.0);
#ifdef DIFFUSE
    if b.kind == MATERIAL_DIFFUSE {
        e = BsdfEval(diffuse_eval(b, f, wi), diffuse_pdf(f, wi));
    }
#endif
#ifdef MICROFACET
#ifdef GLASS
    if b.kind == MATERIAL_GLASS {
        e = glass_eval_pdf(b, f, wi);
    }
#endif
#endif
#ifdef CONDUCTOR
    if b.kind == MATERIAL_CONDUCTOR {
        e = conductor_eval_pdf(b, f, wi);
    }
#endif
#ifdef PLASTIC
    if b.kind == MATERIAL_PLASTIC {
        e = plastic_eval_pdf(b, f, wi);
    }
#endif
    return e;
}

fn bsdf_eval(b: Bsdf, f: BsdfFrame, wi: vec3<f32>) -> vec3<f32> {
    return bsdf_eval_pdf(b, f, wi).fcos;
}

fn bsdf_pdf(b: Bsdf, f: BsdfFrame, wi: vec3<f32>) -> f32 {
    return bsdf_eval_pdf(b, f, wi).pdf;
}
