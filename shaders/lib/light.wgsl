// Next-event estimation: point lights (delta lights: every one is sampled
// at every non-delta vertex; no MIS, a BSDF-sampled ray never hits one)
// and area lights (one light sample per vertex, weighted against BSDF
// sampling by the power heuristic).

#import scene
#import material
#import offset
#import intersect
#import bsdf
#import integrator
#ifdef EMITTERS
#import emitter
#endif
#ifdef ENVIRONMENT
#import environment
#endif

// Shadow rays end at this fraction of the distance to the light.
const SHADOW_END: f32 = 0.99999952;

// Where shadow rays leave a surface point p: offset along the geometric
// normal to the side of the light (a rough dielectric is lit through from
// behind), skipping the primitive (kind, prim, instance) they leave.
struct ShadowOrigin {
    p: vec3<f32>,
    // The geometric normal on the viewer's side, and the outward one.
    n: vec3<f32>,
    ng_out: vec3<f32>,
    offset_scale: f32,
    error: f32,
    kind: u32,
    prim: u32,
    instance: u32,
}

// A shadow ray's origin and self-exclusion tag towards point `to`,
// its direction and distance.
struct ShadowRay {
    ray: Ray,
    dist: f32,
}

// A shadow ray along direction `dir` (to infinity).
fn shadow_ray_along(o: ShadowOrigin, dir: vec3<f32>) -> Ray {
    let side = select(-o.n, o.n, dot(dir, o.n) > 0.0);
    let source = spawned_from(o.kind, o.prim, dot(side, o.ng_out) < 0.0);
    return Ray(offset_ray_origin(o.p, side, o.offset_scale), dir, source, o.error, o.instance);
}

// A shadow ray to point `to`, aimed from its offset origin.
fn shadow_ray_to(o: ShadowOrigin, to: vec3<f32>) -> ShadowRay {
    var ray = shadow_ray_along(o, to - o.p);
    let d = to - ray.origin;
    let dist = length(d);
    ray.dir = d / dist;
    return ShadowRay(ray, dist);
}

#ifdef LIGHTS
#ifndef INLINE_LIGHTS
// Light i's record and the number of lights: loaded, or (a scene with few
// lights) literals of scene_code.
fn light_at(i: u32) -> PointLight {
    return lights[i];
}

fn light_count() -> u32 {
    return arrayLength(&lights);
}
#endif
#endif

// Sum over the lights of f·|cos θ|·I/d², with a shadow ray per light unless
// SHADOWS is off. For a diffuse surface this is the seed's
// P·albedo·max(N·ω, 0)/(4π²d²). The BSDF says which side it takes light
// from (reflectors only the viewer's); shadow rays leave towards the light
// (see ShadowOrigin).
fn point_lights(b: Bsdf, f: BsdfFrame, o: ShadowOrigin) -> vec3<f32> {
    var l = vec3<f32>(0.0);
#ifdef LIGHTS
    let p = o.p;
    for (var i = 0u; i < light_count(); i++) {
        let light = light_at(i);
        let to_light = light.position - p;
        let d2 = dot(to_light, to_light);
        let wi = to_light * inverseSqrt(d2);
        let fcos = bsdf_eval(b, f, wi) * spot_falloff(light, -wi);
        if all(fcos == vec3<f32>(0.0)) {
            continue;
        }
        if SHADOWS {
            // Stop short of the light by a few ulps of the distance (1 −
            // 2^-21), so the rounding of a surface through the light itself
            // does not shadow it, while a wall 1e-5 in front of a light still
            // does (a fixed 1e-5 of the distance let light leak through it).
            let sr = shadow_ray_to(o, light.position);
            let tr = transmittance(sr.ray, sr.dist * SHADOW_END);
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
// contribution f·|cos|·Le·V/pdf, weighted against BSDF sampling. The shadow
// ray leaves towards the light (see ShadowOrigin).
fn sample_area_lights(b: Bsdf, f: BsdfFrame, o: ShadowOrigin, u: vec2<f32>, v: vec2<f32>) -> vec3<f32> {
    let p = o.p;
    let ls = sample_emitter(p, u, v);
    if ls.pdf <= 0.0 {
        return vec3<f32>(0.0);
    }
    let d = ls.point - p;
    let wi = normalize(d);
    let le = emitted(material_at(ls.material), ls.n, -wi);
    if all(le == vec3<f32>(0.0)) {
        return vec3<f32>(0.0);
    }
    let e = bsdf_eval_pdf(b, f, wi);
    let fcos = e.fcos;
    if all(fcos == vec3<f32>(0.0)) {
        return vec3<f32>(0.0);
    }
    var weight = 1.0;
    if LIGHT_SAMPLING == LIGHT_SAMPLING_MIS {
        weight = power_heuristic(ls.pdf, e.pdf);
    }
    let sr = shadow_ray_to(o, ls.point);
    let tr = transmittance(sr.ray, sr.dist * AREA_SHADOW_END);
    return fcos * le * tr * (weight / ls.pdf);
}
#endif

#ifdef ENVIRONMENT
// Next-event estimation of the environment: one direction from its
// distribution, its shadow ray to infinity, weighted against BSDF sampling
// by the power heuristic (the escape in path.wgsl takes the other weight).
fn sample_environment_light(b: Bsdf, f: BsdfFrame, o: ShadowOrigin, u: vec2<f32>, v: vec2<f32>) -> vec3<f32> {
    let es = env_sample(u, v);
    if es.pdf <= 0.0 || all(es.radiance == vec3<f32>(0.0)) {
        return vec3<f32>(0.0);
    }
    let e = bsdf_eval_pdf(b, f, es.dir);
    if all(e.fcos == vec3<f32>(0.0)) {
        return vec3<f32>(0.0);
    }
    var weight = 1.0;
    if LIGHT_SAMPLING == LIGHT_SAMPLING_MIS {
        weight = power_heuristic(es.pdf, e.pdf);
    }
    let tr = transmittance(shadow_ray_along(o, es.dir), T_INFINITY);
    return e.fcos * es.radiance * tr * (weight / es.pdf);
}
#endif
