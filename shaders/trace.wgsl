// Entry point: one invocation per pixel adds `frame.samples_per_dispatch`
// path-traced samples to the pixel's running mean (progressive accumulation).
// Modules are joined by src/specialise.rs: `#import name` pulls in
// shaders/lib/name.wgsl once; `#ifdef FEATURE` blocks are kept only when the
// scene uses the feature (spheres, lights, each material kind).

#import types
#import bindings
#import scene
#import rng
#import camera
#import offset
#import intersect
#import surface
#import light
#import material
#import limit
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
// min(max throughput, 0.95), as Mitsuba 3's path integrator.
const RR_DEPTH: u32 = 5u;
const RR_MAX_SURVIVAL: f32 = 0.95;
// A hard stop on segments (bounces and index-matched crossings) that only an
// unbounded path in a lossless trap reaches: with survival <= 0.95 per
// bounce past RR_DEPTH, a path of real bounces reaches it with probability
// below 0.95^1019 ≈ 2e-23, so the bias it adds is nil; it also ends a path
// caught between index-matched surfaces (which a valid scene cannot make).
const PATH_BOUNCE_CAP: u32 = 1024u;

// Bindings (src/gpu/bindings.rs): `frame_buffer`, the per-dispatch Frame
// (read through its private copy `frame`, see scene.wgsl);
// `accum`, per pixel two records: [2i] the even-indexed samples, [2i + 1]
// the odd-indexed ones (the two half streams are independent estimates, so
// their difference measures the noise without a reference, src/metrics.rs);
// `stats`, counters; and the scene's buffers.

fn max3(v: vec3<f32>) -> f32 {
    return max(v.x, max(v.y, v.z));
}

// WGSL lets an implementation assume floats are finite, so `x != x` may be
// folded away; test the exponent bits instead (all ones: Inf or NaN).
fn is_finite3(v: vec3<f32>) -> bool {
    let exponent = (bitcast<vec3<u32>>(v) >> vec3<u32>(23u)) & vec3<u32>(0xffu);
    return all(exponent != vec3<u32>(0xffu));
}

// Running means: adding x as the n-th value moves the mean by (x − mean)/n.
// Unlike a running sum it never grows past its values, so f32 keeps their
// precision at any count (a sum of 2^24 samples of 1 cannot grow by 1), and
// a constant stays exactly constant: (x − x) is 0 (Welford, "Note on a
// Method for Calculating Corrected Sums of Squares and Products",
// Technometrics 4(3), 1962). Each dispatch averages its own samples in
// registers, then merges that mean into the stored one with weight
// k/(n + k), so rounding enters once per dispatch, not per sample: 1e6
// samples of one pixel end 5e-7 from its integral (2.4e-6 with independent
// samples, whose noise dominates; tests/stability.rs).
fn accumulate_record(index: u32, mean: vec3<f32>, k: u32) {
    if k == 0u {
        return;
    }
    var r = accum[index];
    let n = r.count + k;
    r.mean += (mean - r.mean) * (f32(k) / f32(n));
    r.count = n;
    accum[index] = r;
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
    let ray = (*path).ray;
    let hit = closest_hit(ray);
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
        let q = min(max3(throughput * (*path).eta2), RR_MAX_SURVIVAL);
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

// Path regeneration (Novák, Havran & Dachsbacher, "Path Regeneration for
// Interactive Path Tracing", Eurographics 2010 short papers): a lane whose
// path ends starts its next sample at once instead of idling until the
// longest path of its SIMD group ends, so lanes stay busy. Each sample keeps
// its own random stream, so the image is the same as one loop per sample.
//
// Each pixel goes on from its `progress` (the index of its next sample) up
// to the end of the dispatch's range, at most frame.pixel_budget samples.
// A sample cut short by the device's loop limit is discarded and the pixel's
// progress stays at it, so a later dispatch renders it again from its own
// random stream: the image is the same as if nothing had been cut.
@compute @workgroup_size(WORKGROUP_X, WORKGROUP_Y, 1)
fn trace(@builtin(global_invocation_id) gid: vec3<u32>) {
    frame = frame_buffer;
    if gid.x >= frame.width || gid.y >= frame.height {
        return;
    }
    let pixel = gid.y * frame.width + gid.x;
    let start = progress[pixel];
    let end = frame.sample_offset + frame.samples_per_dispatch;
    let n = min(end - start, frame.pixel_budget);
    // This dispatch's running means and counts of the even and odd half
    // streams.
    var mean_even = vec3<f32>(0.0);
    var accepted_even = 0u;
    var mean_odd = vec3<f32>(0.0);
    var accepted_odd = 0u;
    // Samples completed (accepted or non-finite).
    var done = 0u;
    if n > 0u {
        var rng: Rng;
        var path = path_start(gid.xy, start, &rng);
        loop {
            if path_step(&path, &rng) {
                continue;
            }
            // A path that ended after the loop limit struck may have ended
            // on a false miss: not a sample.
            if loop_limit_reached() {
                break;
            }
            // A non-finite sample would poison the pixel for good: drop it
            // and count it (reported at the end of the render).
            if is_finite3(path.radiance) {
                if ((start + done) & 1u) == 0u {
                    accepted_even += 1u;
                    mean_even += (path.radiance - mean_even) / f32(accepted_even);
                } else {
                    accepted_odd += 1u;
                    mean_odd += (path.radiance - mean_odd) / f32(accepted_odd);
                }
            }
            done += 1u;
            if done == n {
                break;
            }
            path = path_start(gid.xy, start + done, &rng);
        }
    }
    accumulate_record(2u * pixel, mean_even, accepted_even);
    accumulate_record(2u * pixel + 1u, mean_odd, accepted_odd);
    let nonfinite = done - accepted_even - accepted_odd;
    if nonfinite > 0u {
        atomicAdd(&stats.nonfinite, nonfinite);
    }
    var next = start + done;
    if done < n {
        // Cut short (a back-edge refused, or the limit seen above).
        if frame.skip_stalled != 0u && done == 0u {
            next += 1u;
            atomicAdd(&stats.skipped, 1u);
        } else {
            atomicAdd(&stats.truncated, 1u);
        }
    }
    progress[pixel] = next;
    if next < end {
        atomicAdd(&stats.unfinished, 1u);
    }
}
