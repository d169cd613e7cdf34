// Wavefront variant of trace.wgsl (Laine, Karras & Aila, "Megakernels
// Considered Harmful: Wavefront Path Tracing on GPUs", HPG 2013): the path
// loop is cut into kernels that the host dispatches in turn, with each
// path's state in a storage buffer between them. One slot per pixel, path
// regeneration in place (a finished path starts the pixel's next sample in
// `wave_shade`), so no queue compaction is needed while every pixel has
// samples left.
//   wave_start   reads `progress`, starts each pixel's first path
//   wave_extend  closest hit of each active path's ray (into `wave_hits`)
//   wave_shade   path_shade at that hit; a finished path is averaged in
//                and the next one started; counts active paths in
//                stats.unfinished
//   wave_finish  merges the dispatch's means into `accum`, updates
//                `progress`
// Each kernel runs one traversal per lane, so lavapipe's loop limit (a
// budget per dispatch) is never reached: no truncation to detect.

#import types
#import bindings
#import scene
#import rng
#import path
#import accum

struct WaveState {
    path: Path,
    rng: Rng,
    mean_even: vec3<f32>,
    accepted_even: u32,
    mean_odd: vec3<f32>,
    accepted_odd: u32,
    // First sample of this dispatch, samples done, samples to do.
    start: u32,
    done: u32,
    n: u32,
    live: u32,
}

// The slot of the invocation (its pixel), or NONE outside the film.
fn slot(gid: vec3<u32>) -> u32 {
    frame = frame_buffer;
    if gid.x >= frame.width || gid.y >= frame.height {
        return NONE;
    }
    return gid.y * frame.width + gid.x;
}

@compute @workgroup_size(WORKGROUP_X, WORKGROUP_Y, 1)
fn wave_start(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = slot(gid);
    if i == NONE {
        return;
    }
    var s: WaveState;
    s.start = progress[i];
    let end = frame.sample_offset + frame.samples_per_dispatch;
    s.n = min(end - s.start, frame.pixel_budget);
    s.done = 0u;
    s.accepted_even = 0u;
    s.accepted_odd = 0u;
    s.mean_even = vec3<f32>(0.0);
    s.mean_odd = vec3<f32>(0.0);
    s.live = select(0u, 1u, s.n > 0u);
    if s.n > 0u {
        var rng: Rng;
        s.path = path_start(gid.xy, s.start, &rng);
        s.rng = rng;
    }
    wave_states[i] = s;
}

@compute @workgroup_size(WORKGROUP_X, WORKGROUP_Y, 1)
fn wave_extend(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = slot(gid);
    if i == NONE {
        return;
    }
    if wave_states[i].live != 0u {
        wave_hits[i] = closest_hit(wave_states[i].path.ray);
    }
}

@compute @workgroup_size(WORKGROUP_X, WORKGROUP_Y, 1)
fn wave_shade(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = slot(gid);
    if i == NONE {
        return;
    }
    var s = wave_states[i];
    if s.live == 0u {
        return;
    }
    var path = s.path;
    var rng = s.rng;
    if !path_shade(&path, wave_hits[i], &rng) {
        if is_finite3(path.radiance) {
            if ((s.start + s.done) & 1u) == 0u {
                s.accepted_even += 1u;
                s.mean_even += (path.radiance - s.mean_even) / f32(s.accepted_even);
            } else {
                s.accepted_odd += 1u;
                s.mean_odd += (path.radiance - s.mean_odd) / f32(s.accepted_odd);
            }
        }
        s.done += 1u;
        if s.done == s.n {
            s.live = 0u;
        } else {
            path = path_start(gid.xy, s.start + s.done, &rng);
        }
    }
    s.path = path;
    s.rng = rng;
    wave_states[i] = s;
    if s.live != 0u {
        atomicAdd(&stats.unfinished, 1u);
    }
}

@compute @workgroup_size(WORKGROUP_X, WORKGROUP_Y, 1)
fn wave_finish(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = slot(gid);
    if i == NONE {
        return;
    }
    let s = wave_states[i];
    accumulate_record(2u * i, s.mean_even, s.accepted_even);
    accumulate_record(2u * i + 1u, s.mean_odd, s.accepted_odd);
    let nonfinite = s.done - s.accepted_even - s.accepted_odd;
    if nonfinite > 0u {
        atomicAdd(&stats.nonfinite, nonfinite);
    }
    progress[i] = s.start + s.done;
}
