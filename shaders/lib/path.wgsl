// The path integrator: one path's state and its step from one surface to
// the next (what light arrives there, which way the path goes on). The
// entry point (trace.wgsl) starts paths and averages what they gather.

#import types
#import scene
#import rng
#import camera
#import offset
#import intersect
#import surface
#import light
#import material
#ifdef INDEX_MATCHED
#import matched
#endif
#ifdef TEXTURES
#import texture
#endif

// Maximum surface interactions on a path (0xffffffff: unbounded, Russian
// roulette ends paths). Mitsuba's max_depth is this plus one.
override MAX_BOUNCES: u32 = 4294967295u;
// Shadow rays on/off (the seed's figure 1 has none).
override SHADOWS: bool = true;
// false: a diffuse hit ends the path after direct light (Whitted style).
override INDIRECT: bool = true;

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

// The state of one path in flight.
struct Path {
    ray: Ray,
    throughput: vec3<f32>,
    // Radiance gathered so far.
    radiance: vec3<f32>,
    // Product of η² over refractions so far (see Scatter.eta2).
    eta2: f32,
    // Surface interactions so far.
    bounces: u32,
    // Segments traced so far (bounces plus index-matched crossings).
    segments: u32,
}

// A new camera path for sample `sample` of `pixel`, and its random stream.
fn path_start(pixel: vec2<u32>, sample: u32, rng: ptr<function, Rng>) -> Path {
    *rng = rng_new(pixel.y * frame.width + pixel.x, sample, frame.seed);
    return Path(camera_ray(pixel, rng), vec3<f32>(1.0), vec3<f32>(0.0), 1.0, 0u, 0u);
}

// Extends the path by one segment; false once it has ended.
fn path_step(path: ptr<function, Path>, rng: ptr<function, Rng>) -> bool {
    return path_shade(path, closest_hit((*path).ray), rng);
}

// Extends the path by the segment that ends at `hit`, the closest hit of
// its ray (a miss: T_INFINITY): gathers what arrives there and picks the
// next ray; false once the path has ended.
fn path_shade(path: ptr<function, Path>, hit: Hit, rng: ptr<function, Rng>) -> bool {
    let ray = (*path).ray;
    if hit.t == T_INFINITY {
        (*path).radiance += (*path).throughput * frame.background;
        return false;
    }
    (*path).segments += 1u;
    if (*path).segments > PATH_BOUNCE_CAP {
        return false;
    }
#ifdef INDEX_MATCHED
    // Index-matched glass: carry straight on, tinted, without a bounce or a
    // random number, so a clear one changes nothing in the image.
    let crossed = materials[prim_material(hit.kind, hit.prim)];
    if index_matched(crossed) {
        // The ray goes on along the same line (no offset off the line, which
        // would shift what is seen through it): self-exclusion skips the
        // surface crossed, and the conservative sphere roots a coincident
        // surface; a triangle's neighbours at the crossing lie behind it.
        let surf = surface(ray, hit);
        (*path).throughput *= crossed.albedo;
        let entering = dot(ray.dir, surf.ng) < 0.0;
        (*path).ray = Ray(ray.origin + hit.t * ray.dir, ray.dir, spawned_from(hit.kind, hit.prim, entering), surf.error);
        return max3((*path).throughput) > 0.0;
    }
#endif
    let bounces = (*path).bounces + 1u;
    (*path).bounces = bounces;
    if bounces > MAX_BOUNCES {
        return false;
    }
    let surf = surface(ray, hit);
    let p = surf.p;
    let m = materials[surf.material];
    // Normals on the side the ray came from: diffuse and mirror surfaces
    // act alike on both sides.
    let front = dot(ray.dir, surf.ng) < 0.0;
    let n = select(-surf.ng, surf.ng, front);
    let ns = select(-surf.ns, surf.ns, front);
    var s = Scatter(ray.dir, vec3<f32>(0.0), n, 1.0);
#ifdef DIFFUSE
    if m.kind == MATERIAL_DIFFUSE {
        var albedo = m.albedo;
#ifdef TEXTURES
        if m.texture != NONE {
            albedo = texture_sample(m.texture, surf.uv);
        }
#endif
        (*path).radiance += (*path).throughput * albedo * INV_PI * direct_irradiance(p, n, ns, surf.offset_scale, surf.error, spawned_from(hit.kind, hit.prim, dot(n, surf.ng) < 0.0));
        if !INDIRECT {
            return false;
        }
        let u = rand2(rng);
        s = scatter_diffuse(ns, albedo, u.x, u.y);
        s.side = n;
    }
#endif
#ifdef MIRROR
    if m.kind == MATERIAL_MIRROR {
        s = scatter_mirror(ray.dir, ns, m);
        s.side = n;
    }
#endif
#ifdef GLASS
    if m.kind == MATERIAL_GLASS {
        // Inside and outside come from the geometric normal; the shading
        // normal bends the interface.
        s = scatter_glass(ray.dir, select(-surf.ns, surf.ns, dot(surf.ns, surf.ng) >= 0.0), surf.ng, m, rand(rng));
    }
#endif
    // A shading normal can send a reflection below the geometric surface:
    // end such paths rather than leak light through it.
    if dot(s.dir, s.side) <= 0.0 {
        return false;
    }
    var throughput = (*path).throughput * s.weight;
    (*path).eta2 *= s.eta2;
    // Past the last bounce only the background could still arrive.
    let background_black = all(frame.background == vec3<f32>(0.0));
    if max3(throughput) <= 0.0 || (bounces == MAX_BOUNCES && background_black) {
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
    (*path).ray = Ray(offset_ray_origin(p, s.side, surf.offset_scale), s.dir, spawned_from(hit.kind, hit.prim, inward), surf.error);
    return true;
}

