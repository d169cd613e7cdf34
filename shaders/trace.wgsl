// Entry point: one invocation per pixel adds `frame.samples_per_dispatch`
// path-traced samples to the pixel's running mean (progressive accumulation).
// Modules are joined by src/specialise/mod.rs: `#import name` pulls in
// shaders/lib/name.wgsl once; `#ifdef FEATURE` blocks are kept only when the
// scene uses the feature (spheres, lights, each material kind).

#import types
#import bindings
#import scene
#import rng
#import path
#import accum
#import limit

// Bindings (src/gpu/bindings.rs): `frame_buffer`, the per-dispatch Frame
// (read through its private copy `frame`, see scene.wgsl);
// `accum`, per pixel two records: [2i] the even-indexed samples, [2i + 1]
// the odd-indexed ones (the two half streams are independent estimates, so
// their difference measures the noise without a reference, src/metrics.rs);
// `stats`, counters; and the scene's buffers.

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
fn trace(
    @builtin(workgroup_id) group: vec3<u32>,
    @builtin(local_invocation_id) local: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
) {
    frame = frame_buffer;
    // This dispatch renders rows from frame.row_start on, its workgroup
    // rows strided over them (Frame.tile_row_stride); `accum` and
    // `progress` are bound from row frame.binding_row_start on, so `pixel`
    // counts from that.
    let tile_row = (group.y * frame.tile_row_stride) % groups.y;
    let image_pixel = vec2<u32>(
        group.x * WORKGROUP_X + local.x,
        frame.row_start + tile_row * WORKGROUP_Y + local.y,
    );
    if image_pixel.x >= frame.width || image_pixel.y >= frame.height {
        return;
    }
    let pixel = (image_pixel.y - frame.binding_row_start) * frame.width + image_pixel.x;
    let start = progress[pixel];
#ifdef ADAPTIVE
    // Adaptive sampling (src/adaptive.rs): the pixel's 8x8 tile (a
    // workgroup's, so the lanes of a SIMD group share their count) ends at
    // its rate times the film's mean count plus its offset.
    let tile = (image_pixel.y / WORKGROUP_Y) * ((frame.width + WORKGROUP_X - 1u) / WORKGROUP_X) + group.x;
    let schedule = tile_rates[tile];
    let end = u32(max(f32(frame.sample_offset + frame.samples_per_dispatch) * schedule.x + schedule.y, 0.0));
#else
    let end = frame.sample_offset + frame.samples_per_dispatch;
#endif
    let n = select(0u, min(end - start, frame.pixel_budget), end > start);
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
        var path = path_start(image_pixel, start, &rng);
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
            path = path_start(image_pixel, start + done, &rng);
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
