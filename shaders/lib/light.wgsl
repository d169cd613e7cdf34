// Next-event estimation: point lights (delta lights: every one is sampled
// at every non-delta vertex; no MIS, a BSDF-sampled ray never hits one)
// and area lights (one light sample per vertex, weighted against BSDF
// sampling by the power heuristic).

#import scene
#import offset
#import intersect
#import bsdf
#import integrator
#ifdef EMITTERS
#import emitter
#endif

// Shadow rays end at this fraction of the distance to the light.
const SHADOW_END: f32 = 0.99999952;

// Sum over the lights of f·|cos θ|·I/d², with a shadow ray per light unless
// SHADOWS is off. For a diffuse surface this is the seed's
// P·albedo·max(N·ω, 0)/(4π²d²). f.n is the geometric normal on the lit
// side: shadow rays leave from there (and skip the primitive `source` they
// leave, see spawned_from), and lights behind it are not seen.
fn point_lights(p: vec3<f32>, b: Bsdf, f: BsdfFrame, offset_scale: f32, error: f32, source: u32) -> vec3<f32> {
    var l = vec3<f32>(0.0);
#ifdef LIGHTS
    let origin = offset_ray_origin(p, f.n, offset_scale);
    for (var i = 0u; i < arrayLength(&lights); i++) {
        let light = lights[i];
        let to_light = light.position - p;
        let d2 = dot(to_light, to_light);
        let wi = to_light * inverseSqrt(d2);
        let fcos = bsdf_eval(b, f, wi);
        if all(fcos == vec3<f32>(0.0)) {
            continue;
        }
        if SHADOWS {
            // Stop short of the light by a few ulps of the distance (1 −
            // 2^-21), so the rounding of a surface through the light itself
            // does not shadow it, while a wall 1e-5 in front of a light still
            // does (a fixed 1e-5 of the distance let light leak through it).
            let to_light_o = light.position - origin;
            let dist = length(to_light_o);
            let tr = transmittance(Ray(origin, to_light_o / dist, source, error), dist * SHADOW_END);
            if all(tr == vec3<f32>(0.0)) {
                continue;
            }
            l += fcos * light.intensity * tr / d2;
            continue;
        }
        l += fcos * light.intensity / d2;
    }
#endif
    return l;
}

#ifdef EMITTERS
// Shadow rays to an area light end this fraction short of the sampled
// point, so the light's own surface (whose intersection carries a few ulps
// of error, more for conservative sphere roots) never shadows itself.
const AREA_SHADOW_END: f32 = 0.99998;

// Next-event estimation at a non-delta surface: one light sample's
// contribution f·|cos|·Le·V/pdf, weighted against BSDF sampling. p is the
// shading point, the shadow ray leaves from it offset along f.n (skipping
// the primitive `source`, see spawned_from).
fn sample_area_lights(p: vec3<f32>, b: Bsdf, f: BsdfFrame, offset_scale: f32, error: f32, source: u32, u: vec2<f32>, v: vec2<f32>) -> vec3<f32> {
    let ls = sample_emitter(p, u, v);
    if ls.pdf <= 0.0 {
        return vec3<f32>(0.0);
    }
    let d = ls.point - p;
    let wi = normalize(d);
    let le = emitted(materials[ls.material], ls.n, -wi);
    if all(le == vec3<f32>(0.0)) || dot(wi, f.n) <= 0.0 {
        return vec3<f32>(0.0);
    }
    let fcos = bsdf_eval(b, f, wi);
    if all(fcos == vec3<f32>(0.0)) {
        return vec3<f32>(0.0);
    }
    var weight = 1.0;
    if LIGHT_SAMPLING == LIGHT_SAMPLING_MIS {
        weight = power_heuristic(ls.pdf, bsdf_pdf(b, f, wi));
    }
    let origin = offset_ray_origin(p, f.n, offset_scale);
    let to_light = ls.point - origin;
    let dist = length(to_light);
    let tr = transmittance(Ray(origin, to_light / dist, source, error), dist * AREA_SHADOW_END);
    return fcos * le * tr * (weight / ls.pdf);
}
#endif
