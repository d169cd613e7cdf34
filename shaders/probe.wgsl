// Closest-hit and any-hit queries for a list of rays: the geometry path of
// the trace shader (same modules, same specialisation), exposed so tests can
// compare it with the CPU twin (src/probe.rs).

#import types
#import bindings
#import intersect
#import limit

struct ProbeRay {
    origin: vec3<f32>,
    // Extent of the any-hit query.
    t_max: f32,
    dir: vec3<f32>,
    _pad0: u32,
}

struct ProbeHit {
    // T_INFINITY for a miss.
    t: f32,
    prim: u32,
    kind: u32,
    // A triangle's instance with instancing, else NONE.
    instance: u32,
    // Bit 0: something lies before t_max; bit 1: the device's loop limit
    // cut the queries short (the answers are not to be trusted).
    occluded: u32,
}

// Bindings (src/gpu/bindings.rs): `probe_rays` in, `probe_hits` out, the
// scene's geometry, and `frame` for its `limit_probe` only.

// Which queries to answer (Query in src/probe.rs): PROBE_BOTH, or
// PROBE_CLOSEST or PROBE_ANY alone so `caustica bench-rays` times each, or
// PROBE_PAIRED: ray i's closest hit walked beside ray i ^ 1's any-hit query
// (traverse_pair, as the trace kernel walks a deferred shadow ray), whose
// answer goes in record i.
override PROBE_QUERY: u32 = PROBE_BOTH;

@compute @workgroup_size(PROBE_WORKGROUP, 1, 1)
fn probe(@builtin(global_invocation_id) gid: vec3<u32>) {
    frame = frame_buffer;
    let i = gid.x;
    if i >= arrayLength(&probe_rays) {
        return;
    }
    let r = probe_rays[i];
    let ray = Ray(r.origin, r.dir, NONE, 0.0, NONE);
    var hit = no_hit(T_INFINITY);
    if PROBE_QUERY == PROBE_BOTH || PROBE_QUERY == PROBE_CLOSEST {
        hit = closest_hit(ray);
    }
    var any = 0u;
#ifdef PAIRED_WALK
    if PROBE_QUERY == PROBE_PAIRED {
        let partner = select(i ^ 1u, i, (i ^ 1u) >= arrayLength(&probe_rays));
        let s = probe_rays[partner];
        let shadow = Ray(s.origin, s.dir, NONE, 0.0, NONE);
        hit = no_hit(T_INFINITY);
        let blocked = occluded_outside_pair(shadow, s.t_max);
        any = u32(closest_hit_paired(ray, true, shadow, s.t_max, true, &hit) || blocked);
    }
#endif
    if PROBE_QUERY == PROBE_BOTH || PROBE_QUERY == PROBE_ANY {
        any = u32(occluded(ray, r.t_max, false));
    }
    probe_hits[i] = ProbeHit(hit.t, hit.prim, hit.kind, hit.instance, any | select(0u, 2u, loop_limit_reached()));
}
