// The film's side on the device: per pixel two running means, one per half
// stream (even- and odd-indexed samples), and the test that keeps a
// non-finite sample out of them.

#import types
#import bindings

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
