// The path integrator: one path's state and its step from one surface to
// the next (what light arrives there, which way the path goes on). The
// entry point (trace.wgsl) starts paths and averages what they gather.

#import types
#import scene
#import material
#import rng
#import camera
#import offset
#import intersect
#import surface
#import integrator
#import bsdf
#import light
#ifdef EMITTERS
#import emitter
#endif
#import sampling
#ifdef INDEX_MATCHED
#import matched
#endif
#ifdef ENVIRONMENT
#import environment
#endif

// Russian roulette from this many bounces on, with survival probability
// min(RR_SCALE × max throughput, 0.95). Mitsuba 3's path integrator uses
// a scale of 1; measured by efficiency 1/(relMSE × seconds) at 64x64
// (BENCHMARKS.md), 4 keeps dim paths alive long enough to pay for
// themselves: fig7 1.40x, the bunny room 1.28x, the Cornell box 1.04x the
// efficiency of 1 (8 gains nothing more). Unbiased at any scale: a path
// that survives is divided by its survival probability.
const RR_DEPTH: u32 = 5u;
const RR_MAX_SURVIVAL: f32 = 0.95;
const RR_SCALE: f32 = 4.0;
// A hard stop on segments (bounces and index-matched crossings) that only an
// unbounded path in a lossless trap reaches: with survival <= 0.95 per
// bounce past RR_DEPTH, a path of real bounces reaches it with probability
// below 0.95^1019 ≈ 2e-23, so the bias it adds is nil; it also ends a path
// caught between index-matched surfaces (which a valid scene cannot make).
const PATH_BOUNCE_CAP: u32 = 1024u;

fn max3(v: vec3<f32>) -> f32 {
    return max(v.x, max(v.y, v.z));
}

// The state of one path in flight: what the next segment needs, and what
// multiple importance sampling needs at its end (in the spirit of pbrt-v4's
// wavefront ray work items).
struct Path {
    ray: Ray,
    throughput: vec3<f32>,
    // Radiance gathered so far.
    radiance: vec3<f32>,
    // Product of η² over refractions so far (see BsdfSample.eta2).
    eta2: f32,
    // Surface interactions so far.
    bounces: u32,
    // Segments traced so far (bounces plus index-matched crossings).
    segments: u32,
    // The solid-angle pdf of the BSDF sample that chose `ray`; 0 when no
    // light sampling could have found what it hits (a camera ray, a delta
    // bounce), so an emitter it hits counts in full.
    bsdf_pdf: f32,
}

// A new camera path for sample `sample` of `pixel`, and its random stream.
fn path_start(pixel: vec2<u32>, sample: u32, rng: ptr<function, Rng>) -> Path {
    *rng = rng_new(pixel.y * frame.width + pixel.x, sample, frame.seed);
    return Path(camera_ray(pixel, rng), vec3<f32>(1.0), vec3<f32>(0.0), 1.0, 0u, 0u, 0.0);
}

// Extends the path by one segment; false once it has ended.
fn path_step(path: ptr<function, Path>, rng: ptr<function, Rng>) -> bool {
#ifdef DEFERRED_SHADOWS
    // The shadow ray the last step deferred walks the triangle BVH beside
    // this step's ray (intersect.wgsl), and brings its light now.
    let walk_ray = !deferred.last;
    let hit = closest_hit_with_deferred((*path).ray, walk_ray);
    (*path).radiance += deferred.radiance;
    deferred.radiance = vec3<f32>(0.0);
    if !walk_ray {
        deferred.last = false;
        return false;
    }
    if path_shade(path, hit, rng) {
        return true;
    }
    // An ended path whose last shadow ray waits: one more step, for it.
    deferred.last = deferred.waiting;
    return deferred.last;
#else
    return path_shade(path, closest_hit((*path).ray), rng);
#endif
}

