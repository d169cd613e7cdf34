// Entry point: one invocation per pixel adds `frame.samples_per_dispatch`
// path-traced samples to the pixel's running sum (progressive accumulation).
// Modules are joined by src/specialise.rs: `#import name` pulls in
// shaders/lib/name.wgsl once; `#ifdef FEATURE` blocks are kept only when the
// scene uses the feature (spheres, lights, each material kind).

#import types
#import rng
#import sampling
#import camera
#import offset
#import intersect
#import light
#import material

// Maximum surface interactions on a path (0xffffffff: unbounded, Russian
// roulette ends paths). Mitsuba's max_depth is this plus one.
override MAX_BOUNCES: u32 = 4294967295u;
// Shadow rays on/off (the seed's figure 1 has none).
override SHADOWS: bool = true;
// false: a diffuse hit ends the path after direct light (Whitted style).
override INDIRECT: bool = true;

// Russian roulette from this many bounces on, with survival probability
// min(max throughput, 0.95), as Mitsuba 3's path integrator.
const RR_DEPTH: u32 = 5u;
const RR_MAX_SURVIVAL: f32 = 0.95;
// A hard stop that only an unbounded path in a lossless trap reaches: with
// survival <= 0.95 per bounce past RR_DEPTH, reaching it has probability
// below 0.95^1019 ≈ 2e-23, so the bias it adds is nil.
const PATH_BOUNCE_CAP: u32 = 1024u;

@group(0) @binding(0) var<uniform> frame: Frame;
// Per pixel: rgb = sum of accepted samples, a = number of accepted samples.
@group(0) @binding(1) var<storage, read_write> accum: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> stats: Stats;
@group(0) @binding(3) var<storage, read> materials: array<Material>;
#ifdef SPHERES
@group(0) @binding(4) var<storage, read> spheres: array<Sphere>;
#endif
#ifdef LIGHTS
@group(0) @binding(5) var<storage, read> lights: array<PointLight>;
#endif

fn max3(v: vec3<f32>) -> f32 {
    return max(v.x, max(v.y, v.z));
}

// WGSL lets an implementation assume floats are finite, so `x != x` may be
// folded away; test the exponent bits instead (all ones: Inf or NaN).
fn is_finite3(v: vec3<f32>) -> bool {
    let exponent = (bitcast<vec3<u32>>(v) >> vec3<u32>(23u)) & vec3<u32>(0xffu);
    return all(exponent != vec3<u32>(0xffu));
}

// One path sample of the radiance arriving along `primary`.
fn radiance(primary: Ray, rng: ptr<function, Rng>) -> vec3<f32> {
    var ray = primary;
    var throughput = vec3<f32>(1.0);
    var result = vec3<f32>(0.0);
    // Product of η² over refractions so far (see Scatter.eta2).
    var eta2 = 1.0;
    let background_black = all(frame.background == vec3<f32>(0.0));
    var bounces = 0u;
    loop {
        let hit = closest_hit(ray);
        if hit.t == T_INFINITY {
            result += throughput * frame.background;
            break;
        }
        bounces += 1u;
        if bounces > MAX_BOUNCES || bounces > PATH_BOUNCE_CAP {
            break;
        }
        let p = ray.origin + hit.t * ray.dir;
        let m = materials[hit.material];
        // The normal on the side the ray came from: diffuse and mirror
        // surfaces act alike on both sides.
        let n = select(-hit.normal, hit.normal, dot(ray.dir, hit.normal) < 0.0);
        var s = Scatter(ray.dir, vec3<f32>(0.0), n, 1.0);
#ifdef DIFFUSE
        if m.kind == MATERIAL_DIFFUSE {
            result += throughput * m.albedo * INV_PI * direct_irradiance(p, n);
            if !INDIRECT {
                break;
            }
            s = scatter_diffuse(n, m, rand(rng), rand(rng));
        }
#endif
#ifdef MIRROR
        if m.kind == MATERIAL_MIRROR {
            s = scatter_mirror(ray.dir, n, m);
        }
#endif
#ifdef GLASS
        if m.kind == MATERIAL_GLASS {
            s = scatter_glass(ray.dir, hit.normal, m, rand(rng));
        }
#endif
        throughput *= s.weight;
        eta2 *= s.eta2;
        // Past the last bounce only the background could still arrive.
        if max3(throughput) <= 0.0 || (bounces == MAX_BOUNCES && background_black) {
            break;
        }
        ray = Ray(offset_ray_origin(p, s.side), s.dir);
        if bounces >= RR_DEPTH {
            let q = min(max3(throughput * eta2), RR_MAX_SURVIVAL);
            if rand(rng) >= q {
                break;
            }
            throughput /= q;
        }
    }
    return result;
}

@compute @workgroup_size(8, 8, 1)
fn trace(@builtin(global_invocation_id) gid: vec3<u32>) {
    if gid.x >= frame.width || gid.y >= frame.height {
        return;
    }
    let pixel_index = gid.y * frame.width + gid.x;
    var sum = vec3<f32>(0.0);
    var accepted = 0u;
    for (var k = 0u; k < frame.samples_per_dispatch; k++) {
        var rng = rng_new(pixel_index, frame.sample_offset + k, frame.seed);
        let l = radiance(camera_ray(gid.xy, &rng), &rng);
        // A non-finite sample would poison the pixel for good: drop it and
        // count it (reported at the end of the render).
        if is_finite3(l) {
            sum += l;
            accepted += 1u;
        }
    }
    accum[pixel_index] += vec4<f32>(sum, f32(accepted));
    let dropped = frame.samples_per_dispatch - accepted;
    if dropped > 0u {
        atomicAdd(&stats.nonfinite, dropped);
    }
}
