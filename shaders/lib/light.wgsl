// Next-event estimation for point lights.

#import scene
#import offset
#import intersect

// Shadow rays end at this fraction of the distance to the light.
const SHADOW_END: f32 = 0.99999952;

// Sum over the lights of the irradiance each delivers at p on a surface of
// shading normal ns: I·max(ns·ω, 0)/d², with a shadow ray per light unless
// SHADOWS is off. A diffuse BRDF albedo/π times this is the seed's
// P·albedo·max(N·ω, 0)/(4π²d²). n is the geometric normal on the lit side:
// shadow rays leave from there (and skip the primitive `source` they leave,
// see spawned_from), and lights behind it are not seen.
fn direct_irradiance(p: vec3<f32>, n: vec3<f32>, ns: vec3<f32>, offset_scale: f32, error: f32, source: u32) -> vec3<f32> {
    var e = vec3<f32>(0.0);
#ifdef LIGHTS
    let origin = offset_ray_origin(p, n, offset_scale);
    for (var i = 0u; i < arrayLength(&lights); i++) {
        let light = lights[i];
        let to_light = light.position - p;
        let d2 = dot(to_light, to_light);
        let cos_theta = dot(ns, to_light) * inverseSqrt(d2);
        if cos_theta <= 0.0 || dot(n, to_light) <= 0.0 {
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
            e += light.intensity * tr * (cos_theta / d2);
            continue;
        }
        e += light.intensity * (cos_theta / d2);
    }
#endif
    return e;
}
