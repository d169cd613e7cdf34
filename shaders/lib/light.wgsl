// Next-event estimation for point lights (delta lights: every one is
// sampled at every non-delta vertex; no MIS, a BSDF-sampled ray never hits
// one).

#import scene
#import offset
#import intersect
#import bsdf
#import integrator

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