// Extends the path by the segment that ends at `hit`, the closest hit of
// its ray (a miss: T_INFINITY): gathers what arrives there and picks the
// next ray; false once the path has ended. It names no material and no
// light: surfaces answer through the BSDF seam (bsdf.wgsl), lights through
// light.wgsl (points) and emitter.wgsl (areas).
fn path_shade(path: ptr<function, Path>, hit: Hit, rng: ptr<function, Rng>) -> bool {
    let ray = (*path).ray;
    if hit.t == T_INFINITY {
#ifdef ENVIRONMENT
        // The environment: in full after a camera ray or a delta bounce,
        // else weighted against its light sample (light.wgsl).
        var weight = 1.0;
        if (*path).bsdf_pdf > 0.0 {
            if LIGHT_SAMPLING == LIGHT_SAMPLING_NEE {
                weight = 0.0;
            } else if LIGHT_SAMPLING == LIGHT_SAMPLING_MIS {
                weight = power_heuristic((*path).bsdf_pdf, env_pdf(ray.dir));
            }
        }
        if weight > 0.0 {
            (*path).radiance += (*path).throughput * env_radiance(ray.dir) * weight;
        }
#else
        (*path).radiance += (*path).throughput * frame.background;
#endif
        return false;
    }
    (*path).segments += 1u;
    if (*path).segments > PATH_BOUNCE_CAP {
        return false;
    }
#ifdef INDEX_MATCHED
    // Index-matched glass: carry straight on, tinted, without a bounce or a
    // random number, so a clear one changes nothing in the image.
    let crossed = material_at(prim_material(hit.kind, hit.prim, hit.instance));
    if index_matched(crossed) {
        // The ray goes on along the same line (no offset off the line, which
        // would shift what is seen through it): self-exclusion skips the
        // surface crossed, and the conservative sphere roots a coincident
        // surface; a triangle's neighbours at the crossing lie behind it.
        let surf = surface(ray, hit);
        (*path).throughput *= crossed.albedo;
        let entering = dot(ray.dir, surf.ng) < 0.0;
        (*path).ray = Ray(ray.origin + hit.t * ray.dir, ray.dir, spawned_from(hit.kind, hit.prim, entering), surf.error, hit.instance);
        return max3((*path).throughput) > 0.0;
    }
#endif
    let bounces = (*path).bounces + 1u;
    (*path).bounces = bounces;
    let surf = surface(ray, hit);
    let m = material_at(surf.material);
#ifdef EMITTERS
    // An emitter hit: in full after a camera ray or a delta bounce, else
    // weighted against the light sample that could have found it.
    if any(m.emission > vec3<f32>(0.0)) {
        let le = emitted(m, surf.ng, -ray.dir);
        var weight = 1.0;
        if (*path).bsdf_pdf > 0.0 {
            if LIGHT_SAMPLING == LIGHT_SAMPLING_NEE {
                weight = 0.0;
            } else if LIGHT_SAMPLING == LIGHT_SAMPLING_MIS {
                weight = power_heuristic((*path).bsdf_pdf, emitter_pdf(hit.kind, hit.prim, ray.origin, ray.dir, hit.t, surf.ng));
            }
        }
        (*path).radiance += (*path).throughput * le * weight;
    }
#endif
    if bounces > MAX_BOUNCES {
        return false;
    }
    let p = surf.p;
    // Normals on the side the ray came from: diffuse and mirror surfaces
    // act alike on both sides. The shading normal picks the side the BSDF
    // acts on, the geometric one where rays leave and light can arrive:
    // where the two disagree (an interpolated normal turned away from the
    // viewer near a silhouette) the BSDF is the one on the shading normal's
    // far side, as in pbrt-v4 (its BxDFs' hemisphere tests in the shading
    // frame) and Mitsuba 3 (twosided: the back BSDF when the shading
    // frame's cos θ of the incoming direction is negative).
    let front = dot(ray.dir, surf.ng) < 0.0;
    let shading_front = dot(ray.dir, surf.ns) < 0.0;
    // A one-sided surface seen from behind its shading normal is black and
    // opaque (Mitsuba's diffuse, conductor and plastic: no lobe below their
    // shading frame).
    if !shading_front && (m.flags & SCATTER_ONE_SIDED) != 0u {
        return false;
    }
    let n = select(-surf.ng, surf.ng, front);
    let ns = select(-surf.ns, surf.ns, shading_front);
    // Glass tells inside from outside by the shading normal turned to the
    // outward geometric side, which also bends the interface.
    let ns_out = select(-surf.ns, surf.ns, dot(surf.ns, surf.ng) >= 0.0);
    let f = BsdfFrame(-ray.dir, n, ns, surf.ng, ns_out);
    let b = bsdf_at(m, surf.uv);
    if !bsdf_is_delta(b) {
        let o = ShadowOrigin(p, n, surf.ng, surf.offset_scale, surf.error, hit.kind, hit.prim, hit.instance);
        // The number that picks a light (ONE_LIGHT); drawn only then.
        var u_light = 0.0;
#ifdef ONE_LIGHT
        u_light = rand(rng);
#endif
        (*path).radiance += (*path).throughput * point_lights(b, f, o, u_light);
#ifdef EMITTERS
        if LIGHT_SAMPLING != LIGHT_SAMPLING_BSDF {
            let u = rand2(rng);
            let v = rand2(rng);
            (*path).radiance += (*path).throughput * sample_area_lights(b, f, o, u, v);
        }
#endif
#ifdef ENVIRONMENT
        if LIGHT_SAMPLING != LIGHT_SAMPLING_BSDF {
            let u = rand2(rng);
            let v = rand2(rng);
            (*path).radiance += (*path).throughput * sample_environment_light(b, f, o, u, v);
        }
#endif
#ifdef DEFERRED_SHADOWS
        // The light a deferred shadow ray is to bring, seen from the camera.
        deferred.radiance *= (*path).throughput;
#endif
        if !INDIRECT {
            return false;
        }
    }
    let u_bsdf = rand2(rng);
    // The lobe choice of a layered or rough dielectric BSDF (smooth glass
    // decides by u_bsdf.x, so scenes without these draw nothing more).
    var u_lobe = 0.0;
#ifdef LOBE_CHOICE
    u_lobe = rand(rng);
#endif
    let s = bsdf_sample(b, f, u_bsdf, u_lobe);
    // A shading normal can send a reflection below the geometric surface:
    // end such paths rather than leak light through it.
    if dot(s.dir, s.side) <= 0.0 {
        return false;
    }
    var throughput = (*path).throughput * s.weight;
    (*path).eta2 *= s.eta2;
    (*path).bsdf_pdf = select(s.pdf, 0.0, s.delta);
    // Past the last bounce only the background (and emitters) could still
    // arrive.
    var nothing_beyond = all(frame.background == vec3<f32>(0.0));
#ifdef EMITTERS
    nothing_beyond = false;
#endif
#ifdef ENVIRONMENT
    nothing_beyond = false;
#endif
    if max3(throughput) <= 0.0 || (bounces == MAX_BOUNCES && nothing_beyond) {
        return false;
    }
    if bounces >= RR_DEPTH {
        let q = min(RR_SCALE * max3(throughput * (*path).eta2), RR_MAX_SURVIVAL);
        if rand(rng) >= q {
            return false;
        }
        throughput /= q;
    }
    (*path).throughput = throughput;
    // Spawned on the side s.side points to; into the primitive when that is
    // against the outward normal.
    let inward = dot(s.side, surf.ng) < 0.0;
    (*path).ray = Ray(offset_ray_origin(p, s.side, surf.offset_scale), s.dir, spawned_from(hit.kind, hit.prim, inward), surf.error, hit.instance);
    return true;
}
